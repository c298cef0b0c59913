"""The tightening's figures from what the monitor read: snug point, final torque and angle,
clamp force, the measured torque rate and what the grip holds (docs/tightening.md)."""

from __future__ import annotations

import math

import numpy as np

from lab.execution.tightening_stop import TighteningMonitor
from lab.measurements import TighteningFigures
from lab.models.grip_hold import coulomb_torque_nm, holding_torque_nm
from lab.scenario import Scenario
from lab.sim.world import World
from lab.tightening import clamp_force_n

#: The torque rate is fitted where the measured torque is between these shares of its rise from
#: the running torque to its peak: away from the knee at the seat and from the stop.
RATE_FIT_SHARES = (0.2, 0.9)


def measured_rate(angle_deg: np.ndarray, torque_nm: np.ndarray, prevailing: float) -> float | None:
    """Least-squares slope of torque over angle on the seated rise [N m/deg], None if too few."""
    if torque_nm.size < 4:
        return None
    peak = float(torque_nm.max())
    lo, hi = (prevailing + s * (peak - prevailing) for s in RATE_FIT_SHARES)
    last = int(np.argmax(torque_nm))
    sel = np.zeros(torque_nm.size, dtype=bool)
    sel[: last + 1] = True
    sel &= (torque_nm >= lo) & (torque_nm <= hi)
    if sel.sum() < 4 or np.ptp(angle_deg[sel]) <= 0.0:
        return None
    return float(np.polyfit(angle_deg[sel], torque_nm[sel], 1)[0])


def tightening_figures(
    scenario: Scenario,
    monitor: TighteningMonitor,
    world: World,
    *,
    grip_force_n: float,
    grip_slip_deg: float,
) -> TighteningFigures:
    """The figures of a tightening run (called once the last grip has released)."""
    t = scenario.tightening
    assert t is not None and scenario.thread is not None
    k, geo = t.k_and_geometry(scenario)
    prevailing = float(scenario.thread.friction_torque_nm)
    angle = np.asarray(monitor.angle_deg, dtype=float)
    torque = np.asarray(monitor.torque_nm, dtype=float)
    thread = np.asarray(monitor.thread_nm, dtype=float)
    end = monitor.stop_index if monitor.stop_index is not None else angle.size - 1
    snug = monitor.snug_index
    seat = t.seat_angle_deg(scenario.pitch_m)
    final_torque = float(torque[end]) if end >= 0 else math.nan
    rate = None if seat is None else t.rate_nm_per_deg()
    return TighteningFigures(
        strategy=t.strategy,
        target_torque_nm=t.target_torque_nm,
        torque_window_nm=t.torque_window(),
        angle_window_deg=t.angle_window(),
        snug_torque_nm=t.snug_nm(prevailing),
        seat_deg=seat,
        rate_nm_per_deg=rate,
        nut_factor=k,
        diameter_mm=geo.diameter * 1000.0,
        prevailing_torque_nm=prevailing,
        seated=world.thread.past_seat_rad() > 0.0,
        snug_angle_deg=None if snug is None else float(angle[snug]),
        final_angle_deg=None if snug is None or end < 0 else float(angle[end] - angle[snug]),
        final_torque_nm=final_torque,
        final_thread_torque_nm=float(thread[end]) if end >= 0 else math.nan,
        peak_torque_nm=float(torque.max()) if torque.size else math.nan,
        measured_rate_nm_per_deg=None if seat is None else measured_rate(angle, torque, prevailing),
        clamp_force_n=world.thread.clamp_force_n(),
        clamp_force_from_torque_n=clamp_force_n(final_torque, prevailing, k, geo.diameter),
        stopped_by=monitor.stopped_by,
        coulomb_bound_nm=coulomb_torque_nm(scenario, grip_force_n),
        grip_hold_nm=holding_torque_nm(scenario, grip_force_n),
        grip_slip_deg=grip_slip_deg,
        slip_max_deg=float(scenario.expect.slip_max_deg),
        trace_angle_deg=angle,
        trace_torque_nm=torque,
        trace_thread_torque_nm=thread,
    )
