"""Obstacles on the bolt routes: a blocked approach fails with its reasons and exit 1.

The shipped bolt scenarios with obstacles (``bolt_m24_steel_box``, ``bolt_m30_nylon_lamp``) run
with every scenario in ``test_scenarios.py``; here a route is blocked on purpose: an obstacle
swallows the pre-grasp pose: the run fails (exit 1, not executed), and every candidate that
reaches the goal names the obstacle it hits.
"""

from __future__ import annotations

import json

import pytest
import yaml

from lab.cli import main
from lab.paths import SCENARIO_DIR
from lab.scenario import load_scenario


@pytest.fixture(scope="module")
def blocked(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, dict]:
    base = load_scenario(SCENARIO_DIR / "bolt_m20_steel.yaml")
    data = yaml.safe_load((SCENARIO_DIR / "bolt_m20_steel.yaml").read_text())
    pre = base.T_base_pregrasp()[:3, 3]
    data["name"] = "bolt_m20_steel_blocked"
    data["obstacles"] = [
        {
            "name": "hood",
            "shape": "superquadric",
            "exponents": [4, 4, 4],
            "position_m": [float(pre[0]), float(pre[1]), float(pre[2]) + 0.03],
            "rpy_deg": [0.0, 0.0, 35.0],
            "semi_axes_m": [0.06, 0.06, 0.05],
        }
    ]
    data["expect"] = {"passed": False}
    tmp = tmp_path_factory.mktemp("blocked")
    path = tmp / "bolt_m20_steel_blocked.yaml"
    path.write_text(yaml.safe_dump(data))
    code = main(["run", str(path), "--no-record", "--out", str(tmp / "out")])
    return code, json.loads((tmp / "out" / "bolt_m20_steel_blocked.json").read_text())


def test_a_blocked_route_exits_1_and_is_not_executed(blocked) -> None:
    code, r = blocked
    assert code == 1
    assert r["passed"] is False and r["failures"]
    why = " ".join(r["failures"])
    assert "no feasible approach candidate" in why or "not executed" in why, r["failures"]
    assert r["twist"]["turned_angle_deg"] in (None, 0.0)  # nothing was turned


def test_every_candidate_that_reaches_the_goal_names_the_obstacle_it_hits(blocked) -> None:
    """The candidates that reach the pre-grasp collide with the hood and say so; a field that
    stops short of it (the volume fields, held off by the hood) is not an approach: its end
    error is far above any tolerance (the checker's end-error rule rejects it)."""
    _, r = blocked
    cands = r["approach"]["candidates"]
    assert len(cands) == 6
    reaching = [c for c in cands if c["end_error_pct"] < 1.0]
    assert {c["method"] for c in reaching} >= {"none", "point_static", "point_dynamic", "steering"}
    for c in reaching:
        assert not c["feasible"]
        assert any("'hood'" in why for why in c["reasons"]), (c["method"], c["reasons"])
    for c in cands:
        if c["end_error_pct"] >= 1.0:
            assert c["end_error_pct"] > 10.0, c["method"]


def test_the_shipped_obstacle_scenarios_are_bolts_with_an_obstacle_on_the_route() -> None:
    for name, shape in (
        ("bolt_m24_steel_box", "superquadric"),
        ("bolt_m30_nylon_lamp", "ellipsoid"),
    ):
        sc = load_scenario(SCENARIO_DIR / f"{name}.yaml")
        (o,) = sc.obstacles
        assert sc.object.kind == "bolt" and o.shape == shape and sc.expect.plain_dmp_collides
        if shape == "superquadric":
            assert min(o.exponents) > 1 and o.rpy_deg[2] % 90.0 != 0.0  # box-like and rotated
        p0, pg = sc.T_base_start()[:3, 3], sc.T_base_pregrasp()[:3, 3]
        mid = 0.5 * (p0 + pg)
        assert sum((a - b) ** 2 for a, b in zip(o.position_m, mid, strict=True)) ** 0.5 < 0.05


def test_the_shipped_blocked_route_is_refused_with_a_reason_per_candidate(scenario_runs) -> None:
    """``bolt_m20_steel_hooded``: a rotated box-like hood holds the pre-grasp pose itself."""
    sc = load_scenario(SCENARIO_DIR / "bolt_m20_steel_hooded.yaml")
    (hood,) = sc.obstacles
    assert sc.expect.passed is False and min(hood.exponents) > 1 and hood.rpy_deg[2] % 90 != 0
    r = scenario_runs.report(sc.name)
    assert r["passed"] is False and r["approach"]["selected"] is None
    assert all(not c["feasible"] and c["reasons"] for c in r["approach"]["candidates"])
    assert any(f.startswith("no feasible approach candidate") for f in r["failures"])
    assert r["stages"]["execute"]["ran"] is False
