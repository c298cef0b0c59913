"""The twist's GMM scan: several initialisations per K by default, never worse than one."""

import numpy as np
import pytest

from lab.learn.gmm import N_INIT, select_by_bic
from lab.learn.twist import learn_twist


def _demos(seed: int) -> list[np.ndarray]:
    """Ten tremor-noisy 300 deg twists of 75-93 samples (x, y, z m; alpha, beta, gamma rad)."""
    rng = np.random.default_rng(seed)
    demos = []
    for _ in range(10):
        n = int(rng.integers(75, 94))
        p = 3 * np.linspace(0, 1, n) ** 2 - 2 * np.linspace(0, 1, n) ** 3
        X = np.column_stack(
            [
                0.4 + 0.003 * p,
                0.1 + 0 * p,
                0.3 - 0.003 * p,
                np.pi - 0.05 + 0 * p,
                0 * p,
                np.deg2rad(300.0) * p,
            ]
        )
        demos.append(X + rng.normal(0, 1, X.shape) * [3e-4, 3e-4, 3e-4, 4e-3, 4e-3, 4e-3])
    return demos


def test_the_default_scan_uses_several_inits_and_beats_one_at_every_k():
    demos = _demos(4)
    several = learn_twist(demos, rng=0)
    one = learn_twist(demos, rng=0, n_init=1)
    assert N_INIT > 1
    assert several.bic.keys() == one.bic.keys()
    # K = 1 has a single partition; above it the k-bins run is one of the N_INIT runs (to the
    # last bits: a batch of another size may round its matrix products differently)
    assert several.bic[1] == pytest.approx(one.bic[1], rel=1e-12)
    for k in several.bic:
        assert several.bic[k] <= one.bic[k] + 1e-8
    assert several.bic[several.n_components] == min(several.bic.values())


def _scan_data(demos: list[np.ndarray], monkeypatch) -> np.ndarray:
    """The standardised data ``learn_twist`` hands to its BIC scan."""
    import lab.learn.twist as twist_module

    seen: list[np.ndarray] = []
    scan = twist_module.select_by_bic

    def spy(Z, **kw):
        seen.append(np.array(Z))
        return scan(Z, **kw)

    monkeypatch.setattr(twist_module, "select_by_bic", spy)
    learn_twist(demos, rng=0)
    return seen[-1]


def test_the_scan_is_as_good_as_scikit_learns_multi_start(monkeypatch):
    """The selected model's BIC against scikit-learn's best over K with as many inits (its
    k-means initialisation, the same tolerance and regulariser), on the twist data of six
    seeds. Both are multi-start local searches, so on one data set either may find the better
    optimum (gaps of -23 to +36 on BIC values near 5700 are seen); what must hold is that
    ours is as good on average (mean gap within 0.1 % of the BIC) and never far worse (1 %).
    A one-start scan was up to 216 worse (3.8 %)."""
    from sklearn.mixture import GaussianMixture

    gaps = []
    for seed in (2, 3, 6, 7, 8, 10):
        Z = _scan_data(_demos(seed), monkeypatch)
        model, curve = select_by_bic(Z, 8, rng=seed, n_init=N_INIT)
        sk = min(
            GaussianMixture(
                k,
                covariance_type="full",
                n_init=N_INIT,
                tol=1e-4,
                reg_covar=1e-6,
                random_state=seed,
            )
            .fit(Z)
            .bic(Z)
            for k in range(1, 9)
        )
        gaps.append((curve[model.n_components] - sk) / abs(sk))
    assert np.mean(gaps) <= 1e-3, gaps
    assert max(gaps) <= 1e-2, gaps
