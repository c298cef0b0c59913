"""Campaign files for the tests, written into a temporary folder (``make_campaign``)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

from lab.paths import SCENARIO_DIR

FAUCET = str(SCENARIO_DIR / "faucet_obstacle.yaml")
BOLT = str(SCENARIO_DIR / "bolt_m30_nylon.yaml")


def base(**over: object) -> dict:
    d: dict = {
        "name": "t",
        "seed": 5,
        "scenarios": [FAUCET, BOLT],
        "seeds": 3,
        "perturbations": {
            "grip_force_scale": {"values": [0.8, 1.0, 1.2]},
            "obstacle_dy_mm": {"range": [-10.0, 10.0], "levels": 3},
        },
        "plan": {"kind": "grid"},
        "budget": {"max_runs": 1000},
    }
    d.update(over)
    return d


@pytest.fixture
def make_campaign(tmp_path: Path) -> Callable[..., Path]:
    """``make_campaign(name="c.yaml", drop=(), text=None, **over)`` -> the file written."""
    count = [0]

    def make(text: str | None = None, drop: tuple[str, ...] = (), **over: object) -> Path:
        count[0] += 1
        p = tmp_path / f"c{count[0]}.yaml"
        data = base(**over)
        for k in drop:
            del data[k]
        p.write_text(text if text is not None else yaml.safe_dump(data))
        return p

    return make
