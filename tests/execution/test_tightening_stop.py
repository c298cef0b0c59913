"""The online stop on made-up sensor readings: at the crossing step, at the angle past snug, at a
torque drop (no physics; the stop in physics is tests/execution/test_tightening.py)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from lab.execution.tightening_stop import TighteningMonitor


@dataclass
class _Thread:
    def reaction_torque_nm(self) -> float:
        return 0.0

    def angle(self) -> float:
        return 0.0


def _monitor(strategy: str, **kw: float) -> TighteningMonitor:
    m = TighteningMonitor(
        strategy=strategy,
        sign=-1.0,  # cw: the tool angle is +q7, the torque +tau7
        target_nm=kw.get("target", 4.0),
        snug_nm=kw.get("snug", 1.0),
        final_angle_deg=kw.get("final"),
        torque_high_nm=kw.get("high"),
        seat_advance_m=None,
    )
    m.begin_grip(0.0, 0.0)
    return m


def _feed(m: TighteningMonitor, readings: list[tuple[float, float]]) -> int | None:
    """(angle deg, torque N m) per control step; the step index at which it stopped."""
    for i, (deg, tau) in enumerate(readings):
        states = tuple((math.radians(deg) if j == 6 else 0.0, 0.0, (), tau) for j in range(7))
        if m.observe(states, _Thread()):
            return i
    return None


def test_torque_stops_at_the_first_step_at_the_target() -> None:
    ramp = [(i * 0.5, 0.6 + 0.05 * i) for i in range(200)]
    m = _monitor("torque")
    i = _feed(m, ramp)
    assert i == next(k for k, (_, t) in enumerate(ramp) if t >= 4.0)
    assert m.stopped_by == "torque" and m.snug_index == next(
        k for k, (_, t) in enumerate(ramp) if t >= 1.0
    )


def test_torque_angle_stops_at_the_angle_past_snug_or_on_its_window() -> None:
    ramp = [(i * 1.0, 0.6 + 0.01 * i) for i in range(400)]
    m = _monitor("torque_angle", final=100.0, high=3.0)
    assert _feed(m, ramp) == 140 and m.stopped_by == "angle"  # snug at 40 deg, +100 deg
    hard = [(i * 1.0, 0.6 + 0.05 * i) for i in range(400)]
    m = _monitor("torque_angle", final=100.0, high=3.0)
    assert _feed(m, hard) is not None and m.stopped_by == "torque window"


def test_a_torque_drop_past_snug_stops_the_twist() -> None:
    slip = [(i * 1.0, min(0.6 + 0.1 * i, 3.0)) for i in range(50)] + [(50.0, 1.2)] * 5
    m = _monitor("torque")
    assert _feed(m, slip) == 50 and m.stopped_by == "torque drop"
    # before snug a dip is nothing (the running torque's ripple)
    ripple = [(i * 1.0, 0.9 if i % 2 else 0.3) for i in range(50)]
    assert _feed(_monitor("torque"), ripple) is None


def test_angle_never_stops_early() -> None:
    assert _feed(_monitor("angle"), [(i, 10.0) for i in range(50)]) is None
