"""TOPP-RA timing of a segment: inside its bounds on a fine grid, at rest at both ends, and
time-optimal (some joint at a bound)."""

from __future__ import annotations

import numpy as np
import pytest

from lab.export.timing import chord_parameter, time_path


def test_a_timed_path_is_inside_its_bounds_and_at_rest_at_both_ends() -> None:
    u = np.linspace(0.0, 1.0, 150)
    q = np.column_stack([0.4 * np.sin(2.5 * u * (j + 1)) for j in range(7)])
    vmax, amax = np.full(7, 1.2), np.full(7, 4.0)
    traj, _, _, wp = time_path(q, vmax, amax)
    ts = np.linspace(0.0, traj.duration, 20000)
    v, a = np.abs(traj(ts, 1)), np.abs(traj(ts, 2))
    assert np.max(v / vmax) <= 1.0 + 1e-3 and np.max(a / amax) <= 1.0 + 1e-3
    assert max(np.max(v / vmax), np.max(a / amax)) > 0.95  # time-optimal: a bound is met
    np.testing.assert_allclose(traj(ts[[0, -1]], 1), 0.0, atol=1e-9)
    np.testing.assert_allclose(traj(ts[[0, -1]]), wp[[0, -1]], atol=1e-9)


def test_repeated_waypoints_are_dropped_and_a_still_path_is_refused() -> None:
    q = np.array([[0.0] * 7, [0.0] * 7, [0.1] * 7, [0.2] * 7])
    s, kept = chord_parameter(q)
    assert len(kept) == 3 and s[0] == 0.0 and s[-1] == 1.0
    from lab.export.timing import TimingError

    with pytest.raises(TimingError):
        chord_parameter(np.zeros((5, 7)))
