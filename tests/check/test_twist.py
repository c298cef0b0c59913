"""Twist feasibility before physics: axis kinematics, A7 range and regrasp split, end stop,
wrist speed."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lab.check.twist import (
    STROKE_MAX_DEG,
    WRIST_SPEED_FRACTION,
    TwistProfile,
    axis_kinematics,
    check_twist,
    end_stop_problem,
    plan_twist,
    profile_from_curve,
    repeated,
    stroke_count,
    taught_strokes,
    wrist_limited,
)
from lab.execution import ideal_twist
from lab.paths import SCENARIO_DIR
from lab.scenario import Scenario, load_scenario
from lab.sim.ik import IKSolver


def scenario(name: str, **updates: dict[str, float]) -> Scenario:
    sc = load_scenario(SCENARIO_DIR / f"{name}.yaml")
    changes = {k: getattr(sc, k).model_copy(update=v) for k, v in updates.items()}
    return sc.model_copy(update=changes)


def q_pregrasp(sc: Scenario, ik: IKSolver) -> np.ndarray:
    T = sc.T_base_pregrasp()
    return ik.solve(T[:3, 3], Rotation.from_matrix(T[:3, :3]).as_quat()).q


def _profile(sc: Scenario, turn_deg: float | None = None, duration_s: float = 4.0) -> TwistProfile:
    t, T = ideal_twist(sc, turn_deg=turn_deg, duration_s=duration_s)
    return profile_from_curve(sc, t, T)


def test_a7_yaws_the_tcp_about_the_axis_without_moving_it(ik: IKSolver) -> None:
    q = q_pregrasp(scenario("bolt_m30_nylon"), ik)
    p0, o0 = ik.fk(q)
    q1 = q.copy()
    q1[6] += 0.7
    p1, o1 = ik.fk(q1)
    np.testing.assert_allclose(p1, p0, atol=1e-9)
    rotvec = (Rotation.from_quat(o1) * Rotation.from_quat(o0).inv()).as_rotvec()
    np.testing.assert_allclose(rotvec, [0.0, 0.0, -0.7], atol=1e-6)


def test_jacobian_matches_finite_differences(ik: IKSolver) -> None:
    q = q_pregrasp(scenario("bolt_m30_nylon"), ik)
    lin, ang = ik.jacobian(q)
    assert lin.shape == ang.shape == (3, 7)
    eps = 1e-3  # PyBullet's link states are single precision: a small step drowns in it
    for j in range(7):
        dq = np.zeros(7)
        dq[j] = eps
        p1, _ = ik.fk(q + dq)
        p0, _ = ik.fk(q - dq)
        np.testing.assert_allclose((p1 - p0) / (2 * eps), lin[:, j], atol=1e-4)


def test_axis_kinematics_keeps_the_tcp_on_the_axis(ik: IKSolver) -> None:
    sc = scenario("bolt_m20_steel")
    kin = axis_kinematics(sc, ik, q_pregrasp(sc, ik), -0.004, sc.task.pregrasp_height_m)
    T_obj = sc.T_base_object()
    for h, psi in ((0.0, 0.3), (-0.0021, -2.0), (0.031, 1.0)):
        p, _ = ik.fk(kin.q(h, psi))
        d = p - T_obj[:3, 3]
        radial = d - T_obj[:3, 2] * (d @ T_obj[:3, 2])
        assert np.linalg.norm(radial) < 2e-6
        assert d @ T_obj[:3, 2] == pytest.approx(sc.grip_height_m + h, abs=2e-6)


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
    res, _ = plan_twist(sc, ik, _profile(sc), q_pregrasp(sc, ik), allow_regrasp=allow)
    assert res.feasible is feasible
    assert res.regrasps == regrasps
    if not feasible:
        assert any("A7 would need" in r and "regrasp" in r for r in res.reasons)


def test_regrasp_segments_cover_the_turn_and_turn_back_by_the_symmetry(ik: IKSolver) -> None:
    sc = scenario("bolt_m24_nylon", task={"turn_deg": 900.0})
    profile = _profile(sc, turn_deg=900.0)  # one long profile, split by A7's range alone
    res, kin = plan_twist(sc, ik, profile, q_pregrasp(sc, ik))
    assert res.feasible, res.reasons
    segs = res.segments
    assert len(segs) == 3
    assert segs[0].angle0 == 0.0 and segs[-1].angle1 == pytest.approx(-math.radians(900))
    assert all(a.t1 == b.t0 for a, b in itertools.pairwise(segs))
    for s in segs[:-1]:
        back = s.turn_back_rad
        assert back / res.symmetry_rad == pytest.approx(round(back / res.symmetry_rad))
    assert segs[-1].turn_back_rad == 0.0
    hi = ik.robot.upper[6] - math.radians(sc.checks.joint_margin_deg)
    for s in segs:
        for psi in (s.psi0, s.psi0 + s.angle1 - s.angle0):
            assert abs(kin.q7(psi)) <= hi + 1e-9
    # each stroke turns exactly its segment: a split between two samples is interpolated
    assert segs[0].t1 not in set(profile.t.tolist())
    for s in segs:
        turned = profile.at(s.t1) - profile.at(s.t0)
        assert turned == pytest.approx(s.angle1 - s.angle0, abs=1e-12)


def test_wrist_limited_slows_only_a_too_fast_profile() -> None:
    t = np.linspace(0.0, 1.0, 11)
    fast = TwistProfile(t, np.linspace(0.0, 6.0, 11), 0.0, 0.0)  # 6 rad/s
    slow = wrist_limited(fast, max_a7_speed=math.radians(180))
    rate = np.max(np.abs(np.diff(slow.angle)) / np.diff(slow.t))
    assert rate == pytest.approx(WRIST_SPEED_FRACTION * math.radians(180))
    np.testing.assert_array_equal(slow.angle, fast.angle)
    gentle = TwistProfile(t, np.linspace(0.0, 0.5, 11), 0.0, 0.0)
    assert wrist_limited(gentle, math.radians(180)) is gentle


def test_end_stop_is_a_twist_check_failure(ik: IKSolver) -> None:
    sc = scenario("faucet_obstacle")
    assert end_stop_problem(sc, _profile(sc)) is None
    past = _profile(sc, turn_deg=110.0)
    assert end_stop_problem(sc, past) == (
        "the twist commands 110.0 deg, past the faucet's 90.0 deg end stop (by more than 0.5 deg)"
    )
    assert (
        end_stop_problem(scenario("bolt_m30_nylon"), _profile(scenario("bolt_m30_nylon"))) is None
    )
    t, T = ideal_twist(sc, turn_deg=110.0, duration_s=2.0)
    plan = check_twist(sc, ik, t, T, q_pregrasp(sc, ik))
    assert plan.executable  # the physics shows what the stop does; the verdict fails
    assert plan.failures == (end_stop_problem(sc, plan.profile),)


@pytest.mark.parametrize(
    ("turn_deg", "past"), [(89.7, False), (90.0, False), (90.49, False), (90.51, True)]
)
def test_a_turn_to_the_stop_is_at_the_stop_within_the_stated_tolerance(
    turn_deg: float, past: bool
) -> None:
    sc = scenario("faucet_obstacle")
    t = np.linspace(0.0, 1.0, 11)
    profile = TwistProfile(t, np.linspace(0.0, math.radians(turn_deg), 11), 0.0, 0.0)
    assert (end_stop_problem(sc, profile) is not None) is past


def test_check_twist_rejects_a_one_grip_cap_and_names_a7(ik: IKSolver) -> None:
    sc = scenario("bottle_cap")
    t, T = ideal_twist(sc)
    plan = check_twist(sc, ik, t, T, q_pregrasp(sc, ik), allow_regrasp=False)
    assert not plan.executable
    assert plan.regrasps == 0
    assert any("A7 would need" in f for f in plan.failures)
    ok = check_twist(sc, ik, t, T, q_pregrasp(sc, ik))
    assert ok.executable and ok.regrasps == 1 and ok.failures == ()
    # 360 deg in 4 s asks the wrist for more than 0.8 x 180 deg/s: the profile is slowed
    learned = profile_from_curve(sc, t, T)
    rate = np.max(np.abs(np.diff(learned.angle)) / np.diff(learned.t))
    assert ok.time_scale == pytest.approx(rate / (WRIST_SPEED_FRACTION * math.pi), rel=1e-9)
    assert ok.time_scale > 1.0
    assert ok.profile.t[-1] == pytest.approx(ok.time_scale * learned.t[-1])


@pytest.mark.parametrize(("turn", "strokes"), [(300, 1), (360, 1), (450, 2), (720, 3), (1080, 5)])
def test_turns_beyond_one_motion_are_taught_in_equal_strokes(turn: float, strokes: int) -> None:
    sc = scenario("bolt_m24_nylon", task={"turn_deg": float(turn)})
    assert stroke_count(sc) == strokes
    assert turn / strokes <= (360.0 if strokes == 1 else STROKE_MAX_DEG)


@pytest.mark.parametrize(
    ("turn", "taught", "strokes"), [(300, 300, 1), (300, 150, 2), (720, 240, 3), (720, 180, 4)]
)
def test_the_learned_stroke_is_repeated_until_it_makes_the_turn(
    turn: float, taught: float, strokes: int
) -> None:
    """A teacher who turned in shorter strokes (no room for one) is repeated more often; a
    stroke as long as :func:`stroke_count` says is repeated that many times."""
    sc = scenario("bolt_m24_nylon", task={"turn_deg": float(turn)})
    assert taught_strokes(sc, _profile(sc, turn_deg=taught)) == strokes


def test_a_repeated_stroke_plans_one_grip_per_stroke(ik: IKSolver) -> None:
    sc = scenario("bolt_m24_nylon", task={"turn_deg": 720.0})
    stroke = _profile(sc)
    assert math.degrees(abs(stroke.total)) == pytest.approx(240.0)
    profile = repeated(stroke, 3)
    assert math.degrees(abs(profile.total)) == pytest.approx(720.0)
    assert np.all(np.diff(profile.t) > 0)
    res, _ = plan_twist(sc, ik, profile, q_pregrasp(sc, ik), strokes=3)
    assert res.feasible, res.reasons
    assert res.regrasps == 2
    for i, seg in enumerate(res.segments):
        assert seg.angle1 - seg.angle0 == pytest.approx(stroke.total)
        # each grip starts where a stroke starts: at rest
        assert seg.t0 == pytest.approx(i * float(stroke.t[-1]))


@pytest.mark.parametrize("stated", [None, 0.0, 60.0, -120.0])
def test_the_grasp_yaw_is_the_equivalent_with_the_most_a7_room(
    ik: IKSolver, stated: float | None
) -> None:
    sc = scenario("bolt_m24_nylon", task={"grasp_yaw_deg": stated})
    res, kin = plan_twist(sc, ik, _profile(sc), q_pregrasp(sc, ik))
    choice = res.grasp_yaw
    assert choice is not None and choice.stated_deg == stated
    assert (choice.used_deg - (stated or 0.0)) / 60.0 == pytest.approx(
        round((choice.used_deg - (stated or 0.0)) / 60.0)
    )
    # no other equivalent leaves A7 more room for the stroke
    lo = ik.robot.lower[6] + math.radians(sc.checks.joint_margin_deg)
    hi = ik.robot.upper[6] - math.radians(sc.checks.joint_margin_deg)
    turn = res.segments[0].angle1 - res.segments[0].angle0
    best = -math.inf
    for k in range(-6, 7):
        start = kin.q7(res.segments[0].psi0 + k * math.pi / 3)
        a, b = sorted((start, start - turn))
        best = max(best, min(a - lo, hi - b))
    assert math.radians(choice.a7_room_deg) == pytest.approx(best, abs=1e-9)
    assert "most room" in choice.reason


class _LinearArm:
    """A stand-in IK service whose TCP position is A1..A3 and orientation the rotation vector
    A4..A6 (A7 ignored): Newton's step is exact, so only the clamp limits it."""

    def __init__(self) -> None:
        self.visited: list[np.ndarray] = []

    def fk(self, q):
        self.visited.append(np.array(q, dtype=float))
        return np.asarray(q[:3], dtype=float), Rotation.from_rotvec(q[3:6]).as_quat()

    def jacobian(self, q):
        lin, ang = np.zeros((3, 7)), np.zeros((3, 7))
        lin[:, :3] = np.eye(3)
        ang[:, 3:6] = np.eye(3)  # exact at small rotations, the case here
        return lin, ang


