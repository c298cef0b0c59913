"""OK or NOK of a tightening, with the reasons, and its torque-angle trace for the report.

Pure functions of :class:`lab.measurements.TighteningFigures`, so the verdict and the report give
the same reasons without importing each other. The reasons start with the names an integrator
knows from a nutrunner's result: grip slipped, target torque not reached, torque before snug,
never snug, angle window missed, torque window missed.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from lab.measurements import TighteningFigures

#: The report's trace keeps a sample once the angle has moved this share of its range, or the
#: torque this share of its peak, since the last kept one (plus the snug and stop samples).
TRACE_ANGLE_SHARE = 1.0 / 200.0
TRACE_TORQUE_SHARE = 1.0 / 100.0


#: How a twist ended that did not stop as its strategy meant to.
_ENDED = {
    "end of turn": "the learned turn ended",
    "torque drop": "the torque dropped (the grip let go)",
}


def _window(w: tuple[float, float]) -> str:
    return f"[{w[0]:.2f}, {w[1]:.2f}]"


def _grip_bound(tf: TighteningFigures) -> str:
    """What the pads hold, in words: friction alone for a round part, else friction and form."""
    coulomb = f"2 mu F r = {tf.coulomb_bound_nm:.2f} N m"
    if tf.grip_hold_nm <= tf.coulomb_bound_nm * (1.0 + 1e-9):
        return f"the pads' Coulomb bound {coulomb}"
    return (
        f"what the pads hold by friction and form, F (mu w + 2 c) = {tf.grip_hold_nm:.2f} N m "
        f"(friction alone {coulomb})"
    )


def tightening_reasons(tf: TighteningFigures) -> list[str]:
    """Why the joint is NOK (empty: OK). ``angle`` strategy: only the grip is judged here."""
    out: list[str] = []
    bound = f"peak torque {tf.peak_torque_nm:.2f} N m against " + _grip_bound(tf)
    if not tf.grip_slip_deg <= tf.slip_max_deg:
        out.append(
            f"grip slipped: {tf.grip_slip_deg:.2f} deg > {tf.slip_max_deg:g} deg while "
            f"tightening; {bound}"
        )
    elif tf.stopped_by == "torque drop":  # a seated thread never loosens: the grip let go
        out.append(
            f"grip slipped: the torque dropped to {tf.final_torque_nm:.2f} N m and the twist "
            f"stopped ({tf.grip_slip_deg:.2f} deg of slip by then); {bound}"
        )
    if not tf.tightens:
        return out
    if tf.strategy == "torque" and tf.stopped_by != "torque":
        out.append(
            f"target torque not reached: peak {tf.peak_torque_nm:.2f} N m of "
            f"{tf.target_torque_nm:.2f} N m when {_ENDED[tf.stopped_by]}"
        )
    if tf.snug_angle_deg is None:
        out.append(
            f"never snug: the measured torque (peak {tf.peak_torque_nm:.2f} N m) never reached "
            f"the snug torque {tf.snug_torque_nm:.2f} N m"
        )
        return out
    if tf.stopped_by != "end of turn" and not tf.seated:
        out.append(
            f"torque before snug: stopped on {tf.stopped_by} at {tf.final_torque_nm:.2f} N m "
            "before the head seated"
        )
    if tf.strategy == "torque_angle" and tf.stopped_by in _ENDED:
        out.append(
            f"angle not reached: {_ENDED[tf.stopped_by]} {tf.final_angle_deg:.1f} deg past snug"
        )
    aw, angle = tf.angle_window_deg, tf.final_angle_deg
    if aw is not None and angle is not None and not aw[0] <= angle <= aw[1]:
        early = " (torque before snug: it came too early)" if angle < aw[0] else ""
        out.append(
            f"angle window missed: {angle:.1f} deg past snug, window {_window(aw)} deg{early}"
        )
    tw, torque = tf.torque_window_nm, tf.final_torque_nm
    unstopped = tf.stopped_by in _ENDED  # its final torque is not a stop's
    if tw is not None and not unstopped and not tw[0] <= torque <= tw[1]:
        how = " (exceeded before the final angle)" if tf.stopped_by == "torque window" else ""
        out.append(
            f"torque window missed: final torque {torque:.2f} N m, window {_window(tw)} N m{how}"
        )
    return out


def trace_indices(angle: np.ndarray, torque: np.ndarray, keep: tuple[int | None, ...]) -> list[int]:
    """Samples of the torque-angle curve worth keeping: every turn of the curve, not every step."""
    n = angle.size
    if n == 0:
        return []
    da = max(float(np.ptp(angle)), 1e-9) * TRACE_ANGLE_SHARE
    dt = max(float(np.max(np.abs(torque))), 1e-9) * TRACE_TORQUE_SHARE
    out, a0, t0 = [0], float(angle[0]), float(torque[0])
    for i in range(1, n):
        if abs(angle[i] - a0) >= da or abs(torque[i] - t0) >= dt:
            out.append(i)
            a0, t0 = float(angle[i]), float(torque[i])
    extra = {i for i in keep if i is not None and 0 <= i < n} | {n - 1}
    return sorted(set(out) | extra)


def _num(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def tightening_block(tf: TighteningFigures | None) -> dict[str, Any] | None:
    """The report's ``tightening`` block (docs/architecture.md §Report contract)."""
    if tf is None:
        return None
    reasons = tightening_reasons(tf)
    a, tq, th = tf.trace_angle_deg, tf.trace_torque_nm, tf.trace_thread_torque_nm
    snug = None
    if tf.snug_angle_deg is not None and a.size:
        snug = int(np.argmin(np.abs(a - tf.snug_angle_deg)))
    idx = trace_indices(a, tq, (snug,))
    return {
        "strategy": tf.strategy,
        "ok": not reasons,
        "reasons": reasons,
        "target_torque_nm": tf.target_torque_nm,
        "torque_window_nm": None if tf.torque_window_nm is None else list(tf.torque_window_nm),
        "angle_window_deg": None if tf.angle_window_deg is None else list(tf.angle_window_deg),
        "snug_torque_nm": tf.snug_torque_nm,
        "seat_deg": tf.seat_deg,
        "seated": tf.seated,
        "rate_nm_per_deg": tf.rate_nm_per_deg,
        "measured_rate_nm_per_deg": _num(tf.measured_rate_nm_per_deg),
        "nut_factor": tf.nut_factor,
        "prevailing_torque_nm": tf.prevailing_torque_nm,
        "snug_angle_deg": _num(tf.snug_angle_deg),
        "final_angle_deg": _num(tf.final_angle_deg),
        "final_torque_nm": _num(tf.final_torque_nm),
        "final_thread_torque_nm": _num(tf.final_thread_torque_nm),
        "peak_torque_nm": _num(tf.peak_torque_nm),
        "clamp_force_n": tf.clamp_force_n,
        "clamp_force_from_torque_n": _num(tf.clamp_force_from_torque_n),
        "stopped_by": tf.stopped_by,
        "coulomb_bound_nm": tf.coulomb_bound_nm,
        "grip_hold_nm": tf.grip_hold_nm,
        "grip_slip_deg": _num(tf.grip_slip_deg),
        "trace": {
            "samples": int(a.size),
            "angle_deg": [round(float(a[i]), 3) for i in idx],
            "torque_nm": [round(float(tq[i]), 4) for i in idx],
            "thread_torque_nm": [round(float(th[i]), 4) for i in idx],
        },
    }
