"""Physics honesty of the executor (issue 6): friction grip, Coulomb border, A7, end stop.

The twist plans here are ideal rotations about the object axis (``ideal_twist``), so these
tests do not depend on the learner; the approach is a short straight drop onto the pre-grasp.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pybullet as pb
import pytest
from scipy.spatial.transform import Rotation

from lab import catalog
from lab.exec.track import JointPath, peak_speed, retime, trim_still_tail
from lab.exec.twist import TwistProfile, axis_kinematics, plan_twist, profile_from_curve
from lab.execute import Execution, ExecutionPlan, execute, ideal_twist
from lab.learn.transfer import transfer_rigid
from lab.paths import SCENARIO_DIR
from lab.scenario import Scenario, load_scenario
from lab.sim.ik import IKSolver
from lab.sim.world import build_world
from lab.verdict import judge

#: Pad friction (robot URDF) for the Coulomb check.
PAD_FRICTION = 1.2


@pytest.fixture(scope="module")
def ik() -> Iterator[IKSolver]:
    solver = IKSolver()
    yield solver
    solver.close()


def scenario(name: str, **updates: dict[str, float]) -> Scenario:
    sc = load_scenario(SCENARIO_DIR / f"{name}.yaml")
    changes = {k: getattr(sc, k).model_copy(update=v) for k, v in updates.items()}
    return sc.model_copy(update=changes)


def short_approach(sc: Scenario, ik: IKSolver, drop_m: float = 0.1) -> tuple[np.ndarray, ...]:
    """A 1 s min-jerk straight drop onto the pre-grasp (joint path by IK, warm starts)."""
    T_pre = sc.T_base_pregrasp()
    start = T_pre[:3, 3] + np.array([0.0, 0.0, drop_m])
    u = np.linspace(0.0, 1.0, 30)
    s = 10 * u**3 - 15 * u**4 + 6 * u**5
    P = start + np.outer(s, T_pre[:3, 3] - start)
    Q = np.tile(Rotation.from_matrix(T_pre[:3, :3]).as_quat(), (u.size, 1))
    q0 = ik.solve(P[0], Q[0]).q
    q = np.array([r.q for r in ik.solve_path(P, Q, q0)])
    return u, q


def run(
    sc: Scenario,
    ik: IKSolver,
    turn_deg: float | None = None,
    duration_s: float = 1.5,
    obstacles: bool = False,
    allow_regrasp: bool = True,
) -> Execution:
    t, q = short_approach(sc, ik)
    tt, TT = ideal_twist(sc, turn_deg=turn_deg, duration_s=duration_s)
    client = pb.connect(pb.DIRECT)
    try:
        world = build_world(sc, client, with_obstacles=obstacles)
        plan = ExecutionPlan(t, q, tt, TT, allow_regrasp=allow_regrasp)
        ex = execute(sc, world, plan, ik=ik)
        # No weld: nothing but contacts may join gripper and object.
        assert pb.getNumConstraints(physicsClientId=client) == 0
        return ex
    finally:
        pb.disconnect(client)


def coulomb_torque(sc: Scenario) -> float:
    """2·μ·F·r for a round part between two pads (μ = product of the two frictions)."""
    mu = PAD_FRICTION * catalog.MATERIALS[sc.object.material].friction
    return 2.0 * mu * sc.grasp.force_n * catalog.CAP_DIAMETER_M / 2.0


# -- kinematics and planning (no physics) ------------------------------------------------------
def test_retime_peaks_at_the_fraction_of_the_speed_limit() -> None:
    t = np.linspace(0.0, 1.0, 50)
    q = np.outer(np.sin(np.pi * t), np.linspace(0.5, 2.0, 7))
    limits = np.radians([98, 98, 100, 130, 140, 180, 180])
    path = retime(t, q, limits, 0.8)
    ratio = peak_speed(path.t, path.q) / limits
    assert ratio.max() == pytest.approx(0.8, rel=1e-9)
    np.testing.assert_array_equal(path.q, q)


def test_a7_yaws_the_tcp_about_the_axis_without_moving_it(ik: IKSolver) -> None:
    sc = scenario("bolt_m30_nylon")
    T = sc.T_base_pregrasp()
    q = ik.solve(T[:3, 3], Rotation.from_matrix(T[:3, :3]).as_quat()).q
    p0, o0 = ik.fk(q)
    q1 = q.copy()
    q1[6] += 0.7
    p1, o1 = ik.fk(q1)
    np.testing.assert_allclose(p1, p0, atol=1e-9)
    rotvec = (Rotation.from_quat(o1) * Rotation.from_quat(o0).inv()).as_rotvec()
    np.testing.assert_allclose(rotvec, [0.0, 0.0, -0.7], atol=1e-6)


def test_axis_kinematics_keeps_the_tcp_on_the_axis(ik: IKSolver) -> None:
    sc = scenario("bolt_m20_steel")
    T = sc.T_base_pregrasp()
    q_pre = ik.solve(T[:3, 3], Rotation.from_matrix(T[:3, :3]).as_quat()).q
    kin = axis_kinematics(sc, ik, q_pre, -0.004, sc.task.pregrasp_height_m)
    T_obj = sc.T_base_object()
    for h, psi in ((0.0, 0.3), (-0.0021, -2.0), (0.031, 1.0)):
        p, _ = ik.fk(kin.q(h, psi))
        d = p - T_obj[:3, 3]
        radial = d - T_obj[:3, 2] * (d @ T_obj[:3, 2])
        assert np.linalg.norm(radial) < 2e-6
        assert d @ T_obj[:3, 2] == pytest.approx(sc.grip_height_m + h, abs=2e-6)


def _profile(sc: Scenario) -> TwistProfile:
    t, T = ideal_twist(sc)
    return profile_from_curve(sc, t, T)


@pytest.mark.parametrize(
    ("name", "allow", "feasible", "regrasps"),
    [
        ("bottle_cap", False, False, 0),
        ("bottle_cap", True, True, 1),
        ("bolt_m30_nylon", False, True, 0),
        ("faucet_obstacle", False, True, 0),
    ],
    ids=["cap-one-shot-rejected", "cap-regrasp-passes", "bolt-300-one-shot", "faucet-90"],
)
def test_plan_time_a7_check(
    ik: IKSolver, name: str, allow: bool, feasible: bool, regrasps: int
) -> None:
    sc = scenario(name)
    T = sc.T_base_pregrasp()
    q_pre = ik.solve(T[:3, 3], Rotation.from_matrix(T[:3, :3]).as_quat()).q
    res, _ = plan_twist(sc, ik, _profile(sc), q_pre, allow_regrasp=allow)
    assert res.feasible is feasible
    assert res.regrasps == regrasps
    if not feasible:
        assert any("A7 would need" in r and "regrasp" in r for r in res.reasons)


def test_ideal_twist_moves_back_onto_its_start_by_the_eq12_transfer() -> None:
    sc = scenario("bolt_m30_nylon")
    _, T = ideal_twist(sc)
    T_taught_start = T[0].copy()
    T_taught_start[:3, 3] += [0.02, -0.03, 0.0]
    shifted = T.copy()
    shifted[:, :3, 3] += [0.02, -0.03, 0.0]
    back = transfer_rigid(T[0], T_taught_start, shifted)
    np.testing.assert_allclose(back, T, atol=1e-12)


# -- physics -----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def bolt_runs(ik: IKSolver) -> tuple[Scenario, Execution, Execution]:
    sc = scenario("bolt_m30_nylon")
    return sc, run(sc, ik, duration_s=3.0), run(sc, ik, duration_s=3.0)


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


def test_same_scenario_and_seed_give_identical_figures(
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
    ("fraction", "holds"), [(0.9, True), (1.1, False)], ids=["0.9-coulomb-holds", "1.1-slips"]
)
def test_slip_border_follows_coulomb(ik: IKSolver, fraction: float, holds: bool) -> None:
    weak = scenario("bottle_cap", grasp={"force_n": 20.0})
    sc = scenario(
        "bottle_cap",
        grasp={"force_n": 20.0},
        thread={"friction_torque_nm": fraction * coulomb_torque(weak)},
    )
    f = run(sc, ik, turn_deg=90.0).figures
    if holds:
        assert f.slip_deg < 0.5
        assert f.turned_angle_deg == pytest.approx(90.0, abs=1.0)
    else:
        assert f.slip_deg > 45.0
        assert f.turned_angle_deg < 10.0


def test_faucet_past_its_stop_is_caught(ik: IKSolver) -> None:
    sc = scenario("faucet_obstacle")
    f = run(sc, ik, turn_deg=110.0, duration_s=2.0).figures
    failures = judge(sc, f).failures
    assert any("past the faucet's 90.0 deg end stop" in m for m in failures)
    # The stop is physical: the handle stays at it (or is reported through it), the pads give.
    assert f.end_stop_passed or f.max_object_angle_deg < 90.5
    assert f.end_stop_passed or f.slip_deg > 2.0
    assert not judge(sc, f).passed


def test_cap_full_turn_with_a_regrasp(ik: IKSolver) -> None:
    sc = scenario("bottle_cap")
    f = run(sc, ik, duration_s=3.0).figures
    verdict = judge(sc, f)
    assert verdict.passed, verdict.failures
    assert f.regrasps == 1
    assert f.turned_angle_deg == pytest.approx(360.0, abs=3.0)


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


def test_trim_still_tail_ends_where_the_path_ends_within_the_tolerance() -> None:
    t = np.linspace(0.0, 20.0, 201)
    s = 1.0 - np.exp(-t)  # moves, then creeps towards 1 for a long still tail
    q = np.outer(s, np.linspace(0.5, 2.0, 7))
    path = trim_still_tail(JointPath(t, q), 1e-5)
    assert path.duration < 0.7 * t[-1]
    np.testing.assert_array_equal(path.q[-1], q[-1])
    np.testing.assert_array_equal(path.q[:-1], q[: path.q.shape[0] - 1])
    k = path.q.shape[0] - 1
    assert np.max(np.abs(q[k:] - q[-1])) <= 1e-5 < np.max(np.abs(q[k - 1] - q[-1]))
    # A path still moving at its end is kept whole.
    moving = trim_still_tail(JointPath(t, np.outer(t, np.ones(7))), 1e-5)
    np.testing.assert_array_equal(moving.t, t)


def test_bounded_clearance_query_equals_the_unbounded_one(ik: IKSolver) -> None:
    from lab.exec.runner import CLEARANCE_RANGE_M, Runner

    sc = scenario("faucet_obstacle")
    _, q = short_approach(sc, ik, drop_m=0.3)
    client = pb.connect(pb.DIRECT)
    try:
        world = build_world(sc, client)
        run = Runner(world)
        (lamp,) = world.obstacles.values()
        for qi in q[::3]:
            world.robot.set_arm(qi)
            pb.performCollisionDetection(physicsClientId=client)
            pts = pb.getClosestPoints(
                world.robot.body, lamp, CLEARANCE_RANGE_M, physicsClientId=client
            )
            assert run._clearance_to(lamp) == min((p[8] for p in pts), default=CLEARANCE_RANGE_M)
    finally:
        pb.disconnect(client)