def test_pinned_ik_takes_clamped_steps_and_keeps_the_seeds_turn():
    from lab.check.twist import _pinned_ik

    arm = _LinearArm()
    T = np.eye(4)
    T[:3, 3] = [1.0, 0.0, 0.0]  # A1 must move 1 rad
    q, err = _pinned_ik(arm, T, np.zeros(7), max_step_rad=0.2)
    assert err < 1e-9 and q[0] == pytest.approx(1.0)
    steps = np.abs(np.diff(np.array(arm.visited), axis=0)).max(axis=1)
    assert steps.max() <= 0.2 + 1e-12  # no step jumps further than the clamp
    # A seed one turn away in A1 (the same pose on a real arm) is answered on the seed's turn.
    seed = np.zeros(7)
    seed[0] = 1.0 + 2.0 * np.pi
    T[:3, 3] = [1.0 + 2.0 * np.pi, 0.0, 0.0]
    q, _ = _pinned_ik(_LinearArm(), T, seed)
    assert abs(q[0] - seed[0]) <= np.pi


def test_a_turn_one_grip_cannot_centre_gets_one_more_grip(ik: IKSolver) -> None:
    """300 deg fits A7's 346 deg usable range, but the hex's 60 deg steps can leave the
    stroke's ends up to 30 deg off centre, past the 23 deg of room: where the approach leaves
    A7 so that one grip does not fit, the plan takes a regrasp instead of being rejected."""
    sc = scenario("bolt_m20_nylon")
    q_pre = q_pregrasp(sc, ik)
    profile = _profile(sc)
    one_grip_fails = 0
    for delta in np.radians(np.arange(0.0, 60.0, 10.0)):
        q = q_pre.copy()
        q[6] += delta
        strict, _ = plan_twist(sc, ik, profile, q, allow_regrasp=False)
        if not all("A7 would need" in r for r in strict.reasons):
            continue  # the other joints' self-motion left their range: not this question
        res, _ = plan_twist(sc, ik, profile, q)
        assert res.feasible, res.reasons
        assert res.regrasps == (0 if strict.feasible else 1)
        one_grip_fails += not strict.feasible
    assert one_grip_fails > 0


