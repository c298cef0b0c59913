"""Tightening in physics with an ideal twist: the online torque stop, the torque-angle slope
A7's sensor measures, the clamp force, and torque-angle's snug and final angle."""

from __future__ import annotations

import numpy as np
import pytest

from lab.execution import Execution
from lab.paths import SCENARIO_DIR
from lab.scenario import load_scenario
from lab.sim.ik import IKSolver
from lab.tightening_verdict import tightening_reasons
from lab.verdict import judge

from .conftest import run


@pytest.fixture(scope="module")
def torque_run(ik: IKSolver) -> Execution:
    return run(load_scenario(SCENARIO_DIR / "bolt_m20_steel_torque.yaml"), ik, duration_s=3.0)


@pytest.fixture(scope="module")
def torque_angle_run(ik: IKSolver) -> Execution:
    sc = load_scenario(SCENARIO_DIR / "bolt_m24_soft_torque_angle.yaml")
    return run(sc, ik, duration_s=3.0)


def test_torque_stop_ends_within_one_control_period_of_the_crossing(torque_run) -> None:
    tf = torque_run.figures.tightening
    q = tf.trace_torque_nm
    crossing = int(np.argmax(q >= tf.target_torque_nm))
    assert q[crossing] >= tf.target_torque_nm > q[crossing - 1]
    # the monitor's last reading is the stop: no control step was commanded after the crossing
    assert crossing == q.size - 1 and tf.stopped_by == "torque"
    assert tf.final_torque_nm == pytest.approx(tf.target_torque_nm, rel=0.03)


def test_sensor_slope_matches_the_joint_stiffness(torque_run) -> None:
    tf = torque_run.figures.tightening
    assert tf.measured_rate_nm_per_deg == pytest.approx(tf.rate_nm_per_deg, rel=0.1)


def test_clamp_force_is_torque_over_k_d(torque_run) -> None:
    """The physics' clamp force (from the angle past the seat) against (T - T_running) / (K d) of
    the torque A7's sensor measured at the stop."""
    tf = torque_run.figures.tightening
    assert tf.clamp_force_n > 0.0
    assert tf.clamp_force_n == pytest.approx(tf.clamp_force_from_torque_n, rel=0.05)


def test_the_sensor_reads_what_the_thread_resists(torque_run) -> None:
    tf = torque_run.figures.tightening
    assert tf.final_torque_nm == pytest.approx(tf.final_thread_torque_nm, rel=0.05)


def test_a_tightened_bolt_is_ok_and_passes(torque_run) -> None:
    f = torque_run.figures
    sc = load_scenario(SCENARIO_DIR / "bolt_m20_steel_torque.yaml")
    assert tightening_reasons(f.tightening) == []
    assert judge(sc, f).passed, judge(sc, f).failures
    # the head seated and stopped advancing: the advance is the seat's, not the learned turn's
    assert f.axial_advance_mm == pytest.approx(-2.5 * 200 / 360, abs=0.05)


def test_torque_angle_stops_at_the_angle_past_snug(torque_angle_run) -> None:
    tf = torque_angle_run.figures.tightening
    assert tf.stopped_by == "angle"
    assert tf.snug_angle_deg > tf.seat_deg
    assert tf.angle_window_deg[0] <= tf.final_angle_deg <= tf.angle_window_deg[1]
    assert tf.torque_window_nm[0] <= tf.final_torque_nm <= tf.torque_window_nm[1]
    assert tf.measured_rate_nm_per_deg == pytest.approx(tf.rate_nm_per_deg, rel=0.1)
