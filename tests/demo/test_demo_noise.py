"""The noise pieces: each deterministic in its Generator, with the documented shape."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from lab.demo import noise

T = np.arange(0, 8.0 + 1e-9, 1 / 120)


@pytest.mark.parametrize("kind", ["bell", "plateau"])
@pytest.mark.parametrize("hes", [(0, 0), (3, 3)], ids=["no-hesitation", "three"])
def test_progress_monotone_zero_to_one(kind, hes):
    p = noise.progress_profile(np.random.default_rng(1), T, kind, 0.6, hes)
    assert p.s[0] == 0.0 and p.s[-1] == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.diff(p.s) >= 0)
    assert len(p.hesitation_times_s) == hes[0]
    # The hand nearly stops at a hesitation: against the same profile without hesitations
    # (same draws for the speed variation), the speed drops to at most 15 % there.
    p0 = noise.progress_profile(np.random.default_rng(1), T, kind, 0.6, (0, 0))
    ratio = p.speed[1:-1] / p0.speed[1:-1]
    far = ratio[np.argmin(np.abs(T[1:-1] - 0.5))]  # before any hesitation: normalisation only
    for c in p.hesitation_times_s:
        assert ratio[np.argmin(np.abs(T[1:-1] - c))] <= 0.15 * far + 1e-12


def test_route_deviation_zero_at_ends():
    s = np.linspace(0, 1, 200)
    d = noise.route_deviation(np.random.default_rng(2), s, 0.008)
    assert np.allclose(d[[0, -1]], 0.0, atol=1e-15)
    peak = np.max(np.linalg.norm(d, axis=1))
    assert 0.004 - 1e-12 <= peak <= 0.008 + 1e-12


def test_tremor_band_and_amplitude():
    x = noise.band_limited_tremor(np.random.default_rng(3), 2000, 0.005, (6.0, 12.0), 1e-3)
    assert np.allclose(np.sqrt(2.0 * np.mean(x**2, axis=0)), 1e-3)
    spec = np.abs(np.fft.rfft(x, axis=0)) ** 2
    f = np.fft.rfftfreq(2000, 0.005)
    outside = spec[(f < 6.0) | (f > 12.0)].sum()
    assert outside < 1e-20 * spec.sum()


def test_tremor_needs_a_fine_grid():
    with pytest.raises(ValueError, match="time step"):
        noise.band_limited_tremor(np.random.default_rng(0), 100, 0.1, (6.0, 12.0), 1e-3)


def test_drift_starts_at_zero_and_is_bounded():
    tau = np.linspace(0, 1, 100)
    d = noise.slow_drift(np.random.default_rng(4), tau, 1e-3)
    assert np.all(d[0] == 0.0) and np.linalg.norm(d[-1]) <= 1e-3
    assert np.all(np.diff(np.linalg.norm(d, axis=1)) >= -1e-15)  # grows, no wiggle


@pytest.mark.parametrize("seed", range(5))
def test_glitches_isolated_and_in_range(seed):
    off, hit = noise.sensor_glitches(np.random.default_rng(seed), 80, (1, 3), (5e-3, 15e-3))
    mags = np.linalg.norm(off, axis=1)
    assert set(np.flatnonzero(mags).tolist()) == set(hit)
    assert np.all((mags[list(hit)] >= 5e-3 - 1e-12) & (mags[list(hit)] <= 15e-3 + 1e-12))
    assert min(hit) >= 2 and max(hit) <= 77
    starts = [i for i in hit if i - 1 not in hit]
    assert 1 <= len(starts) <= 3
    assert all(b - a >= 4 for a, b in itertools.pairwise(starts))


@pytest.mark.parametrize(
    "draw",
    [
        lambda g: noise.progress_profile(g, T, "plateau", 0.3, (0, 2)).s,
        lambda g: noise.route_deviation(g, np.linspace(0, 1, 50), 0.01),
        lambda g: noise.band_limited_tremor(g, 500, 0.01, (6.0, 12.0), 1e-3),
        lambda g: noise.slow_drift(g, np.linspace(0, 1, 50), 1e-3),
        lambda g: noise.sensor_glitches(g, 80, (1, 3), (5e-3, 1e-2))[0],
    ],
    ids=["progress", "route", "tremor", "drift", "glitches"],
)
def test_each_piece_deterministic(draw):
    a, b, c = (draw(np.random.default_rng(s)) for s in (9, 9, 10))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
