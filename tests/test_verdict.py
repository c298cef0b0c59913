"""Verdict: every figure against the scenario's expectations, each failure named in words."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import pytest

from lab.measurements import ExecutionFigures
from lab.paths import SCENARIO_DIR
from lab.scenario import Scenario, load_scenario
from lab.verdict import judge, judge_plan

LIMIT_TORQUE = (176.0, 176.0, 110.0, 110.0, 110.0, 40.0, 40.0)
LIMIT_SPEED = (98.0, 98.0, 100.0, 130.0, 140.0, 180.0, 180.0)
LIMIT_Q = (170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0)


@pytest.fixture(scope="module")
def faucet() -> Scenario:
    return load_scenario(SCENARIO_DIR / "faucet_obstacle.yaml")


def good(**changes: object) -> ExecutionFigures:
    """Figures of a run that meets every default expectation of faucet_obstacle."""
    base = ExecutionFigures(
        executed=True,
        plan_failures=(),
        target_angle_deg=90.0,
        turned_angle_deg=89.2,
        axial_advance_mm=0.0,
        expected_advance_mm=0.0,
        slip_deg=0.3,
        regrasps=0,
        grip_force_commanded_n=60.0,
        grip_force_reached_n=59.9,
        thread_coupling_error_mm=0.003,
        executed_end_error_pct=0.02,
        executed_end_error_m=0.0001,
        executed_min_clearance_m=0.025,
        clearance_by_obstacle_m={"lamp": 0.025},
        obstacle_contact=False,
        obstacle_contacts=(),
        end_stop_passed=False,
        max_object_angle_deg=89.5,
        release_disturbance_deg=0.0,
        peak_joint_torque_nm=(20.0, 90.0, 30.0, 30.0, 5.0, 3.0, 2.0),
        max_joint_torque_nm=LIMIT_TORQUE,
        peak_joint_speed_deg_s=(50.0, 40.0, 20.0, 30.0, 20.0, 30.0, 100.0),
        max_joint_speed_deg_s=LIMIT_SPEED,
        joint_min_deg=tuple(-0.5 * x for x in LIMIT_Q),
        joint_max_deg=tuple(0.5 * x for x in LIMIT_Q),
        joint_lower_deg=tuple(-x for x in LIMIT_Q),
        joint_upper_deg=LIMIT_Q,
    )
    return dataclasses.replace(base, **changes)


def with_joint(field: str, index: int, value: float) -> dict[str, tuple[float, ...]]:
    v = list(getattr(good(), field))
    v[index] = value
    return {field: tuple(v)}


def test_good_figures_pass(faucet: Scenario) -> None:
    assert judge(faucet, good()).passed
    assert judge(faucet, good()).failures == []


@pytest.mark.parametrize(
    ("changes", "expected"),
    [
        ({"turned_angle_deg": 86.5}, "turned 86.50 deg, target 90.00 deg (off by -3.50 deg"),
        ({"axial_advance_mm": 0.15}, "axial advance 0.150 mm, expected 0.000 mm"),
        ({"slip_deg": 4.2}, "slip 4.20 deg > 2.0 deg allowed"),
        ({"release_disturbance_deg": 2.5}, "release and retract turned the object by 2.50 deg"),
        ({"executed_end_error_pct": 0.25}, "executed approach end error 0.250 % > 0.1 %"),
        (
            {"executed_min_clearance_m": 0.004, "clearance_by_obstacle_m": {"lamp": 0.004}},
            "executed clearance 4.0 mm to 'lamp' < 10.0 mm margin",
        ),
        (
            {"obstacle_contact": True, "obstacle_contacts": ("finger_left touched 'lamp'",)},
            "contact with obstacle(s): finger_left touched 'lamp'",
        ),
        (
            {"end_stop_passed": True, "max_object_angle_deg": 97.0},
            "end stop passed: the object reached 97.0 deg",
        ),
        ({"regrasps": 1}, "1 regrasps, expected 0"),
        ({"grip_force_reached_n": 40.0}, "grip force reached 40.0 N of 60.0 N commanded"),
        ({"thread_coupling_error_mm": 0.5}, "thread coupling error 0.500 mm"),
        (with_joint("peak_joint_torque_nm", 5, 40.0), "A6 torque 40.0 Nm at its 40.0 Nm"),
        (with_joint("peak_joint_speed_deg_s", 3, 131.0), "A4 speed 131.0 deg/s > 130.0 deg/s"),
        (with_joint("joint_max_deg", 6, 176.0), "A7 reached [-87.5, 176.0] deg, outside"),
        ({"turned_angle_deg": math.nan}, "turned nan deg"),
        (
            {"executed": False, "plan_failures": ("one-shot twist: A7 would need 187.0 deg",)},
            "one-shot twist: A7 would need 187.0 deg",
        ),
    ],
    ids=[
        "angle",
        "advance",
        "slip",
        "release-disturbance",
        "end-error",
        "clearance",
        "obstacle-contact",
        "end-stop",
        "regrasps",
        "grip-force",
        "coupling",
        "torque-saturated",
        "speed",
        "joint-range",
        "nan-angle-fails",
        "rejected-plan",
    ],
)
def test_each_failed_expectation_is_named(
    faucet: Scenario, changes: dict[str, object], expected: str
) -> None:
    verdict = judge(faucet, good(**changes))
    assert not verdict.passed
    assert any(expected in m for m in verdict.failures), verdict.failures


def test_every_failure_is_listed_not_only_the_first(faucet: Scenario) -> None:
    verdict = judge(faucet, good(slip_deg=5.0, turned_angle_deg=80.0, regrasps=2))
    assert len(verdict.failures) == 3


def test_scenario_expectations_set_the_thresholds(faucet: Scenario) -> None:
    strict = faucet.model_copy(
        update={"expect": faucet.expect.model_copy(update={"slip_max_deg": 0.2})}
    )
    assert judge(faucet, good()).passed
    assert any("slip 0.30 deg > 0.2 deg" in m for m in judge(strict, good()).failures)


def test_clearance_is_not_judged_without_obstacles() -> None:
    bolt = load_scenario(SCENARIO_DIR / "bolt_m30_nylon.yaml")
    figures = good(
        target_angle_deg=300.0,
        turned_angle_deg=299.0,
        expected_advance_mm=-2.917,
        axial_advance_mm=-2.93,
        grip_force_commanded_n=100.0,
        grip_force_reached_n=100.0,
        executed_min_clearance_m=math.inf,
        clearance_by_obstacle_m={},
    )
    assert judge(bolt, figures).passed


def _plan(
    method: str | None, plain_free: bool
) -> tuple[dict[str, SimpleNamespace], SimpleNamespace]:
    checks = {"none": SimpleNamespace(collision_free=plain_free)}
    return checks, SimpleNamespace(method=method)


def _expecting(sc: Scenario, **expect: object) -> Scenario:
    return sc.model_copy(update={"expect": sc.expect.model_copy(update=expect)})


def test_stated_plan_expectations_that_hold_pass(faucet: Scenario) -> None:
    assert faucet.expect.selected_method == "volume_dynamic"
    assert faucet.expect.plain_dmp_collides is True
    assert judge_plan(faucet, *_plan("volume_dynamic", plain_free=False)) == []


def test_another_selected_method_fails(faucet: Scenario) -> None:
    assert judge_plan(faucet, *_plan("steering", plain_free=False)) == [
        "selected approach steering, but the scenario expects volume_dynamic "
        "(expect.selected_method)"
    ]
    (fail,) = judge_plan(faucet, *_plan(None, plain_free=False))
    assert fail.startswith("selected approach none (nothing feasible), but")


@pytest.mark.parametrize("expected", [True, False])
def test_the_plain_path_must_do_what_is_stated(faucet: Scenario, expected: bool) -> None:
    sc = _expecting(faucet, plain_dmp_collides=expected, selected_method=None)
    (fail,) = judge_plan(sc, *_plan("volume_dynamic", plain_free=expected))
    assert fail.endswith("(expect.plain_dmp_collides)")
    assert ("collides, but" in fail) is (not expected)
    assert judge_plan(sc, *_plan("volume_dynamic", plain_free=not expected)) == []


def test_unstated_plan_expectations_are_not_judged(faucet: Scenario) -> None:
    sc = _expecting(faucet, plain_dmp_collides=None, selected_method=None)
    assert judge_plan(sc, *_plan("steering", plain_free=True)) == []


@pytest.mark.parametrize(
    ("changes", "passes"),
    [
        (with_joint("peak_joint_speed_deg_s", 6, 180.0), True),  # at the limit, not past it
        (with_joint("peak_joint_speed_deg_s", 6, 180.0 * 1.004), True),
        (with_joint("peak_joint_speed_deg_s", 6, 180.0 * 1.006), False),
        (with_joint("joint_max_deg", 6, 175.0), True),
        (with_joint("joint_max_deg", 6, 175.0 * 1.006), False),
        (with_joint("joint_min_deg", 0, -170.0 * 1.004), True),
        (with_joint("peak_joint_torque_nm", 5, 40.0 * 0.996), False),  # within 0.5 %: saturated
        (with_joint("peak_joint_torque_nm", 5, 40.0 * 0.99), True),
    ],
)
def test_limits_compare_with_the_stated_tolerance(
    faucet: Scenario, changes: dict[str, tuple[float, ...]], passes: bool
) -> None:
    """One tolerance (lab.check.limits.LIMIT_TOLERANCE) for speeds, positions and torques: a
    figure exactly at its limit is at it (seed 8 of the faucet failed on "180.0 > 180.0")."""
    assert judge(faucet, good(**changes)).passed is passes


def _grip(slip_deg: float) -> dict[str, float]:
    return {"turned_deg": 30, "advance_mm": 0, "slip_deg": slip_deg, "regrasp_disturbance_deg": 0}


def test_slip_is_judged_per_grip_not_summed(faucet: Scenario) -> None:
    """Three grips of 1.5 deg each hold (4.5 deg summed would not); one grip of 2.5 deg fails,
    named with its number."""
    held = good(slip_deg=1.5, grips=(_grip(1.5), _grip(1.2), _grip(1.5)))
    assert judge(faucet, held).passed
    slipped = good(slip_deg=2.5, grips=(_grip(0.4), _grip(2.5), _grip(0.3)))
    fails = judge(faucet, slipped).failures
    assert fails == ["grip 2/3: slip 2.50 deg > 2.0 deg allowed"]
