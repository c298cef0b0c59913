"""DTW vs dtaidistance; alignment onto the reference."""

import numpy as np
import pytest

from lab.learn.dtw import align_to_reference, dtw_batch, dtw_batch_numpy, dtw_path


@pytest.mark.parametrize(("n", "m"), [(40, 40), (40, 55), (75, 60)])
def test_cost_equals_dtaidistance(n, m):
    from dtaidistance import dtw_ndim

    rng = np.random.default_rng(n + m)
    a = np.cumsum(rng.normal(size=(n, 6)), axis=0)
    b = np.cumsum(rng.normal(size=(m, 6)), axis=0)
    cost, path = dtw_path(a, b, standardise_channels=False)
    assert cost == pytest.approx(dtw_ndim.distance(a, b), rel=1e-10)
    # the path is monotone, contiguous, spans both ends and realises the cost
    assert tuple(path[0]) == (0, 0) and tuple(path[-1]) == (n - 1, m - 1)
    steps = np.diff(path, axis=0)
    assert np.all((steps >= 0) & (steps <= 1)) and np.all(steps.sum(axis=1) >= 1)
    realised = np.sqrt(((a[path[:, 0]] - b[path[:, 1]]) ** 2).sum())
    assert realised == pytest.approx(cost, rel=1e-9)


@pytest.mark.parametrize("window", [1, 3, 8])
def test_window_equals_dtaidistance(window):
    """Ours: |i - j| <= window (Sakoe-Chiba radius); dtaidistance: |i - j| < window."""
    from dtaidistance import dtw_ndim

    rng = np.random.default_rng(window)
    a, b = (np.cumsum(rng.normal(size=(60, 3)), axis=0) for _ in range(2))
    cost, path = dtw_path(a, b, window=window, standardise_channels=False)
    assert cost == pytest.approx(dtw_ndim.distance(a, b, window=window + 1), rel=1e-10)
    assert np.abs(path[:, 0] - path[:, 1]).max() <= window


def test_batch_equals_single_and_window_too_small_raises():
    rng = np.random.default_rng(2)
    A = rng.normal(size=(4, 30, 2))
    b = rng.normal(size=(35, 2))
    costs, paths = dtw_batch(A, b)
    for k in range(4):
        c, p = dtw_path(A[k], b, standardise_channels=False)
        assert costs[k] == pytest.approx(c)
        np.testing.assert_array_equal(paths[k], p)
    with pytest.raises(ValueError, match="window"):
        dtw_batch(A, b, window=2)


def test_align_recovers_a_time_warp():
    s = np.linspace(0, 1, 80)
    curve = lambda u: np.column_stack([np.sin(2 * np.pi * u), u**2])  # noqa: E731
    ref = curve(s)
    warped = [curve(s**p) for p in (0.8, 1.0, 1.25)]
    aligned = align_to_reference(warped, ref=ref)
    for a in aligned:
        assert a.shape == ref.shape
        assert np.abs(a - ref).max() < 0.1  # one sample step of the steepest channel
    assert np.abs(warped[2] - ref).max() > 0.3
    mean_aligned = align_to_reference(warped)  # reference = the mean, iterated
    assert len(mean_aligned) == 3 and mean_aligned[0].shape == (80, 2)


@pytest.mark.parametrize("window", [None, 3, 12], ids=["free", "w3", "w12"])
def test_c_backend_equals_our_numpy_reference(window):
    """dtw_batch takes its paths from dtaidistance's C code; our numpy version must agree."""
    rng = np.random.default_rng(11 if window is None else window)
    A = np.cumsum(rng.normal(size=(6, 75, 6)), axis=1)
    b = A.mean(axis=0) + rng.normal(scale=0.3, size=(75, 6))
    costs_c, paths_c = dtw_batch(A, b, window)
    costs_np, paths_np = dtw_batch_numpy(A, b, window)
    np.testing.assert_allclose(costs_c, costs_np, rtol=1e-12)
    for pc, pn in zip(paths_c, paths_np, strict=True):
        np.testing.assert_array_equal(pc, pn)
