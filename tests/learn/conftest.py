"""Shared fixtures for the learner tests: reference-library loaders and demonstrations."""

import numpy as np
import pytest


@pytest.fixture(scope="session")
def mp_dmp():
    """movement_primitives' DMP module (the reference of the DMP tests)."""
    return pytest.importorskip("movement_primitives.dmp._dmp")


def min_jerk(t: np.ndarray, y0: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Minimum-jerk profile from y0 to g over t in [t0, t1], (n,) -> (n, d)."""
    s = (t - t[0]) / (t[-1] - t[0])
    p = 10 * s**3 - 15 * s**4 + 6 * s**5
    return y0 + np.outer(p, g - y0)


@pytest.fixture
def approach_demo():
    """A 3-D approach demonstration (m): minimum jerk plus a lift and a sideways wiggle, all
    with zero velocity and acceleration at both ends (a hand-guided demo starts at rest)."""
    t = np.linspace(0.0, 2.0, 201)
    y0 = np.array([-0.45, 0.30, 0.60])
    g = np.array([-0.68226, 0.07435, 0.36378])
    s = (t - t[0]) / (t[-1] - t[0])
    Y = min_jerk(t, y0, g)
    bump = 64.0 * s**3 * (1 - s) ** 3
    Y[:, 2] += 0.08 * bump
    Y[:, 0] -= 0.03 * bump * (1 - 2 * s)
    return t, Y
