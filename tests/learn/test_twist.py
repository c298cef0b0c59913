"""Preprocessing and the twist pipeline on synthetic demonstrations with known truth."""

import json

import numpy as np
import pytest

from lab.learn.preprocess import equidistant_delete, remove_spikes, unwrap_angles
from lab.learn.twist import TwistSkill, learn_twist, smoothness

NOISE = np.array([3e-4, 3e-4, 3e-4, 4e-3, 4e-3, 4e-3])  # tremor: m, rad


def truth(s: np.ndarray, gamma0: float = np.pi - 0.3) -> np.ndarray:
    """A 300 deg twist about z with small drifts (x, y, z m; alpha, beta, gamma rad)."""
    p = 3 * s**2 - 2 * s**3
    return np.column_stack(
        [
            0.4 + 0.003 * np.sin(2 * np.pi * s),
            0.1 + 0.002 * s,
            0.3 - 0.00292 * p,
            np.pi - 0.05 + 0.02 * np.sin(np.pi * s),
            0.01 * np.cos(np.pi * s),
            gamma0 + np.deg2rad(300.0) * p,
        ]
    )


def make_demos(seed: int, warp: bool = True, wrap: bool = True):
    rng = np.random.default_rng(seed)
    demos, spikes = [], []
    amps = np.linspace(-1, 1, 10)
    for i in range(10):
        n = int(rng.integers(75, 94))
        s = np.linspace(0, 1, n)
        u = s + 0.05 * np.sin(np.pi * s) * amps[i] if warp else s
        X = truth(u) + rng.normal(0, 1, (n, 6)) * NOISE
        k = rng.choice(np.arange(5, n - 5), 2, replace=False)
        X[k[0], 0] += 0.02  # a 20 mm spike
        X[k[1], 5] += 0.5  # a 29 deg spike
        if wrap:
            X[:, 3:] = (X[:, 3:] + np.pi) % (2 * np.pi) - np.pi
        demos.append(X)
        spikes.append(np.sort(k))
    return demos, spikes


def test_unwrap_and_equidistant_delete():
    a = np.array([3.0, 3.1, -3.1, -3.0])
    np.testing.assert_allclose(unwrap_angles(a)[:, 0], [3.0, 3.1, 2 * np.pi - 3.1, 2 * np.pi - 3])
    X = np.arange(93.0)[:, None]
    Y = equidistant_delete(X, 75)
    assert Y.shape == (75, 1) and Y[0, 0] == 0 and Y[-1, 0] == 92
    assert np.all(np.diff(Y[:, 0]) >= 1) and np.all(np.diff(Y[:, 0]) <= 2)
    with pytest.raises(ValueError, match="length"):
        equidistant_delete(X, 100)


def test_spikes_are_found_and_replaced():
    demos, spikes = make_demos(11)
    found = 0
    false_pos = 0
    for X, k in zip(demos, spikes, strict=True):
        res = remove_spikes(unwrap_angles(X, slice(3, 6)))
        assert res.mask[k].all()  # both injected spikes found
        found += res.mask[k].sum()
        false_pos += res.n_replaced - res.mask[k].sum()
        assert res.n_replaced == int(res.mask.sum())
        assert np.abs(res.X[k[0], 0] - truth(np.array([0.5]))[0, 0]) < 0.01
    assert found == 20
    assert false_pos <= 2  # tremor is not a spike
    clean = remove_spikes(np.linspace(0, 1, 50)[:, None] ** 2)
    assert clean.n_replaced == 0  # a smooth trend is not a spike, not even at the ends


@pytest.fixture(scope="module")
def skill_and_truth():
    demos, _ = make_demos(3)
    skill = learn_twist(demos, dt=0.1, rng=np.random.default_rng(0))
    return skill, demos


def test_pipeline_shapes_and_bic(skill_and_truth):
    skill, demos = skill_and_truth
    L = min(len(d) for d in demos)
    assert skill.t.shape == (L,) and skill.mean.shape == (L, 6) and skill.cov.shape == (L, 6, 6)
    assert sorted(skill.bic) == list(range(1, 9))
    assert skill.n_components == min(skill.bic, key=skill.bic.get)
    assert 20 <= skill.outliers_removed <= 23
    assert np.all(np.linalg.eigvalsh(skill.cov) > -1e-12)


