"""The scenario that must fail: a grip too weak for its thread slips, and the report says so.

The regression suite would prove little if every shipped scenario passed: here the lab has to
say no, for the right reason. ``bolt_m24_weak_grip`` holds an M24 bolt with 20 N per pad against
a 3 N m thread (friction and form: the pads hold 0.93 N m), so the object must lag the gripper: the
slip is far over the limit and the object turns short of the target. The run itself comes from
the session's ``lab run`` of every scenario (``conftest.py``).
"""

from __future__ import annotations

from lab.models.grip_hold import coulomb_torque_nm, holding_torque_nm
from lab.paths import SCENARIO_DIR
from lab.scenario import load_scenario

NAME = "bolt_m24_weak_grip"


def test_the_grip_is_too_weak_by_friction_and_form() -> None:
    """The scenario is what it claims: what the pads hold (friction plus the hex's form) is
    well below the thread's torque."""
    sc = load_scenario(SCENARIO_DIR / f"{NAME}.yaml")
    assert sc.expect.passed is False
    holding_nm = holding_torque_nm(sc, sc.grasp.force_n)
    assert holding_nm > coulomb_torque_nm(sc, sc.grasp.force_n)
    assert sc.thread is not None and sc.thread.friction_torque_nm > 3 * holding_nm


def test_it_fails_because_the_pads_slip(scenario_runs) -> None:
    sc = load_scenario(SCENARIO_DIR / f"{NAME}.yaml")
    r = scenario_runs.report(NAME)
    assert r["passed"] is False
    assert r["stages"]["execute"]["ran"], "it must fail in physics, not before"
    tw = r["twist"]
    assert tw["slip_deg"] > 10 * sc.expect.slip_max_deg
    assert tw["turned_angle_deg"] < sc.task.turn_deg - 10 * sc.expect.turned_angle_tol_deg
    assert any(f.startswith("slip ") for f in r["failures"]), r["failures"]
    # nothing else went wrong: the failures are the slip and what follows from it
    consequences = ("slip ", "turned ", "axial advance ")
    assert all(f.startswith(consequences) for f in r["failures"]), r["failures"]