@pytest.mark.parametrize("hex_angle_deg", [0.0, 12.0, 24.0, 36.0, 48.0])
def test_strokes_that_are_no_multiple_of_the_hex_symmetry_keep_a7_centred(
    ik: IKSolver, hex_angle_deg: float
) -> None:
    """1080 deg in five 216 deg strokes: turning the open hand back by the nearest multiple
    of 60 deg (240) every time walks A7 24 deg a grip towards its limit; the turn-back that
    centres the next stroke keeps every grip inside A7's range, whatever the hex's angle."""
    sc = scenario("bolt_m24_steel", task={"turn_deg": 1080.0})
    stroke = _profile(sc, turn_deg=216.0)
    res, kin = plan_twist(
        sc,
        ik,
        repeated(stroke, 5),
        q_pregrasp(sc, ik),
        object_angle=math.radians(hex_angle_deg),
        strokes=5,
    )
    assert res.feasible, res.reasons
    assert res.regrasps == 4
    lo = ik.robot.lower[6] + math.radians(sc.checks.joint_margin_deg)
    hi = ik.robot.upper[6] - math.radians(sc.checks.joint_margin_deg)
    for s in res.segments:
        for psi in (s.psi0, s.psi0 + s.angle1 - s.angle0):
            assert lo - 1e-9 <= kin.q7(psi) <= hi + 1e-9
    backs = {round(abs(math.degrees(s.turn_back_rad))) for s in res.segments[:-1]}
    assert backs <= {180, 240} and len(backs) == 2  # both, to stay centred
