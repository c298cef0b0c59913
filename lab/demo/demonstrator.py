"""The scripted 'human' who hand-guides the simulated robot, and what the robot records.

Why a simulated drag: the learner must see data like the paper's (section 4.1): the robot's
own measured end-effector pose every 0.1 s, with uneven speed, a route that differs per
demonstration, tremor, drift and a few singular points. So the script moves a *hand target*
and the robot follows it in its own small simulation (:mod:`lab.sim.hand_guiding`):

1. A nominal joint path per phase, planned once per scenario on the IK shadow
   (:class:`lab.sim.ik.IKSolver`): the approach from ``T_base_start`` to the teaching pre-grasp,
   and the twist from the teaching grasp (``turn_sign · turn_deg`` about the object axis while
   advancing ``expected_advance_m`` along it). The teaching copy of the task is the scenario's
   shifted by ``demonstrator.teach_offset_m``; obstacles are absent. For the twist, A7 is first
   wound towards the limit it turns away from and the redundancy (null space) keeps winding
   while the wrist turns, which is what lets a 360° cap turn fit A7's 350° range.
2. Per demonstration, all from the Generator (:mod:`lab.demo.noise`): duration, an uneven
   progress profile with hesitations, a smooth route deviation, slow drift (these shape the
   hand target at every sample, solved by IK warm-started from the previous sample), and
   band-limited tremor, mapped into joint space at the physics rate through the Jacobian's
   pseudo-inverse (IK per sample, not per physics step).
3. The robot tracks the hand (:class:`lab.sim.hand_guiding.HandGuidingRig`: a lagged,
   speed- and torque-limited joint position control, gravity compensated as in real
   hand-guiding) and records its own ``tcp_pose()`` every ``sample_period_s``; then sensor
   glitches are added to the recorded positions only (the robot never moved there).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation, Slerp

from lab.check.twist import stroke_count
from lab.demo import noise
from lab.demo.data import Demonstration, DemoSet, Phase
from lab.models.objects import object_model
from lab.scenario import Demonstrator, Scenario
from lab.sim.hand_guiding import SIM_DT_S, HandGuidingRig, ShadowArm
from lab.sim.ik import IKSolver

#: A tremor of the hand (held about this far from the TCP) tilts the tool by amplitude/lever.
HAND_LEVER_M = 0.3
#: In the twist the hand stays close to the axis: its route deviates this fraction as much.
TWIST_ROUTE_FRACTION = 0.25
#: Joints are kept at least this far from their limits (rad) by the planned paths.
JOINT_MARGIN_RAD = np.radians(3.0)
#: Resolution of the nominal joint paths (points over progress 0..1).
NOMINAL_POINTS = 91
#: Before a twist, A7 is wound up to this far from the limit it turns away from (rad).
WIND_UP_MARGIN_RAD = np.radians(5.0)
#: Strokes the teacher may add to :func:`lab.check.twist.stroke_count` when no grip leaves the
#: wrist room for the stroke (one more halves a one-stroke turn: always room then).
MORE_STROKES = 1
#: During the twist, the other joints' pull to mid-range relative to A7's pull to its start side.
TWIST_CENTRING = 0.1
#: Largest joint change of one IK (Newton) step (rad).
NEWTON_STEP_MAX_RAD = 0.3
#: Largest null-space step per IK iteration (rad), so the redundancy moves smoothly.
NS_STEP_MAX_RAD = 0.03


class DemonstrationError(ValueError):
    """The scripted teacher cannot demonstrate this scenario (names scenario, phase, problem)."""

    def __init__(self, scenario: str, phase: str, problem: str) -> None:
        self.scenario, self.phase, self.problem = scenario, phase, problem
        super().__init__(f"{scenario}: {phase} demonstration: {problem}")

    def __reduce__(self) -> tuple:
        return type(self), (self.scenario, self.phase, self.problem)


# --------------------------------------------------------------------------------------------
# Poses of the teaching task (pure geometry)


def _shifted(T: np.ndarray, offset: np.ndarray) -> np.ndarray:
    T = T.copy()
    T[:3, 3] += offset
    return T


@dataclass(frozen=True)
class _Route:
    """A nominal TCP route over progress s in [0, 1]: ``pose(s) -> (P (n,3) m, Q (n,4) xyzw)``."""

    phase: Phase
    pose: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
    speed_kind: str
    duration_s: tuple[float, float]
    route_scale: float


def _approach_route(sc: Scenario) -> _Route:
    T0 = sc.T_base_start()
    T1 = _shifted(sc.T_base_pregrasp(), np.asarray(sc.demonstrator.teach_offset_m))
    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([T0[:3, :3], T1[:3, :3]])))

    def pose(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        P = T0[:3, 3][None, :] + s[:, None] * (T1[:3, 3] - T0[:3, 3])[None, :]
        return P, slerp(np.clip(s, 0.0, 1.0)).as_quat()

    d = sc.demonstrator
    return _Route("approach", pose, "bell", d.approach_duration_s, 1.0)


def _twist_route(sc: Scenario, yaw_shift: float = 0.0, strokes: int | None = None) -> _Route:
    """The teaching twist: one of ``strokes`` equal strokes (default
    :func:`lab.check.twist.stroke_count`) from the grasp turned by ``yaw_shift`` rad about the
    object axis (a symmetric equivalent of it)."""
    off = np.asarray(sc.demonstrator.teach_offset_m)
    T_obj = _shifted(sc.T_base_object(), off)
    T_grasp = _shifted(sc.T_base_grasp(), off)
    R_shift = np.eye(4)
    R_shift[:3, :3] = Rotation.from_euler("z", yaw_shift).as_matrix()
    T_obj_grasp = R_shift @ np.linalg.inv(T_obj) @ T_grasp
    strokes = stroke_count(sc) if strokes is None else strokes
    angle = sc.turn_sign * np.radians(sc.task.turn_deg) / strokes
    advance = sc.expected_advance_m / strokes

    def pose(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        R_turn = Rotation.from_euler("z", (angle * s)[:, None]).as_matrix()  # object axis
        M = np.zeros((s.size, 4, 4))
        M[:, :3, :3] = R_turn
        M[:, 2, 3] = advance * s
        M[:, 3, 3] = 1.0
        T = T_obj[None] @ M @ T_obj_grasp[None]
        return T[:, :3, 3], Rotation.from_matrix(T[:, :3, :3]).as_quat()

    d = sc.demonstrator
    return _Route("twist", pose, "plateau", d.twist_duration_s, TWIST_ROUTE_FRACTION)


# --------------------------------------------------------------------------------------------
# Differential IK on the IK shadow (warm-started, optionally with a null-space objective)


def _quat_error(q_target: np.ndarray, q_current: np.ndarray) -> np.ndarray:
    """Rotation vector (rad, base frame) taking ``q_current`` to ``q_target`` (xyzw)."""
    x1, y1, z1, w1 = q_target
    x2, y2, z2, w2 = -q_current[0], -q_current[1], -q_current[2], q_current[3]
    # q_target * conj(q_current)
    w = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    v = np.array(
        [
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )
    if w < 0:
        w, v = -w, -v
    s = float(np.linalg.norm(v))
    if s < 1e-12:
        return 2.0 * v
    return v * (2.0 * np.arctan2(s, w) / s)


class _Kinematics:
    """Newton steps for the arm, on the TCP pose and Jacobian of the IK solver's shadow."""

    def __init__(self, ik: IKSolver) -> None:
        arm = ShadowArm(ik)
        self.jacobian = arm.jacobian
        self.fk = arm.fk
        self.lower, self.upper = arm.lower, arm.upper

    def error(self, q: np.ndarray, p: np.ndarray, quat: np.ndarray) -> np.ndarray:
        pos, orn = self.fk(q)
        return np.concatenate([p - pos, _quat_error(quat, orn)])

    def newton(
        self,
        q: np.ndarray,
        p: np.ndarray,
        quat: np.ndarray,
        iterations: int,
        ns_gradient: Callable[[np.ndarray], np.ndarray] | None = None,
        ns_gain: float = 0.0,
        lock_a7: bool = False,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Damped least-squares steps towards the pose, plus ``ns_gain``·(null-space projection
        of ``ns_gradient(q)``, at most ``NS_STEP_MAX_RAD`` a step); ``lock_a7`` solves with A7
        held (the other six joints find the self-motion point with that A7 angle).

        Returns q, the error (6,) at q (m, rad) and pinv(J) (7, 6) of the last step.
        """
        J_pinv = np.zeros((7, 6))
        for _ in range(iterations):
            e = self.error(q, p, quat)
            J = self.jacobian(q)
            if lock_a7:
                J[:, 6] = 0.0
            J_pinv = J.T @ np.linalg.inv(J @ J.T + 1e-8 * np.eye(6))
            dq = J_pinv @ e
            big = float(np.max(np.abs(dq)))
            if big > NEWTON_STEP_MAX_RAD:  # far from the answer: damp, do not jump branches
                dq *= NEWTON_STEP_MAX_RAD / big
            if ns_gradient is not None and ns_gain:
                g = ns_gradient(q)
                step = ns_gain * (g - J_pinv @ (J @ g))
                norm = float(np.linalg.norm(step))
                if norm > NS_STEP_MAX_RAD:
                    step *= NS_STEP_MAX_RAD / norm
                dq += step
            q = q + dq
        return q, self.error(q, p, quat), J_pinv

    def margin(self, q: np.ndarray) -> np.ndarray:
        """Distance of each joint to its nearer limit (rad; negative outside)."""
        return np.minimum(q - self.lower, self.upper - q)


def _limit_gradient(lower: np.ndarray, upper: np.ndarray, centre: np.ndarray, weight: np.ndarray):
    """Null-space objective: pull joints towards ``centre``, pushed harder near the limits."""
    half = 0.5 * (upper - lower)

    def gradient(q: np.ndarray) -> np.ndarray:
        m_lo = np.maximum(q - lower, 0.05)
        m_hi = np.maximum(upper - q, 0.05)
        barrier = 0.02 * (1.0 / m_lo**2 - 1.0 / m_hi**2)
        return -weight * (q - centre) / half**2 + barrier

    return gradient


@dataclass(frozen=True)
class _Nominal:
    """A nominal joint path over progress (the branch every demonstration of a phase follows)."""

    route: _Route
    s: np.ndarray  # (m,)
    q: np.ndarray  # (m, 7) rad

    def q_at(self, s: float) -> np.ndarray:
        """(7,) rad on the nominal path at progress ``s`` (linear between grid points)."""
        i = int(np.clip(np.searchsorted(self.s, s) - 1, 0, self.s.size - 2))
        w = (s - self.s[i]) / (self.s[i + 1] - self.s[i])
        return (1.0 - w) * self.q[i] + w * self.q[i + 1]


def _plan(
    kin: _Kinematics, route: _Route, q0: np.ndarray, gradient, gain: float, sc: Scenario
) -> tuple[np.ndarray, float, float]:
    s = np.linspace(0.0, 1.0, NOMINAL_POINTS)
    P, Q = route.pose(s)
    q = q0.copy()
    out = np.empty((s.size, 7))
    worst_err = 0.0
    for i in range(s.size):
        q, e, _ = kin.newton(q, P[i], Q[i], 2, gradient, gain)
        out[i] = q
        worst_err = max(worst_err, float(np.linalg.norm(e[:3])), 0.1 * float(np.linalg.norm(e[3:])))
    return out, float(np.min(kin.margin(out))), worst_err


def _plan_approach(kin: _Kinematics, ik: IKSolver, sc: Scenario) -> _Nominal:
    """The approach's nominal path from the IK start posture, or, when that path leaves the
    joint limits, from the best of the start's other branches (shoulder, elbow, wrist flips).

    A target near A1's ±170 deg seam (the shipped bolts sit at about 187 deg azimuth) reached
    forwards from the start needs A1 past its limit once the fixture tilts the pre-grasp
    further round (bolt_m20_tilted tilted 25 deg about x, about -y or between: 2-9 deg past);
    from another branch it fits. A human would stand on the other side.
    """
    route = _approach_route(sc)
    P0, Q0 = route.pose(np.array([0.0]))
    start = ik.solve(P0[0], Q0[0])
    mid = 0.5 * (kin.lower + kin.upper)
    grad = _limit_gradient(kin.lower, kin.upper, mid, np.ones(7))
    q, margin, err = _plan(kin, route, start.q, grad, 0.02, sc)
    if margin < 0.0 or err > 1e-4:
        for branch in _branch_variants(start.q, kin.lower, kin.upper):
            if np.allclose(branch, start.q, atol=1e-6):
                continue
            q_b, margin_b, err_b = _plan(kin, route, branch, grad, 0.02, sc)
            if err_b <= 1e-4 and (margin_b > margin or err > 1e-4):
                q, margin, err = q_b, margin_b, err_b
    _check_plan(sc, "approach", margin, err)
    return _Nominal(route, np.linspace(0.0, 1.0, NOMINAL_POINTS), q)


def _wrap(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Each joint by multiples of 2π into (-π, π], then into its limits where that fits."""
    v = (q + np.pi) % (2.0 * np.pi) - np.pi
    for j in range(v.size):
        if v[j] > upper[j] and v[j] - 2 * np.pi >= lower[j]:
            v[j] -= 2 * np.pi
        elif v[j] < lower[j] and v[j] + 2 * np.pi <= upper[j]:
            v[j] += 2 * np.pi
    return v


def _branch_variants(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> list[np.ndarray]:
    """The same TCP pose on the other branches of the arm: shoulder, elbow and wrist flips
    ((q1+π, -q2, q3+π), (q3+π, -q4, q5+π), (q5+π, -q6, q7+π)), wrapped into the limits."""
    flips = (
        (np.array([np.pi, 0, np.pi, 0, 0, 0, 0]), 1),
        (np.array([0, 0, np.pi, 0, np.pi, 0, 0]), 3),
        (np.array([0, 0, 0, 0, np.pi, 0, np.pi]), 5),
    )
    out = []
    for mask in range(8):
        v = q.copy()
        for bit, (add, neg) in enumerate(flips):
            if mask >> bit & 1:
                v = v + add
                v[neg] = -v[neg]
        v = _wrap(v, lower, upper)
        if np.all(v >= lower) and np.all(v <= upper):
            out.append(v)
    return out


def _grip_shifts(sc: Scenario) -> list[float]:
    """Yaw shifts [rad] to the grasp's symmetric equivalents, the stated grasp first, then by
    size: a human grips the part the way the twist fits (as the executor does)."""
    sym = object_model(sc).symmetry_rad
    step = sym if sym > 0 else np.pi / 6  # a round part: any yaw; try every 30 deg
    k = round(2 * np.pi / step)
    shifts = [i * step for i in range(-(k // 2), k - k // 2)]
    return sorted(shifts, key=lambda x: (abs(x), x))


def _plan_twist(kin: _Kinematics, ik: IKSolver, sc: Scenario) -> _Nominal:
    """The twist's nominal path from the first of the grasp's symmetric equivalents (stated
    grasp first) whose path keeps every joint inside its limits; else the first problem.

    When no equivalent leaves the wrist room for the stroke (a hex offers a grip every 60 deg,
    and a 300 deg stroke fits A7 only from a 46 deg window of start yaws), the teacher turns in
    one stroke more, as a person would: grip, turn, let go, turn back, grip again. The learner
    learns the shorter stroke and the twist check repeats it as often as the task needs
    (:func:`lab.check.twist.taught_strokes`).
    """
    problem: DemonstrationError | None = None
    first = stroke_count(sc)
    for strokes in range(first, first + MORE_STROKES + 1):
        for shift in _grip_shifts(sc):
            try:
                nominal = _plan_twist_at(kin, ik, sc, shift, strokes)
            except DemonstrationError as exc:
                problem = problem or exc
                continue
            return nominal  # _check_plan passed: every joint inside its limits
    assert problem is not None
    raise problem


def _plan_twist_at(
    kin: _Kinematics, ik: IKSolver, sc: Scenario, yaw_shift: float, strokes: int
) -> _Nominal:
    """Wind A7 towards the limit it turns away from, then turn; pick the best-margin start.

    The stroke needs about its angle of A7; the start is chosen among the arm's branches
    (flips) with A7 nearest that limit, wound further in the null space, and the null-space
    objective keeps winding during the turn. Returns the path (its joint margins checked).
    """
    route = _twist_route(sc, yaw_shift, strokes)
    P0, Q0 = route.pose(np.array([0.0]))
    res = ik.solve(P0[0], Q0[0])
    if not res.ok(1e-4):
        raise DemonstrationError(
            sc.name, "twist", "no IK solution within the limits at the teaching grasp pose"
        )
    # Which way A7 turns: its axis (the Jacobian's angular column) against the turn.
    turn_vec = sc.T_base_object()[:3, 2] * sc.turn_sign * np.radians(sc.task.turn_deg) / strokes
    mid = 0.5 * (kin.lower + kin.upper)
    weight = np.full(7, TWIST_CENTRING)
    weight[6] = 1.0
    best: tuple[float, float, np.ndarray] | None = None
    candidates = []
    for branch in _branch_variants(res.q, kin.lower, kin.upper):
        up = float(kin.jacobian(branch)[3:, 6] @ turn_vec) > 0  # A7 increases during the turn
        wound = branch.copy()
        wound[6] = kin.lower[6] + WIND_UP_MARGIN_RAD if up else kin.upper[6] - WIND_UP_MARGIN_RAD
        # The branch as it is, and wound up: A7 set near its start-side limit, the rest of the
        # arm found by IK from there (another point of the self-motion, or another branch).
        for seed, lock in ((branch, False), (wound, True)):
            v, e, _ = kin.newton(seed, P0[0], Q0[0], 25, lock_a7=lock)
            v = _wrap(v, kin.lower, kin.upper)
            if np.linalg.norm(e[:3]) > 1e-5 or np.min(kin.margin(v)) < JOINT_MARGIN_RAD:
                continue
            if any(np.allclose(v, c[2], atol=1e-3) for c in candidates):
                continue
            room = (kin.upper[6] - v[6]) if up else (v[6] - kin.lower[6])
            candidates.append((-room, len(candidates), v, up))
    for _, _, v, up in sorted(candidates, key=lambda c: c[:2]):
        centre = mid.copy()
        centre[6] = kin.lower[6] if up else kin.upper[6]
        grad = _limit_gradient(kin.lower, kin.upper, centre, weight)
        path, margin, err = _plan(kin, route, v, grad, 1.0, sc)
        if err < 1e-4 and (best is None or margin > best[0]):
            best = (margin, err, path)
        if best is not None and best[0] >= JOINT_MARGIN_RAD:
            break
    if best is None:
        raise DemonstrationError(sc.name, "twist", "no IK path along the turn")
    _check_plan(sc, "twist", best[0], best[1])
    return _Nominal(route, np.linspace(0.0, 1.0, NOMINAL_POINTS), best[2])


def _check_plan(sc: Scenario, phase: str, margin: float, err: float) -> None:
    if err > 1e-4:
        raise DemonstrationError(
            sc.name, phase, f"the nominal path is not reachable (IK residual {err * 1e3:.2f} mm)"
        )
    if margin < 0.0:
        raise DemonstrationError(
            sc.name,
            phase,
            f"the nominal path leaves the joint limits by {np.degrees(-margin):.1f} deg "
            "(turn too large for the wrist, or the task out of the arm's range)",
        )


# --------------------------------------------------------------------------------------------
# One demonstration


@dataclass(frozen=True)
class _Hand:
    """The hand's plan for one demonstration (fine grid, n_fine = (n - 1)·substeps + 1)."""

    n: int
    substeps: int
    dt: float
    s: np.ndarray  # (n_fine,)
    offset: np.ndarray  # (n_fine, 3) m, route deviation + drift
    tremor: np.ndarray  # (n_fine, 6) m and rad
    glitch_offsets: np.ndarray  # (n, 3) m
    truth: dict


def _draw_hand(rng: np.random.Generator, d: Demonstrator, route: _Route) -> _Hand:
    """All the random draws of one demonstration.

    Each ingredient draws from its own child generator (spawned in a fixed order), so changing
    one (e.g. the physics step, which sets the tremor grid) leaves the others as they were.
    """
    g_duration, g_speed, g_route, g_drift, g_tremor, g_glitch = rng.spawn(6)
    period = d.sample_period_s
    substeps = max(1, round(period / SIM_DT_S))
    dt = period / substeps
    duration = float(g_duration.uniform(*route.duration_s))
    n = max(3, round(duration / period))
    t = np.arange((n - 1) * substeps + 1) * dt
    prog = noise.progress_profile(g_speed, t, route.speed_kind, d.speed_variation, d.hesitations)
    dev = noise.route_deviation(g_route, prog.s, d.route_deviation_m * route.route_scale)
    drift = noise.slow_drift(g_drift, t / t[-1], d.drift_mm * 1e-3)
    amp = float(g_tremor.uniform(*d.tremor_amplitude_mm)) * 1e-3
    tremor = noise.band_limited_tremor(g_tremor, t.size, dt, d.tremor_band_hz, amp, channels=6)
    tremor[:, 3:] /= HAND_LEVER_M
    size = (d.glitch_size_mm[0] * 1e-3, d.glitch_size_mm[1] * 1e-3)
    glitch_offsets, hit = noise.sensor_glitches(g_glitch, n, d.glitches, size)
    truth = {
        "duration_s": (n - 1) * period,
        "tremor_amplitude_m": amp,
        "hesitation_times_s": prog.hesitation_times_s,
        "glitch_indices": hit,
        "glitch_events": sum(1 for i in hit if i - 1 not in hit),
    }
    return _Hand(n, substeps, dt, prog.s, dev + drift, tremor, glitch_offsets, truth)


def _knot_ik(
    kin: _Kinematics,
    nominal: _Nominal,
    sc: Scenario,
    P: np.ndarray,
    Q: np.ndarray,
    s_k: np.ndarray,
    index: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Joint posture and pinv(J) at every hand sample; raises when a target is out of reach."""
    route = nominal.route
    n = len(s_k)
    # IK per sample, warm-started from the previous sample shifted along the nominal branch.
    q_knots = np.empty((n, 7))
    pinv = np.empty((n, 7, 6))
    q_prev = nominal.q_at(0.0)
    s_prev = 0.0
    for i in range(n):
        warm = q_prev + nominal.q_at(s_k[i]) - nominal.q_at(s_prev)
        q, e, J_pinv = kin.newton(warm, P[i], Q[i], 1)
        if np.linalg.norm(e[:3]) > 1e-5:
            q, e, J_pinv = kin.newton(q, P[i], Q[i], 4)
        if np.linalg.norm(e[:3]) > 1e-3 or np.min(kin.margin(q)) < 0:
            raise DemonstrationError(
                sc.name,
                route.phase,
                f"demonstration {index}: hand target at sample {i} not reachable within limits",
            )
        q_knots[i], pinv[i] = q, J_pinv
        q_prev, s_prev = q, s_k[i]
    return q_knots, pinv


def _desired_path(hand: _Hand, q_knots: np.ndarray, pinv: np.ndarray) -> np.ndarray:
    """Joint path on the physics grid: a spline through the samples plus the hand's tremor."""
    k = hand.substeps
    # Smooth joint path through the samples; tremor enters at the physics rate via pinv(J).
    t_knots = np.arange(hand.n) * (hand.dt * k)
    t_fine = np.arange(hand.s.size) * hand.dt
    q_des = CubicSpline(t_knots, q_knots, bc_type="clamped", axis=0)(t_fine)
    w = (t_fine / (hand.dt * k)) % 1.0
    lo = np.minimum(np.arange(hand.s.size) // k, hand.n - 1)
    hi = np.minimum(lo + 1, hand.n - 1)
    pinv_fine = (1.0 - w)[:, None, None] * pinv[lo] + w[:, None, None] * pinv[hi]
    q_des += np.einsum("nij,nj->ni", pinv_fine, hand.tremor)
    return q_des


def _demonstrate_one(
    rig: HandGuidingRig,
    kin: _Kinematics,
    nominal: _Nominal,
    sc: Scenario,
    rng: np.random.Generator,
    index: int,
) -> Demonstration:
    d = sc.demonstrator
    route = nominal.route
    hand = _draw_hand(rng, d, route)
    k = hand.substeps
    knots = np.arange(hand.n) * k
    s_k = hand.s[knots]
    P, Q = route.pose(s_k)
    P = P + hand.offset[knots]
    q_knots, pinv = _knot_ik(kin, nominal, sc, P, Q, s_k, index)
    q_des = _desired_path(hand, q_knots, pinv)
    Pm, Qm, peak = rig.follow(q_des, hand.dt, k)
    Pm = Pm + hand.glitch_offsets
    period = d.sample_period_s
    meta = {
        "scenario": sc.name,
        "frame": "base",
        "seed": sc.seed,
        "index": index,
        "sample_period_s": period,
        "source": "lab.demo.demonstrator",
    }
    truth = {**hand.truth, "peak_speed_fraction": peak}
    return Demonstration(
        t=np.arange(hand.n) * period,
        position=Pm,
        quat_xyzw=Qm,
        phase=route.phase,
        meta=meta,
        truth=truth,
    )


def demonstrate(
    scenario: Scenario, rng: np.random.Generator, ik: IKSolver | None = None
) -> DemoSet:
    """Teach the scenario's task by simulated drag demonstrations.

    Parameters
    ----------
    scenario : the validated scenario; its ``demonstrator`` block sets counts and noise.
    rng : the stage's Generator; each demonstration gets a child (``rng.spawn``) in the fixed
        order approach 0.., twist 0.., so counts do not reshuffle the other demonstrations.
    ik : an IK shadow to reuse (one is created and closed otherwise).

    Returns
    -------
    DemoSet with ``approach_count`` approach and ``twist_count`` twist demonstrations, poses
    measured on the robot every ``sample_period_s`` in the base frame.
    """
    d = scenario.demonstrator
    own_ik = ik is None
    solver = IKSolver() if ik is None else ik
    rig = HandGuidingRig()
    try:
        kin = _Kinematics(solver)
        approach_nom = _plan_approach(kin, solver, scenario)
        twist_nom = _plan_twist(kin, solver, scenario)
        children = rng.spawn(d.approach_count + d.twist_count)
        approach = tuple(
            _demonstrate_one(rig, kin, approach_nom, scenario, children[i], i)
            for i in range(d.approach_count)
        )
        twist = tuple(
            _demonstrate_one(rig, kin, twist_nom, scenario, children[d.approach_count + i], i)
            for i in range(d.twist_count)
        )
    finally:
        rig.close()
        if own_ik:
            solver.close()
    return DemoSet(approach=approach, twist=twist)
