"""Which runs can share one prepared skill (demonstrations + learner fit).

Two runs share when their scenarios differ only in the world: obstacles, thread or valve
friction, grip force. The key is a digest of the scenario with exactly those keys removed, so
it follows the scenario itself rather than a list of perturbation names (a world-only
perturbation gives the nominal run's key; anything else gives a new one).
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

from lab.scenario import Scenario


def _world_free(data: dict[str, Any]) -> dict[str, Any]:
    data = dict(data)
    data.pop("obstacles", None)
    data["grasp"] = {k: v for k, v in data["grasp"].items() if k != "force_n"}
    obj = {k: v for k, v in data["object"].items() if k != "friction_torque_nm"}
    data["object"] = obj
    if data.get("thread") is not None:
        data["thread"] = {k: v for k, v in data["thread"].items() if k != "friction_torque_nm"}
    return data


def skill_key(scenario: Scenario) -> str:
    """Digest of everything demonstrate + learn may read (the scenario minus its world)."""
    data = _world_free(scenario.model_dump(mode="json"))
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]
