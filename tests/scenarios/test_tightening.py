"""The tightening scenarios end to end: the torque stops are OK, and the weak grip is NOK because
its pads slip, said in the report's words. The runs come from the session's ``lab run`` of every
scenario (``conftest.py``)."""

from __future__ import annotations

import re

import pytest

from lab import record as rec
from lab.models.grip_hold import holding_torque_nm
from lab.paths import SCENARIO_DIR
from lab.scenario import load_scenario

OK = ["bolt_m20_steel_torque", "bolt_m24_soft_torque_angle", "bottle_cap_closing_torque"]
NOK = "bolt_m24_torque_weak_grip"


@pytest.mark.parametrize("name", OK)
def test_tightened_ok_within_its_windows(scenario_runs, name: str) -> None:
    sc = load_scenario(SCENARIO_DIR / f"{name}.yaml")
    t = scenario_runs.report(name)["tightening"]
    assert t["ok"] and t["reasons"] == [] and t["seated"]
    lo, hi = t["torque_window_nm"]
    assert lo <= t["final_torque_nm"] <= hi
    assert t["stopped_by"] == ("torque" if sc.tightening.strategy == "torque" else "angle")
    assert t["snug_angle_deg"] > t["seat_deg"]
    assert t["measured_rate_nm_per_deg"] == pytest.approx(t["rate_nm_per_deg"], rel=0.1)
    # the trace is downsampled but keeps the stop
    tr = t["trace"]
    assert len(tr["angle_deg"]) < tr["samples"]
    assert tr["torque_nm"][-1] == pytest.approx(t["final_torque_nm"], abs=1e-3)


def test_the_cap_closes_after_its_regrasp(scenario_runs) -> None:
    r = scenario_runs.report("bottle_cap_closing_torque")
    assert r["twist"]["regrasps"] == 1
    grips = r["execution"]["grips"]
    assert len(grips) == 2 and grips[1]["turned_deg"] > 0.0


def test_the_weak_grip_is_nok_because_the_pads_slip(scenario_runs) -> None:
    sc = load_scenario(SCENARIO_DIR / f"{NOK}.yaml")
    r = scenario_runs.report(NOK)
    t = r["tightening"]
    assert r["passed"] is False and r["stages"]["execute"]["ran"]
    assert t["ok"] is False
    # the pads slipped far, or the twist stopped at the torque drop as they let go
    assert t["grip_slip_deg"] > 10 * sc.expect.slip_max_deg or t["stopped_by"] == "torque drop"
    assert t["peak_torque_nm"] < sc.tightening.target_torque_nm
    # what let go is what friction and the hex's form hold (lab/models/grip_hold.py)
    holding = holding_torque_nm(sc, sc.grasp.force_n)
    assert 0.9 * holding < t["peak_torque_nm"] < 1.4 * holding
    assert t["grip_hold_nm"] == pytest.approx(holding)
    assert f"F (mu w + 2 c) = {holding:.2f} N m" in " ".join(t["reasons"]), t["reasons"]
    assert any(x.startswith("grip slipped") for x in t["reasons"]), t["reasons"]
    assert any(x.startswith("target torque not reached") for x in t["reasons"]), t["reasons"]
    assert t["stopped_by"] in ("torque drop", "end of turn")
    # nothing else went wrong: the failures are the slip and what follows from it (a head
    # letting go at once can jolt the arm's drives to their limits)
    allowed = ("tightening NOK: grip slipped", "tightening NOK: target torque not reached", "slip ")
    jolt = re.compile(r"A[1-7] (torque .* \(saturated\)|speed .* data-sheet limit)")
    assert all(f.startswith(allowed) or jolt.match(f) for f in r["failures"]), r["failures"]


@pytest.mark.parametrize("name", [*OK, NOK])
def test_the_recording_holds_the_torque_angle_plot(scenario_runs, name: str) -> None:
    rows = rec.entity_rows(scenario_runs.recording(name))
    for part in ("measured_torque", "thread_torque", "marks", "axes/lines"):
        assert rows[f"/plots/tightening/{part}"]["static"] == 1, part
