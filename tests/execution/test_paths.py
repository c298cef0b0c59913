"""Joint paths: uniform retiming to the speed limits, the still tail, the dense targets."""

from __future__ import annotations

import numpy as np
import pytest

from lab.execution.paths import (
    ACCEL_RAMP_S,
    JointPath,
    min_jerk,
    peak_accel,
    peak_speed,
    retime,
    trim_still_tail,
)


def test_retime_peaks_at_the_fraction_of_the_speed_limit() -> None:
    t = np.linspace(0.0, 1.0, 50)
    q = np.outer(np.sin(np.pi * t), np.linspace(0.5, 2.0, 7))
    limits = np.radians([98, 98, 100, 130, 140, 180, 180])
    path = retime(t, q, limits, 0.8)
    ratio = peak_speed(path.t, path.q) / limits
    assert ratio.max() == pytest.approx(0.8, rel=1e-9)
    np.testing.assert_array_equal(path.q, q)


def test_retime_refuses_a_path_without_duration() -> None:
    with pytest.raises(ValueError, match="at least two samples"):
        retime(np.zeros(1), np.zeros((1, 7)), np.ones(7), 0.8)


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


def test_dense_targets_interpolate_and_stop_at_the_end() -> None:
    t = np.array([0.0, 1.0, 2.0])
    q = np.outer([0.0, 1.0, 1.5], np.ones(7))
    pos, vel = JointPath(t, q).dense(0.25, 12)
    np.testing.assert_allclose(pos[:, 0], [0.25, 0.5, 0.75, 1.0, 1.125, 1.25, 1.375] + [1.5] * 5)
    np.testing.assert_allclose(vel[:3, 0], 1.0)
    np.testing.assert_allclose(vel[4:7, 0], 0.5)
    np.testing.assert_array_equal(vel[7:], 0.0)


def test_min_jerk_starts_and_stops_at_rest() -> None:
    s = np.linspace(0.0, 1.0, 1001)
    b = min_jerk(s)
    assert b[0] == 0.0 and b[-1] == pytest.approx(1.0)
    rate = np.gradient(b, s)
    assert rate[0] == pytest.approx(0.0, abs=1e-5) and rate[-1] == pytest.approx(0.0, abs=1e-5)
    assert rate.max() == pytest.approx(1.875, rel=1e-4)


def test_retime_bounds_the_acceleration_of_a_path_that_starts_with_a_jerk() -> None:
    """A DMP-like start (speed rising within 0.1 s) sped up to the speed limits alone would
    accelerate A1 far past what its drive can; the retime also bounds the acceleration."""
    t = np.linspace(0.0, 10.0, 400)
    s = (1.0 - np.exp(-t / 0.1)) * 0.02 + 0.98 * min_jerk(t / 10.0)
    q = np.outer(s, np.linspace(0.3, 1.2, 7))
    limits = np.radians([98, 98, 100, 130, 140, 180, 180])
    speed_only = retime(t, q, limits, 0.8, accel_ramp_s=0.0)
    assert np.max(peak_accel(speed_only.t, q) * ACCEL_RAMP_S / limits) > 1.5
    path = retime(t, q, limits, 0.8)
    accel = peak_accel(path.t, path.q) * ACCEL_RAMP_S / limits
    assert accel.max() == pytest.approx(1.0, rel=1e-9)
    assert np.max(peak_speed(path.t, path.q) / limits) < 0.8
    assert path.duration > speed_only.duration
    np.testing.assert_array_equal(path.q, q)


def test_slow_only_keeps_a_path_that_fits_and_slows_one_that_does_not() -> None:
    """The axis moves are timed by their own TCP-speed rule and only ever slowed down."""
    limits = np.radians([98, 98, 100, 130, 140, 180, 180])
    t = np.linspace(0.0, 2.0, 60)
    slow = np.outer(min_jerk(t / 2.0), np.full(7, 0.2))  # peak 0.19 rad/s: fits
    kept = retime(t, slow, limits, 0.8, slow_only=True)
    np.testing.assert_array_equal(kept.t, t)
    fast = np.outer(min_jerk(t / 2.0), np.full(7, 3.0))  # peak 2.8 rad/s > 0.8 x A1's 1.71
    slowed = retime(t, fast, limits, 0.8, slow_only=True)
    assert slowed.duration > 2.0
    assert np.all(peak_speed(slowed.t, slowed.q) <= 0.8 * limits * (1 + 1e-9))