def test_gmr_is_close_to_truth_and_smoother_than_mean_and_raw(skill_and_truth):
    skill, _ = skill_and_truth
    demos_nowarp, _ = make_demos(5, warp=False)
    sk = learn_twist(demos_nowarp, rng=np.random.default_rng(0))
    L = len(sk.t)
    tr = truth(np.linspace(0, 1, L))
    avg = np.mean(sk.aligned, axis=0)
    rms_gmr = np.sqrt(((sk.mean - tr) ** 2).mean(axis=0))
    rms_mean = np.sqrt(((avg - tr) ** 2).mean(axis=0))
    # tremor-dominated channels: GMR within tremor level and closer than the plain mean
    assert np.all(rms_gmr[:5] < 3 * NOISE[:5])
    assert np.mean(rms_gmr[:5] / NOISE[:5]) < 0.7 * np.mean(rms_mean[:5] / NOISE[:5])
    # the 300 deg twist angle is dominated by timing (sample-index DTW and deletion
    # rounding at ~0.1 rad per sample), not by tremor: GMR and mean are both within ~2 deg
    assert rms_gmr[5] < np.deg2rad(3.0) and rms_mean[5] < np.deg2rad(3.0)
    for s in (skill, sk):
        for m in ("peak_to_peak", "variance", "jerk"):
            raw, mean, g = (s.stats[m][k] for k in ("raw", "mean", "gmr"))
            assert np.all(raw >= mean) and np.all(mean >= g), m  # paper Fig. 10


def test_twist_crossing_180_degrees_has_no_jump(skill_and_truth):
    skill, demos = skill_and_truth
    wrapped = demos[0][:, 5]
    assert np.abs(np.diff(wrapped)).max() > np.pi  # the input does jump
    step = np.abs(np.diff(skill.mean[:, 5])).max()
    assert step < np.deg2rad(10)
    turned = skill.mean[-1, 5] - skill.mean[0, 5]
    assert np.rad2deg(turned) == pytest.approx(300, abs=5)


def test_smoothness_definition_on_known_signals():
    n = 101
    s = np.linspace(0, 1, n)[:, None]
    st = smoothness(3.0 * s)
    np.testing.assert_allclose(st["peak_to_peak"], 0.0, atol=1e-9)  # constant rate
    np.testing.assert_allclose(st["variance"], 0.0, atol=1e-9)
    noisy = smoothness(3.0 * s + 1e-3 * np.random.default_rng(0).normal(size=(n, 1)))
    assert noisy["peak_to_peak"][0] > 0.1


def test_skill_roundtrip_and_bad_input(skill_and_truth):
    skill, _ = skill_and_truth
    back = TwistSkill.from_dict(json.loads(json.dumps(skill.to_dict())))
    np.testing.assert_array_equal(back.mean, skill.mean)
    assert back.bic == skill.bic
    with pytest.raises(ValueError, match=r"demos\[0\]"):
        learn_twist([np.zeros((80, 5))])
    with pytest.raises(ValueError, match="Generator or an int"):
        learn_twist([np.zeros((80, 6))] * 2, rng=None)


def test_dtw_aligns_the_turn_not_the_tremor():
    """Timing differs by up to +-5 % of the twist between demonstrations: aligned, the angles
    must agree far better than the raw ones do, and the GMR band must say so (2 sigma of a
    few degrees, not tens): DTW on channels scaled by their spread matched the tremor of the
    five still channels instead and left the angles more scattered than no alignment at all."""
    demos, _ = make_demos(11, wrap=False)
    sk = learn_twist(demos, rng=np.random.default_rng(0))
    L = len(sk.t)
    cut = np.stack([equidistant_delete(d, L) for d in demos])
    raw_spread = np.degrees(cut[:, :, 5].std(axis=0)).max()
    aligned_spread = np.degrees(np.stack(sk.aligned)[:, :, 5].std(axis=0)).max()
    assert raw_spread > 10.0, "the demonstrations must differ in timing for this test"
    assert aligned_spread < 0.3 * raw_spread
    assert np.degrees(2 * np.sqrt(sk.cov[:, 5, 5])).max() < 0.5 * 2 * raw_spread
