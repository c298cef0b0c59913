"""The batched EM (all runs of a BIC scan at once) against scikit-learn and against itself."""

import numpy as np
import pytest

from lab.learn.gmm import GaussianMixtureModel, _em_batch, _init_kmeanspp, select_by_bic


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(3)
    t = np.tile(np.linspace(0, 1, 75), 10)
    X = np.column_stack([t, np.sin(2 * np.pi * t), np.cos(3 * t), t**2])
    X += rng.normal(0, 0.05, X.shape) * [0, 1, 1, 1]
    return (X - X.mean(0)) / X.std(0)


@pytest.mark.parametrize("k", [2, 4, 5])
def test_each_run_of_a_batch_is_scikit_learns_em_from_the_same_init(data, k):
    """Same init, same tol: same number of iterations, log-likelihood and BIC to 1e-10."""
    from sklearn.mixture import GaussianMixture

    inits = [
        GaussianMixtureModel(k)._init_kbins(data),
        _init_kmeanspp(data, k, np.random.default_rng(0)),
    ]
    others = [_init_kmeanspp(data, j, np.random.default_rng(j)) for j in (1, 3, 6)]
    runs = _em_batch(data, others[:1] + inits + others[1:], reg=1e-6, tol=1e-4, max_iter=200)[1:3]
    for R, run in zip(inits, runs, strict=True):
        w0, m0, c0 = GaussianMixtureModel(k)._m_step(data, R)
        sk = GaussianMixture(
            k,
            covariance_type="full",
            reg_covar=1e-6,
            tol=1e-4,
            max_iter=200,
            weights_init=w0,
            means_init=m0,
            precisions_init=np.linalg.inv(c0),
        ).fit(data)
        ours = GaussianMixtureModel(k)._adopt(run)
        assert run.converged and sk.converged_
        assert run.n_iter == sk.n_iter_
        assert ours.log_likelihood(data) == pytest.approx(sk.score(data), rel=1e-10)
        assert ours.bic(data) == pytest.approx(sk.bic(data), rel=1e-10)
        assert run.log_likelihood == pytest.approx(sk.score(data), rel=1e-10)


def test_the_scan_equals_fitting_each_k_alone(data):
    _, curve = select_by_bic(data, k_max=5, rng=np.random.default_rng(7), n_init=3)
    gen = np.random.default_rng(7)
    alone = {k: GaussianMixtureModel(k, n_init=3, rng=gen).fit(data).bic(data) for k in range(1, 6)}
    assert curve.keys() == alone.keys()
    for k in curve:
        assert curve[k] == pytest.approx(alone[k], rel=1e-12)


def test_more_initialisations_never_lose(data):
    one = GaussianMixtureModel(5, n_init=1).fit(data)
    five = GaussianMixtureModel(5, n_init=5, rng=0).fit(data)
    assert five.lower_bound_ >= one.lower_bound_
    assert five.lower_bound_ == pytest.approx(five.log_likelihood(data), rel=1e-12)


def test_max_iter_stops_unconverged_runs(data):
    m = GaussianMixtureModel(4, max_iter=2, tol=0.0).fit(data)
    assert m.n_iter_ == 2 and not m.converged_
    with pytest.raises(ValueError, match="max_iter"):
        GaussianMixtureModel(2, max_iter=0)
