"""Physics honesty of the executor: friction grip, Coulomb border, regrasp, end stop, obstacle.

The twist plans here are ideal rotations about the object axis (``ideal_twist``), so these
tests do not depend on the learner; the approach is a short straight drop onto the pre-grasp.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pytest
from scipy.spatial.transform import Rotation

from lab.execution import Execution, ExecutionPlan, execute, ideal_twist
from lab.scenario import Scenario
from lab.sim.ik import IKSolver
from lab.sim.world import build_world
from lab.verdict import judge

from .conftest import coulomb_torque, run, scenario


# -- physics -----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def bolt_runs(ik: IKSolver) -> tuple[Scenario, Execution, Execution]:
    sc = scenario("bolt_m30_nylon")
    return sc, run(sc, ik, duration_s=3.0), run(sc, ik, duration_s=3.0, checked=True)


def test_bolt_turns_advances_and_passes(bolt_runs: tuple[Scenario, Execution, Execution]) -> None:
    sc, ex, _ = bolt_runs
    f = ex.figures
    verdict = judge(sc, f)
    assert verdict.passed, verdict.failures
    assert abs(f.turned_angle_deg - 300.0) < 3.0
    assert abs(f.axial_advance_mm - f.expected_advance_mm) < 0.1
    assert f.expected_advance_mm == pytest.approx(-3.5 * 300 / 360)
    assert f.slip_deg < 2.0
    assert f.grip_force_reached_n == pytest.approx(sc.grasp.force_n, rel=0.05)
    assert f.executed_end_error_pct < 0.1
    assert f.regrasps == 0
    assert f.release_disturbance_deg < 0.5
    # 300 deg in 3 s peaks above 0.8 x 180 deg/s: the twist is retimed and the report says so
    assert f.retimed["twist"] == pytest.approx(1.875 * 300 / 3 / (0.8 * 180), rel=0.02)
    assert f.retimed["approach"] > 0.0
    assert f.peak_joint_speed_deg_s[6] <= 0.8 * 180 * 1.01


def test_trace_is_plain_arrays_of_consistent_shapes(
    bolt_runs: tuple[Scenario, Execution, Execution],
) -> None:
    tr = bolt_runs[1].trace
    k = tr.sim_time.shape[0]
    assert k > 100
    assert tr.q.shape == (k, 7) and tr.joint_torque.shape == (k, 7)
    assert tr.tcp_pos.shape == (k, 3) and tr.tcp_xyzw.shape == (k, 4)
    assert tr.fingers.shape == (k, 2)
    for a in (tr.object_angle, tr.object_advance, tr.slip, tr.grip_force, tr.clearance):
        assert a.shape == (k,)
    assert np.all(np.diff(tr.sim_time) > 0)
    used = {tr.phases[i] for i in np.unique(tr.phase)}
    assert {"approach", "settle", "descend", "close", "twist", "release", "retract"} <= used
    twist = tr.phase == tr.phases.index("twist")
    assert math.degrees(tr.object_angle[twist][-1]) == pytest.approx(-300.0, abs=3.0)


def test_same_figures_whether_execute_or_the_caller_checks_the_twist(
    bolt_runs: tuple[Scenario, Execution, Execution],
) -> None:
    _, a, b = bolt_runs
    assert a.figures.as_dict() == b.figures.as_dict()
    np.testing.assert_array_equal(a.trace.q, b.trace.q)
    np.testing.assert_array_equal(a.trace.object_angle, b.trace.object_angle)


def test_weak_grip_on_a_round_head_slips_and_the_verdict_says_so(ik: IKSolver) -> None:
    sc = scenario("bottle_cap", grasp={"force_n": 20.0}, thread={"friction_torque_nm": 1.2})
    assert 2 * coulomb_torque(sc) < 1.2
    f = run(sc, ik, turn_deg=90.0).figures
    assert f.slip_deg > 45.0
    assert abs(f.turned_angle_deg) < 5.0
    failures = judge(sc, f).failures
    assert any(m.startswith("slip ") and "> 2.0 deg allowed" in m for m in failures)


@pytest.mark.parametrize(
    ("fraction", "slip_below"),
    [(0.6, 0.5), (0.9, 2.0), (0.95, 2.0), (1.1, None)],
    ids=[
        "0.6-coulomb-holds",
        "0.9-coulomb-creeps-within-the-allowance",
        "0.95-coulomb-creeps-within-the-allowance",
        "1.1-slips",
    ],
)
def test_slip_border_follows_coulomb(ik: IKSolver, fraction: float, slip_below) -> None:
    """A round cap held by 20 N pads against a thread torque of a fraction of Coulomb's bound
    2 mu F r. Well below it the grip holds; near it the pads creep (the arm is compliant around
    the turning A7 while the part turns, so the grip is not held stiffly on the axis) but stay
    within the verdict's 2 deg allowance; past it they slip grossly. At 0.95 the friction
    anchors decide it: without them the pads crept 5.1 deg (lab.sim.world)."""
    weak = scenario("bottle_cap", grasp={"force_n": 20.0})
    sc = scenario(
        "bottle_cap",
        grasp={"force_n": 20.0},
        thread={"friction_torque_nm": fraction * coulomb_torque(weak)},
    )
    f = run(sc, ik, turn_deg=90.0).figures
    if slip_below is not None:
        assert f.slip_deg < slip_below
        assert f.turned_angle_deg == pytest.approx(90.0, abs=2.0)
    else:
        assert f.slip_deg > 45.0
        assert f.turned_angle_deg < 10.0


def test_faucet_past_its_stop_is_caught(ik: IKSolver) -> None:
    sc = scenario("faucet_obstacle")
    f = run(sc, ik, turn_deg=110.0, duration_s=2.0).figures
    failures = judge(sc, f).failures
    stop = (
        "the twist commands 110.0 deg, past the faucet's 90.0 deg end stop (by more than 0.5 deg)"
    )
    assert stop in failures
    # The stop is physical: the handle stays at it and the pads slip by the 20 deg it lacks.
    assert f.executed and not f.end_stop_passed
    assert 89.5 < f.max_object_angle_deg < 90.5
    assert f.turned_angle_deg == pytest.approx(90.0, abs=0.5)
    assert f.slip_deg == pytest.approx(20.0, abs=2.0)
    assert not judge(sc, f).passed


def test_cap_full_turn_with_a_regrasp(ik: IKSolver) -> None:
    sc = scenario("bottle_cap")
    f = run(sc, ik, duration_s=3.0).figures
    verdict = judge(sc, f)
    assert verdict.passed, verdict.failures
    assert f.regrasps == 1
    assert f.turned_angle_deg == pytest.approx(360.0, abs=3.0)
    # the turn-back and the retract start where the stroke ended: no commanded jump of A7
    assert f.peak_joint_speed_deg_s[6] <= 0.8 * f.max_joint_speed_deg_s[6] * 1.01


def test_rejected_twist_is_a_verdict_not_a_crash(ik: IKSolver) -> None:
    sc = scenario("bottle_cap")
    ex = run(sc, ik, allow_regrasp=False)
    assert not ex.figures.executed
    verdict = judge(sc, ex.figures)
    assert not verdict.passed
    assert any("A7 would need" in m for m in verdict.failures)
    assert ex.trace.sim_time.size == 0


def test_obstacle_on_the_path_is_touched_and_reported(ik: IKSolver) -> None:
    sc = scenario("faucet_obstacle")
    T_start, T_pre = sc.T_base_start(), sc.T_base_pregrasp()
    u = np.linspace(0.0, 1.0, 60)
    s = 10 * u**3 - 15 * u**4 + 6 * u**5
    P = T_start[:3, 3] + np.outer(s, T_pre[:3, 3] - T_start[:3, 3])
    Q = np.tile(Rotation.from_matrix(T_pre[:3, :3]).as_quat(), (u.size, 1))
    q = np.array([r.q for r in ik.solve_path(P, Q, ik.solve(P[0], Q[0]).q)])
    tt, TT = ideal_twist(sc, duration_s=1.5)
    client = pb.connect(pb.DIRECT)
    try:
        world = build_world(sc, client)
        f = execute(sc, world, ExecutionPlan(u * 3.0, q, tt, TT), ik=ik).figures
    finally:
        pb.disconnect(client)
    assert f.obstacle_contact
    assert f.clearance_by_obstacle_m["lamp"] <= 0.0
    failures = judge(sc, f).failures
    assert any("contact with obstacle" in m and "lamp" in m for m in failures)
    assert any(m.startswith("executed clearance") for m in failures)
