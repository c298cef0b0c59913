"""Spike removal on approach-like data: the TCP moves up to ~20 mm per 0.1 s sample and the
demonstrator's glitches are 5-15 mm for one or two samples, so a glitch can be smaller than
one sample's motion (a running-median rank test finds about half of them there)."""

from __future__ import annotations

import numpy as np
import pytest

from lab.demo.demonstrator import demonstrate
from lab.learn.preprocess import remove_spikes
from lab.paths import SCENARIO_DIR
from lab.rng import demo_rng
from lab.scenario import load_scenario

from .conftest import min_jerk

SCENARIOS = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def _recall_precision(pairs) -> tuple[float, float]:
    tp = fp = fn = 0
    for found, truth in pairs:
        found, truth = set(found), set(truth)
        tp, fp, fn = tp + len(found & truth), fp + len(found - truth), fn + len(truth - found)
    return tp / max(1, tp + fn), tp / max(1, tp + fp)


def approach_like(rng: np.random.Generator, tremor_m: float = 3e-4):
    """(n, 6) pose-like record of a 0.4 m minimum-jerk move in 4-5 s at 10 Hz (peak ~20 mm
    per sample), slowly turning angles, white tremor, and 1-3 glitches of 5-15 mm in a random
    direction on one or two consecutive samples, kept 2 samples from the ends and apart."""
    n = int(rng.integers(41, 51))
    t = np.arange(n) * 0.1
    y0 = np.array([-0.45, 0.30, 0.60])
    u = rng.normal(size=3)
    clean = np.zeros((n, 6))
    clean[:, :3] = min_jerk(t, y0, y0 + 0.4 * u / np.linalg.norm(u))
    clean[:, 3:] = min_jerk(t, np.array([np.pi, 0.0, 0.3]), np.array([np.pi - 0.1, 0.05, 0.6]))
    X = clean + rng.normal(size=(n, 6)) * np.r_[[tremor_m] * 3, [tremor_m / 0.3] * 3]
    hit: list[int] = []
    k = int(rng.integers(1, 4))
    slot = (n - 4) // k
    for i in range(k):
        start = 2 + slot * i + int(rng.integers(2, slot - 4))
        v = rng.normal(size=3)
        v *= rng.uniform(5e-3, 15e-3) / np.linalg.norm(v)
        for j in range(start, start + int(rng.integers(1, 3))):
            X[j, :3] += v
            hit.append(j)
    return X, clean, hit


@pytest.mark.parametrize("tremor_m", [0.0, 3e-4], ids=["no_tremor", "tremor"])
def test_spikes_on_synthetic_approach(tremor_m):
    """(White tremor of 0.5 mm per axis is the detection limit of a 5 mm glitch at the default
    threshold: recall 0.88 there; real demonstrations, see below, are found fully.)"""
    rng = np.random.default_rng(42)
    pairs, err = [], []
    for _ in range(30):
        X, clean, hit = approach_like(rng, tremor_m)
        res = remove_spikes(X)
        pairs.append((np.flatnonzero(res.mask), hit))
        err.append(np.abs(res.X[hit, :3] - clean[hit, :3]).max())
    recall, precision = _recall_precision(pairs)
    assert recall >= 0.9 and precision >= 0.9, (recall, precision)
    # replaced by the prediction from the clean neighbours: back to within a few tremor sizes
    assert np.median(err) < 1e-3 + 5 * tremor_m


def test_two_sample_glitch_found_whole_and_neighbours_kept():
    """A two-sample glitch shifts every one-sample fit next to it; both its samples are found
    and nothing else, also when the glitch is as large as the motion per sample."""
    t = np.arange(45) * 0.1
    X = min_jerk(t, np.zeros(3), np.array([0.0, 0.4, 0.0]))
    X += np.random.default_rng(3).normal(size=X.shape) * 2e-4
    X[22:24] += [0.0, 0.0, 0.012]  # mid-move, where the TCP moves ~19 mm per sample
    X[30] += [0.006, 0.0, 0.0]
    res = remove_spikes(X)
    assert np.flatnonzero(res.mask).tolist() == [22, 23, 30]


def test_smooth_motion_is_not_a_spike():
    t = np.arange(45) * 0.1
    X = min_jerk(t, np.zeros(3), np.array([0.4, -0.2, 0.1]))
    assert remove_spikes(X).n_replaced == 0
    assert remove_spikes(np.sin(np.linspace(0, 6, 80))[:, None]).n_replaced == 0
    short = np.arange(5.0)[:, None]
    assert remove_spikes(short).n_replaced == 0  # too short for a local fit: left as is


def test_bad_arguments():
    X = np.zeros((20, 2))
    for kw in ({"window": 4}, {"window": 3}, {"n_sigmas": 0}, {"degree": 0}, {"max_width": 0}):
        with pytest.raises(ValueError):
            remove_spikes(X, **kw)
    with pytest.raises(ValueError):
        remove_spikes(np.full((10, 2), np.nan))


@pytest.fixture(scope="module")
def real_approach_demos():
    """The approach demonstration of every scenario, as the pipeline's demonstrator makes it
    (same generator). Two twists instead of ten: each demonstration has its own child
    generator, so the approach is the same (tests/demo checks it) and this is 3x faster."""
    out = []
    for name in SCENARIOS:
        sc = load_scenario(SCENARIO_DIR / f"{name}.yaml")
        d = sc.demonstrator.model_copy(update={"twist_count": 2})
        out.extend(demonstrate(sc.model_copy(update={"demonstrator": d}), demo_rng(sc)).approach)
    return out


def test_spikes_on_real_approach_demos(real_approach_demos):
    """recall and precision >= 0.9 over the seven scenarios' approach demonstrations (pose6:
    positions and angles tested jointly; the glitches are on the positions only)."""
    pairs = [
        (np.flatnonzero(remove_spikes(d.pose6()).mask), d.truth["glitch_indices"])
        for d in real_approach_demos
    ]
    assert sum(len(t) for _, t in pairs) >= 10  # enough glitches to mean something
    recall, precision = _recall_precision(pairs)
    assert recall >= 0.9 and precision >= 0.9, (recall, precision)
