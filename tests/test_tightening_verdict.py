"""OK/NOK reasons of a tightening and its report block, from hand-made figures (no physics)."""

from __future__ import annotations

import dataclasses

import numpy as np

from lab.measurements import TighteningFigures
from lab.tightening_verdict import tightening_block, tightening_reasons, trace_indices

ANGLE = np.linspace(0.0, 230.0, 2000)
TORQUE = 0.6 + 0.12 * np.clip(ANGLE - 200.0, 0.0, None)
OK = TighteningFigures(
    strategy="torque",
    target_torque_nm=4.0,
    torque_window_nm=(3.6, 4.4),
    angle_window_deg=None,
    snug_torque_nm=1.2,
    seat_deg=200.0,
    rate_nm_per_deg=0.12,
    nut_factor=0.185,
    diameter_mm=20.0,
    prevailing_torque_nm=0.6,
    seated=True,
    snug_angle_deg=205.0,
    final_angle_deg=23.3,
    final_torque_nm=4.02,
    final_thread_torque_nm=3.98,
    peak_torque_nm=4.02,
    measured_rate_nm_per_deg=0.12,
    clamp_force_n=912.0,
    clamp_force_from_torque_n=924.0,
    stopped_by="torque",
    coulomb_bound_nm=4.3,
    grip_hold_nm=7.7,
    grip_slip_deg=0.1,
    slip_max_deg=2.0,
    trace_angle_deg=ANGLE,
    trace_torque_nm=TORQUE,
    trace_thread_torque_nm=TORQUE - 0.05,
)


def test_a_good_torque_stop_is_ok() -> None:
    assert tightening_reasons(OK) == []
    assert tightening_block(OK)["ok"] is True


def _reasons(**change: object) -> list[str]:
    return tightening_reasons(dataclasses.replace(OK, **change))


def test_each_nok_reason() -> None:
    slipped = _reasons(grip_slip_deg=30.0, stopped_by="end of turn", peak_torque_nm=2.0)
    assert slipped[0].startswith("grip slipped")
    assert "friction and form, F (mu w + 2 c) = 7.70 N m" in slipped[0]
    assert "(friction alone 2 mu F r = 4.30 N m)" in slipped[0]
    round_part = _reasons(grip_slip_deg=30.0, grip_hold_nm=4.3)
    assert "the pads' Coulomb bound 2 mu F r = 4.30 N m" in round_part[0]
    assert slipped[1].startswith("target torque not reached")
    assert len(slipped) == 2  # no window verdict on a torque that was never a stop
    let_go = _reasons(stopped_by="torque drop", final_torque_nm=1.0, peak_torque_nm=3.0)
    assert let_go[0].startswith("grip slipped: the torque dropped to 1.00 N m")
    assert let_go[1].startswith("target torque not reached") and "grip let go" in let_go[1]
    assert _reasons(seated=False)[0].startswith("torque before snug")
    assert _reasons(final_torque_nm=4.6)[0].startswith("torque window missed")
    assert _reasons(snug_angle_deg=None)[0].startswith("never snug")
    early = _reasons(angle_window_deg=(25.0, 40.0))
    assert early[0].startswith("angle window missed") and "too early" in early[0]


def test_torque_angle_reasons() -> None:
    ta = dataclasses.replace(OK, strategy="torque_angle", angle_window_deg=(177.0, 183.0))
    assert tightening_reasons(dataclasses.replace(ta, final_angle_deg=180.0)) == []
    over = tightening_reasons(
        dataclasses.replace(
            ta, final_angle_deg=120.0, final_torque_nm=4.5, stopped_by="torque window"
        )
    )
    assert [r.split(":")[0] for r in over] == ["angle window missed", "torque window missed"]
    assert "exceeded before the final angle" in over[1]


def test_the_report_trace_keeps_the_rise_and_the_stop() -> None:
    idx = trace_indices(ANGLE, TORQUE, (1500,))
    assert len(idx) < 400 < ANGLE.size
    assert idx[-1] == ANGLE.size - 1 and 1500 in idx
    seated = [i for i in idx if ANGLE[i] > 200.0]
    assert len(seated) >= 25  # the 30 deg rise keeps its shape
    block = tightening_block(OK)
    assert block["trace"]["samples"] == ANGLE.size
    assert len(block["trace"]["angle_deg"]) == len(block["trace"]["torque_nm"])
