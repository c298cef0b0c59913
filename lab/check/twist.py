"""Twist feasibility, decided before physics: the angle profile, the grip yaw, the regrasp split.

Why a profile and not the raw curve: the object's axis is fixed by the thread, and a
position-controlled arm has no compliance, so commanding the learned curve's small off-axis
wobble (tremor the GMR did not remove) would push the pads against the thread's bearings. The
skill's content is *how the angle evolves in time*; the executor keeps the TCP on the axis and
follows that profile, and the off-axis deviation of the curve is reported (``TwistProfile``).

:func:`check_twist` is the one entry point. It slows the profile down uniformly if it asks A7
for more than ``WRIST_SPEED_FRACTION`` of its data-sheet speed, and checks the turn against the
object's end stop (``lab.models.objects``). A7 (±175°) limits how far one grip can turn:
``plan_twist`` picks the grasp yaw among the gripped part's symmetric equivalents (hex: 60°,
faucet tab: 180°, round cap: any) so the turn fits, and when it cannot, splits the turn into
segments with a regrasp between them (release, turn back by a multiple of the symmetry,
re-grip). Every segment is checked by IK along the turn with warm starts and *unwrapped*
joints: IK answers wrapped by 2π would hide that A7 has to pass its limit. The executor
(``lab.execution``) executes the :class:`TwistPlan` it is given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from lab.models.grasp import grip_pose, tcp_yaw_in_object
from lab.models.objects import END_STOP_TOLERANCE_DEG, object_model
from lab.scenario import Scenario
from lab.sim.ik import IKSolver

JOINT_NAMES = tuple(f"A{i}" for i in range(1, 8))
#: Peak A7 speed of the twist profile and of the wrist moves, as a fraction of its data sheet.
WRIST_SPEED_FRACTION = 0.8
#: Longest turn taught in one hand-guided motion [deg]: A7's 350 deg range, wound up in the
#: null space, holds one full turn. A longer task is taught and executed as equal strokes.
ONE_MOTION_MAX_DEG = 360.0
#: Largest stroke of a task taught in strokes [deg]: one grip, with room for the grip yaw's
#: symmetric steps (hex: 60 deg) and A7's margin inside its ±175 deg.
STROKE_MAX_DEG = 240.0


def stroke_count(scenario: Scenario) -> int:
    """How many equal strokes the task is taught and executed in (1 up to a full turn).

    A human turns a long way in strokes: grip, turn as far as the wrist allows, let go, turn
    the hand back, grip again. The demonstrator teaches one stroke, the learner learns it,
    and the executor repeats it this many times with a regrasp between strokes.
    """
    turn = scenario.task.turn_deg
    if turn <= ONE_MOTION_MAX_DEG:
        return 1
    return math.ceil(turn / STROKE_MAX_DEG - 1e-9)


def taught_strokes(scenario: Scenario, learned: TwistProfile) -> int:
    """How many times the executor repeats a learned stroke: :func:`stroke_count`, or more
    when the demonstrations taught a shorter stroke (a teacher whose wrist had no room for
    the stroke turned in one stroke more; a user's recorded strokes), so that the strokes
    together make the task's turn. ``learned``: :func:`profile_from_curve` of the stroke."""
    angle = abs(math.degrees(float(learned.angle[-1] - learned.angle[0])))
    taught = round(scenario.task.turn_deg / angle) if angle > 1.0 else 1
    return max(stroke_count(scenario), taught)


def repeated(profile: TwistProfile, times: int) -> TwistProfile:
    """``profile`` (one stroke, at rest at both ends) followed by ``times - 1`` copies of it,
    each continuing from where the previous one ended."""
    if times == 1:
        return profile
    t, a = profile.t, profile.angle
    ts, angles = [t], [a]
    for k in range(1, times):
        ts.append(t[1:] + k * float(t[-1]))
        angles.append(a[1:] + k * float(a[-1] - a[0]))
    return TwistProfile(
        np.concatenate(ts), np.concatenate(angles), profile.off_axis_m, profile.tilt_rad
    )


@dataclass(frozen=True)
class TwistProfile:
    """The learned twist reduced to what the executor follows.

    ``t (m,)`` s from 0; ``angle (m,)`` rad, rotation of the TCP about the object's +z relative
    to the first sample (unwrapped); ``off_axis_m`` and ``tilt_rad`` are the curve's largest
    distance from the object axis and tilt of the tool axis from it (reported, not commanded).
    """

    t: np.ndarray
    angle: np.ndarray
    off_axis_m: float
    tilt_rad: float

    @property
    def total(self) -> float:
        return float(self.angle[-1] - self.angle[0])

    def at(self, time: float) -> float:
        return float(np.interp(time, self.t, self.angle))


@dataclass(frozen=True)
class Segment:
    """One gripped part of the turn: profile time ``[t0, t1]`` s, grip yaw ``psi0`` rad."""

    t0: float
    t1: float
    angle0: float
    angle1: float
    psi0: float
    turn_back_rad: float  # turned back while open after this segment; 0 for the last


def _wrap_deg(a: float) -> float:
    """``a`` deg wrapped into (-180, 180]."""
    return 180.0 - (180.0 - a) % 360.0


@dataclass(frozen=True)
class GraspYawChoice:
    """Which grasp yaw the executor grips at first, and why (the report's ``grasp_yaw``).

    ``stated_deg`` is the scenario's ``task.grasp_yaw_deg`` (None: the lab chose);
    ``used_deg`` the yaw about the object axis, in the object's frame, of the first grip: the
    symmetric equivalent (every ``symmetry_deg``; 0 = round, any yaw) of the stated (or 0)
    yaw that centres the first stroke in A7's usable range; ``a7_room_deg`` what that leaves
    A7 at the nearer end of the stroke.
    """

    stated_deg: float | None
    used_deg: float
    a7_room_deg: float
    symmetry_deg: float

    @property
    def reason(self) -> str:
        what = "the stated yaw's" if self.stated_deg is not None else "the"
        sym = (
            "any yaw (round part)"
            if self.symmetry_deg == 0
            else (f"equivalents every {self.symmetry_deg:g} deg")
        )
        return (
            f"{what} grip among {sym} that leaves A7 the most room for the first stroke "
            f"({self.a7_room_deg:.1f} deg to its usable limit)"
        )

    def as_dict(self) -> dict[str, object]:
        return {
            "stated_deg": self.stated_deg,
            "used_deg": self.used_deg,
            "a7_room_deg": self.a7_room_deg,
            "reason": self.reason,
        }


@dataclass(frozen=True)
class SegmentPlan:
    """Segments of the turn, the regrasp count, and why it is infeasible (empty if fine)."""

    feasible: bool
    reasons: tuple[str, ...]
    segments: tuple[Segment, ...]
    symmetry_rad: float
    grasp_yaw: GraspYawChoice | None = None

    @property
    def regrasps(self) -> int:
        return max(len(self.segments) - 1, 0)


def profile_from_curve(scenario: Scenario, t: np.ndarray, T_curve: np.ndarray) -> TwistProfile:
    """Angle profile of a TCP curve ``T_curve (m,4,4)`` (base frame) about the object axis."""
    T_obj = scenario.T_base_object()
    axis = T_obj[:3, 2]
    psi = np.unwrap([tcp_yaw_in_object(T_obj, T[:3, :3]) for T in T_curve])
    d = T_curve[:, :3, 3] - T_obj[:3, 3]
    radial = d - np.outer(d @ axis, axis)
    tilt = np.arccos(np.clip(-(T_curve[:, :3, 2] @ axis), -1.0, 1.0))
    return TwistProfile(
        t=np.asarray(t, dtype=float) - float(t[0]),
        angle=psi - psi[0],
        off_axis_m=float(np.max(np.linalg.norm(radial, axis=1))),
        tilt_rad=float(np.max(tilt)),
    )


@dataclass(frozen=True)
class AxisKinematics:
    """Joint solutions for the TCP on the object axis, tool along −axis, A7 carrying the yaw.

    The TCP lies on A7's axis and the tool axis is A7's, so turning A7 by +α yaws the TCP about
    the object's +z by exactly −α without moving it (checked in tests). A1..A6 therefore depend
    only on the height ``h`` of the TCP along the axis; they are solved once on a grid (A7
    pinned) and interpolated, which keeps the rest of the arm still while the wrist turns (no
    null-space drift) and makes the A7 check exact. ``h (k,)`` m from the start-of-task grip
    height, ``q16 (k,6)`` rad; at ``q7_ref`` the TCP yaw is ``psi_ref``.
    """

    h: np.ndarray
    q16: np.ndarray
    q7_ref: float
    psi_ref: float
    max_error_m: float

    def q(self, h: float, psi: float) -> np.ndarray:
        """Arm joints (7,) rad for the TCP at height ``h`` m and yaw ``psi`` rad (unwrapped)."""
        hs = self.h
        i = min(max(int(np.searchsorted(hs, h)) - 1, 0), hs.size - 2)
        w = min(max((h - hs[i]) / (hs[i + 1] - hs[i]), 0.0), 1.0)
        out = np.empty(7)
        out[:6] = self.q16[i] + w * (self.q16[i + 1] - self.q16[i])
        out[6] = self.q7_ref - (psi - self.psi_ref)
        return out

    def q7(self, psi: float) -> float:
        return self.q7_ref - (psi - self.psi_ref)


def _pinned_ik(
    ik: IKSolver,
    T: np.ndarray,
    seed: np.ndarray,
    iterations: int = 20,
    max_step_rad: float = 0.2,
) -> tuple[np.ndarray, float]:
    """Newton IK on A1..A6 with A7 pinned at ``seed[6]`` (square 6x6 Jacobian, shadow robot).

    Each step is clamped to ``max_step_rad`` (an undamped step from a far seed or near a
    singularity can overshoot by a turn onto another branch), and the answer's joints are
    wrapped to within half a turn of the seed: a joint one full turn away gives the same pose,
    and the path along the axis is continuous from the seed, so the angle is judged against the
    limits as the arm really holds it (not "A1 at 405 deg" for an A1 at 45 deg).
    """
    q = np.asarray(seed, dtype=float).copy()
    R_des = Rotation.from_matrix(T[:3, :3])
    for _ in range(iterations):
        pos, orn = ik.fk(q)
        e_p = T[:3, 3] - pos
        e_o = (R_des * Rotation.from_quat(orn).inv()).as_rotvec()
        if np.linalg.norm(e_p) < 1e-9 and np.linalg.norm(e_o) < 1e-8:
            break
        lin, ang = ik.jacobian(q)
        J = np.vstack([lin[:, :6], ang[:, :6]])
        dq = np.linalg.solve(J.T @ J + 1e-10 * np.eye(6), J.T @ np.concatenate([e_p, e_o]))
        big = float(np.abs(dq).max())
        q[:6] += dq * min(1.0, max_step_rad / max(big, 1e-300))
    s = np.asarray(seed, dtype=float)
    turned = np.abs(q[:6] - s[:6]) > math.pi  # only those: the rest stay bit for bit
    q[:6] = np.where(turned, s[:6] + (q[:6] - s[:6] + math.pi) % (2.0 * math.pi) - math.pi, q[:6])
    pos, _ = ik.fk(q)
    return q, float(np.linalg.norm(T[:3, 3] - pos))


def axis_kinematics(
    scenario: Scenario,
    ik: IKSolver,
    q_pre: np.ndarray,
    h_low: float,
    h_high: float,
    step_m: float = 0.002,
) -> AxisKinematics:
    """Solve A1..A6 along the object axis from the pre-grasp solution ``q_pre`` (7,) rad down.

    ``q_pre`` is the approach's last joint vector: the grid starts from it so the descent has
    no jump. Heights ``[h_low, h_high]`` m relative to the grip height at the start of the task.
    """
    T_pre = scenario.T_base_pregrasp()
    psi_ref = tcp_yaw_in_object(scenario.T_base_object(), T_pre[:3, :3])
    h_pre = scenario.task.pregrasp_height_m
    hs = np.arange(h_high, h_low - step_m, -step_m)
    hs = np.unique(np.concatenate([hs, [h_pre, h_low, h_high]]))[::-1]
    # Start exactly at the approach's end, then walk down (warm starts) and up.
    q0, e0 = _pinned_ik(ik, grip_pose(scenario, psi_ref, h_pre), q_pre)
    sols = {h_pre: q0}
    worst = e0
    for direction in (hs[hs < h_pre], hs[hs > h_pre][::-1]):
        q = q0
        for h in direction:
            q, e = _pinned_ik(ik, grip_pose(scenario, psi_ref, float(h)), q)
            sols[float(h)] = q
            worst = max(worst, e)
    h_sorted = np.array(sorted(sols))
    q16 = np.array([sols[h][:6] for h in h_sorted])
    return AxisKinematics(h_sorted, q16, float(q_pre[6]), psi_ref, worst)


def _axis_reasons(kin: AxisKinematics, lo: np.ndarray, hi: np.ndarray, tol_m: float) -> list[str]:
    """Why A1..A6 along the axis leave their usable range ``[lo, hi]`` rad, or IK misses."""
    reasons: list[str] = []
    for j in range(6):
        a, b = float(kin.q16[:, j].min()), float(kin.q16[:, j].max())
        if a < lo[j] or b > hi[j]:
            reasons.append(
                f"grasp/twist: {JOINT_NAMES[j]} spans [{math.degrees(a):.1f}, "
                f"{math.degrees(b):.1f}] deg along the axis, outside its usable "
                f"[{math.degrees(lo[j]):.1f}, {math.degrees(hi[j]):.1f}] deg"
            )
    if kin.max_error_m > tol_m:
        reasons.append(f"grasp/twist: IK misses the axis by {kin.max_error_m * 1000:.2f} mm")
    return reasons


def _grip_yaw(
    kin: AxisKinematics, base_psi: float, sym: float, seg_turn: float, lo7: float, hi7: float
) -> tuple[float, float]:
    """The symmetric equivalent of ``base_psi`` that centres the first stroke in A7's range,
    and the room [rad] it leaves A7 at the nearer end of the stroke (negative: beyond).

    A7 travels by ``-seg_turn``; a round part (``sym == 0``) can be gripped at any yaw.
    """
    q7_base = kin.q7(base_psi)
    if sym > 0:
        k_span = math.ceil(2 * math.pi / sym)
        shifts = [k * sym for k in range(-k_span, k_span + 1)]
    else:
        ideal_start = 0.5 * (lo7 + hi7) + 0.5 * seg_turn  # centre the travel -seg_turn
        shifts = [q7_base - ideal_start]

    def fit(shift: float) -> float:
        return _a7_room(kin, base_psi + shift, seg_turn, lo7, hi7)

    shift = max(shifts, key=lambda s: (round(fit(s), 9), -abs(s)))
    return base_psi + shift, fit(shift)


def _a7_room(kin: AxisKinematics, psi: float, turn: float, lo7: float, hi7: float) -> float:
    """The room [rad] a stroke of ``turn`` from yaw ``psi`` leaves A7 at its nearer end of
    ``[lo7, hi7]`` (negative: beyond)."""
    a, b = sorted((kin.q7(psi), kin.q7(psi + turn)))
    return min(a - lo7, hi7 - b)


def _turn_back(
    kin: AxisKinematics, psi_end: float, turn: float, sym: float, lo7: float, hi7: float
) -> float:
    """How far the open hand turns back [rad] after a stroke that ended at yaw ``psi_end``,
    for a next stroke of ``turn``, on a part with symmetric grips ``sym`` apart (hex: 60 deg;
    a round part turns back by its whole stroke): the multiple of the symmetry that centres
    the next stroke in A7's range best, the nearest to the stroke on a tie.

    Rounding the stroke to the nearest multiple drifts whenever the stroke is not one: a
    1080 deg hex turn in five 216 deg grips, turned back 240 deg each time, walked A7 24 deg a
    grip towards its limit and was refused at the third grip.
    """
    k = turn / sym
    backs = [sym * j for j in range(math.floor(k) - 1, math.ceil(k) + 2)]
    return max(
        backs,
        key=lambda b: (round(_a7_room(kin, psi_end - b, turn, lo7, hi7), 9), -abs(turn - b)),
    )


def _split_times(profile: TwistProfile, bounds: list[float]) -> list[float]:
    """Profile times where the turn first reaches each inner bound (plus both ends).

    Interpolated between the samples around the crossing, so ``profile.at(time)`` is the bound
    itself: a stroke then turns exactly its segment, and the wrist yaw the next move starts
    from is the one the stroke ended at (a split at the next sample would leave the wrist up
    to one sample's rotation beyond the plan, which the turn-back would command as a jump).
    """
    t, a = profile.t, np.abs(profile.angle)
    times = [float(t[0])]
    for b in bounds[1:-1]:
        i = int(np.argmax(a >= abs(b) - 1e-12))
        w = (abs(b) - a[i - 1]) / (a[i] - a[i - 1]) if i > 0 and a[i] > a[i - 1] else 1.0
        times.append(float(t[i - 1] + min(max(w, 0.0), 1.0) * (t[i] - t[i - 1])))
    times.append(float(t[-1]))
    return times


def _a7_reason(label: str, q7: float, lim: float, upper: float, margin: float, n: int) -> str:
    hint = "" if n > 1 else "; the turn needs a regrasp"
    return (
        f"{label}: A7 would need {math.degrees(q7):.1f} deg, beyond its "
        f"{math.degrees(lim):.1f} deg usable limit (±"
        f"{math.degrees(upper):.0f} deg - "
        f"{math.degrees(margin):.0f} deg margin){hint}"
    )


def plan_twist(
    scenario: Scenario,
    ik: IKSolver,
    profile: TwistProfile,
    q_pre: np.ndarray,
    object_angle: float = 0.0,
    allow_regrasp: bool = True,
    strokes: int = 1,
) -> tuple[SegmentPlan, AxisKinematics]:
    """Grasp yaw, segments and regrasps so every joint stays inside its usable range.

    ``q_pre`` (7,) rad is the approach's last joint vector (at the pre-grasp); ``object_angle``
    rad the object's angle when it will be gripped. With ``allow_regrasp=False`` a turn beyond
    A7's range is rejected, the reason naming the joint and the angle it would need; A1..A6
    are checked along the axis (descent + advance). ``strokes`` > 1: ``profile`` is that many
    equal strokes (:func:`repeated`), each ending in a regrasp (and split further if one
    stroke is beyond A7's range).
    """
    margin = math.radians(scenario.checks.joint_margin_deg)
    lo, hi = ik.robot.lower + margin, ik.robot.upper - margin
    model = object_model(scenario)
    sym, total = model.symmetry_rad, profile.total
    adv_total = model.lead_m_per_rad(scenario.thread) * total
    h_high = scenario.task.pregrasp_height_m + 0.002
    kin = axis_kinematics(scenario, ik, q_pre, h_low=min(0.0, adv_total) - 0.002, h_high=h_high)
    reasons = _axis_reasons(kin, lo, hi, scenario.checks.ik_tolerance_m)
    lo7, hi7 = float(lo[6]), float(hi[6])
    capacity = hi7 - lo7
    per_stroke = 1
    if allow_regrasp and abs(total) / strokes > capacity:
        per_stroke = math.ceil(abs(total) / strokes / capacity - 1e-9)
    base_psi = math.radians(scenario.nominal_grasp_yaw_deg) + object_angle
    a7 = _A7Range(lo7, hi7, float(ik.robot.upper[6]), margin)
    grips = strokes * per_stroke
    segments, a7_reasons, choice = _split(scenario, kin, profile, grips, base_psi, a7)
    if a7_reasons and allow_regrasp:
        # A turn within A7's range may still not fit one grip: the grip's symmetric steps
        # (hex: 60 deg) can leave the stroke's ends up to half a step off centre. One more
        # grip per stroke then fits (a fixture tilted 30 deg: 300 deg needed A7 at 174.5 deg).
        more = _split(scenario, kin, profile, grips + strokes, base_psi, a7)
        if not more[1]:
            segments, a7_reasons, choice = more
    reasons.extend(a7_reasons)
    return SegmentPlan(not reasons, tuple(reasons), tuple(segments), sym, choice), kin


@dataclass(frozen=True)
class _A7Range:
    """A7's usable range ``[lo, hi]`` rad, its data-sheet limit and the margin (for reasons)."""

    lo: float
    hi: float
    upper: float
    margin: float


def _split(
    scenario: Scenario,
    kin: AxisKinematics,
    profile: TwistProfile,
    n: int,
    base_psi: float,
    a7: _A7Range,
) -> tuple[list[Segment], list[str], GraspYawChoice]:
    """The turn in ``n`` equal grips from the symmetric equivalent of ``base_psi`` rad that
    centres the first in A7's range: the segments, why A7 cannot follow them (empty: it can)
    and the grasp yaw chosen."""
    sym, total = object_model(scenario).symmetry_rad, profile.total
    object_angle = base_psi - math.radians(scenario.nominal_grasp_yaw_deg)
    seg_turn = total / n
    psi, room = _grip_yaw(kin, base_psi, sym, seg_turn, a7.lo, a7.hi)
    choice = GraspYawChoice(
        stated_deg=scenario.task.grasp_yaw_deg,
        used_deg=_wrap_deg(math.degrees(psi - object_angle)),
        a7_room_deg=math.degrees(room),
        symmetry_deg=math.degrees(sym),
    )
    bounds = [i * seg_turn for i in range(n + 1)]
    times = _split_times(profile, bounds)
    segments: list[Segment] = []
    reasons: list[str] = []
    for i in range(n):
        turn = bounds[i + 1] - bounds[i]
        label = f"twist segment {i + 1}/{n}" if n > 1 else "one-shot twist"
        for q7 in (kin.q7(psi), kin.q7(psi + turn)):
            if q7 < a7.lo or q7 > a7.hi:
                lim = a7.hi if q7 > a7.hi else a7.lo
                reasons.append(_a7_reason(label, q7, lim, a7.upper, a7.margin, n))
        back = 0.0
        if i < n - 1:
            nxt = bounds[i + 2] - bounds[i + 1]
            back = turn if sym == 0 else _turn_back(kin, psi + turn, nxt, sym, a7.lo, a7.hi)
        segments.append(Segment(times[i], times[i + 1], bounds[i], bounds[i + 1], psi, back))
        psi = psi + turn - back
    return segments, reasons, choice


@dataclass(frozen=True)
class TwistPlan:
    """What the executor runs for the twist, and every reason the check found against it.

    ``profile`` (retimed to the wrist's speed), ``segments`` (one per grip) and the axis
    ``kinematics`` are what it follows; ``failures`` are the check's findings in report order
    (A1..A7 ranges, IK, end stop). ``executable`` is False when a joint range or the IK along
    the axis fails: then nothing is executed. An end-stop finding fails the verdict but
    is executed (the physics shows what the stop does). ``object_angle`` rad is the object's
    angle the plan assumed at the grip.
    """

    profile: TwistProfile
    segments: SegmentPlan
    kinematics: AxisKinematics
    failures: tuple[str, ...]
    object_angle: float = 0.0
    #: Executed / learned duration of the profile (> 1 when the wrist's speed limit slowed it).
    time_scale: float = 1.0

    @property
    def executable(self) -> bool:
        return self.segments.feasible

    @property
    def regrasps(self) -> int:
        return self.segments.regrasps


def wrist_limited(profile: TwistProfile, max_a7_speed: float) -> TwistProfile:
    """``profile`` slowed down uniformly so A7 stays within ``WRIST_SPEED_FRACTION`` of
    ``max_a7_speed`` rad/s (unchanged when it already does)."""
    rate = np.max(np.abs(np.diff(profile.angle)) / np.diff(profile.t))
    limit = WRIST_SPEED_FRACTION * max_a7_speed
    if rate <= limit:
        return profile
    return TwistProfile(
        profile.t * rate / limit, profile.angle, profile.off_axis_m, profile.tilt_rad
    )


def end_stop_problem(scenario: Scenario, profile: TwistProfile) -> str | None:
    """Why the commanded turn passes the object's end stop, or None (no stop, or at/within it).

    A learned turn to the stop ends a rounding error either side of it: within
    ``END_STOP_TOLERANCE_DEG`` it is at the stop (the pads give that little, as slip).
    """
    stop = object_model(scenario).end_stop_deg
    commanded = abs(math.degrees(profile.total))
    if stop is None or commanded <= stop + END_STOP_TOLERANCE_DEG:
        return None
    return (
        f"the twist commands {commanded:.1f} deg, past the faucet's {stop:.1f} deg end stop "
        f"(by more than {END_STOP_TOLERANCE_DEG:g} deg)"
    )


def check_twist(
    scenario: Scenario,
    ik: IKSolver,
    twist_t: np.ndarray,
    twist_T: np.ndarray,
    q_pre: np.ndarray,
    *,
    object_angle: float = 0.0,
    allow_regrasp: bool = True,
    strokes: int | None = None,
) -> TwistPlan:
    """Check a learned twist curve for this scenario before anything is executed.

    ``twist_t (m,)`` s and ``twist_T (m,4,4)`` the transferred twist (TCP poses, base frame);
    ``q_pre (7,)`` rad the approach's last joint vector; ``object_angle`` rad the object's
    angle at the grip (0 for a world as built). ``allow_regrasp=False`` makes a turn beyond
    A7's range a rejected plan instead of a regrasp plan. ``strokes``: how many times the
    curve is repeated (default :func:`stroke_count`; a learned stroke: :func:`taught_strokes`).
    """
    learned = profile_from_curve(scenario, twist_t, twist_T)
    stroke = wrist_limited(learned, float(ik.robot.max_speed[6]))
    scale = float(stroke.t[-1] / learned.t[-1]) if learned.t[-1] > 0 else 1.0
    strokes = stroke_count(scenario) if strokes is None else strokes
    profile = repeated(stroke, strokes)
    segments, kin = plan_twist(
        scenario,
        ik,
        profile,
        q_pre,
        object_angle=object_angle,
        allow_regrasp=allow_regrasp or strokes > 1,
        strokes=strokes,
    )
    failures = list(segments.reasons)
    stop = end_stop_problem(scenario, profile)
    if stop is not None:
        failures.append(stop)
    return TwistPlan(profile, segments, kin, tuple(failures), object_angle, scale)
