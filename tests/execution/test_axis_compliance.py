"""The split of the arm's error into its motion along the screw and across the object axis."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from lab.execution.axis_compliance import across_axis_projection


def _in_object_axes(J: np.ndarray, R: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """The TCP twist (v, w) in object axes that joint motion ``dq`` (7,) makes."""
    t = J @ dq
    return np.concatenate([R.T @ t[:3], R.T @ t[3:]])


def test_the_error_splits_into_across_and_along_the_axis() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        J = rng.normal(size=(6, 7))
        R = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
        e = rng.normal(scale=1e-3, size=7)
        across = across_axis_projection(J, R) @ e
        assert across[6] == 0.0  # A7 keeps its own error
        moved = _in_object_axes(J, R, across)
        kept = _in_object_axes(J, R, np.r_[e[:6] - across[:6], 0.0])
        scale = np.abs(_in_object_axes(J, R, np.r_[e[:6], 0.0])).max()
        # what is forgiven moves the TCP only across the axis (x, y) and tilts it (about x, y)
        assert np.abs(moved[[2, 5]]).max() < 1e-9 * scale
        # what the motors keep correcting is the advance along z and the turn about it
        assert np.abs(kept[[0, 1, 3, 4]]).max() < 1e-9 * scale


def test_an_error_along_the_axis_is_not_forgiven() -> None:
    rng = np.random.default_rng(4)
    J = rng.normal(size=(6, 7))
    R = np.eye(3)
    # the joint motion that advances the TCP along the object's z only (A1..A6)
    e6 = np.linalg.solve(J[:, :6], np.array([0.0, 0.0, 1e-3, 0.0, 0.0, 2e-3]))
    across = across_axis_projection(J, R) @ np.r_[e6, 0.01]
    assert np.abs(across).max() < 1e-9
