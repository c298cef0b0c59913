"""GMM vs scikit-learn, GMR vs the gmr package."""

import json

import numpy as np
import pytest

from lab.learn.gmm import GaussianMixtureModel, select_by_bic
from lab.learn.regression import gmr


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(0)
    t = np.tile(np.linspace(0, 1, 75), 10)
    X = np.column_stack(
        [t, np.sin(2 * np.pi * t), np.cos(3 * t), t**2] + [0.0 * t] * 0
    ) + rng.normal(0, 0.05, (t.size, 4)) * [0, 1, 1, 1]
    return X


@pytest.mark.parametrize("k", [1, 3, 5])
def test_log_likelihood_and_bic_equal_scikit_learn(data, k):
    from sklearn.mixture import GaussianMixture

    ours = GaussianMixtureModel(k, reg=1e-6, tol=1e-10, max_iter=500).fit(data)
    sk = GaussianMixture(k, covariance_type="full", reg_covar=1e-6)
    sk.weights_, sk.means_, sk.covariances_ = ours.weights_, ours.means_, ours.covariances_
    sk.precisions_cholesky_ = np.linalg.cholesky(np.linalg.inv(ours.covariances_))
    assert ours.log_likelihood(data) == pytest.approx(sk.score(data), rel=1e-12)
    assert ours.bic(data) == pytest.approx(sk.bic(data), rel=1e-12)
    np.testing.assert_allclose(ours.score_samples(data), sk.score_samples(data), rtol=1e-10)


@pytest.mark.parametrize("k", [2, 4])
def test_em_converges_to_scikit_learns_fixed_point_from_the_same_init(data, k):
    from sklearn.mixture import GaussianMixture

    ours = GaussianMixtureModel(k, tol=1e-12, max_iter=2000)
    R = ours._init_kbins(data)
    w0, m0, c0 = ours._m_step(data, R)
    ours.fit(data)
    sk = GaussianMixture(
        k,
        covariance_type="full",
        reg_covar=1e-6,
        tol=1e-12,
        max_iter=2000,
        weights_init=w0,
        means_init=m0,
        precisions_init=np.linalg.inv(c0),
    ).fit(data)
    np.testing.assert_allclose(ours.means_, sk.means_, atol=1e-5)
    np.testing.assert_allclose(ours.covariances_, sk.covariances_, atol=1e-5)
    assert ours.log_likelihood(data) == pytest.approx(sk.score(data), abs=1e-8)


def test_select_by_bic_returns_the_whole_curve_and_its_argmin(data):
    best, curve = select_by_bic(data, k_max=6, rng=np.random.default_rng(1), n_init=2)
    assert sorted(curve) == [1, 2, 3, 4, 5, 6]
    assert best.n_components == min(curve, key=curve.get)
    assert best.bic(data) == pytest.approx(curve[best.n_components])
    assert best.n_components > 1  # a sine over t is not one Gaussian
    _, curve2 = select_by_bic(data, k_max=6, rng=np.random.default_rng(1), n_init=2)
    assert curve2 == curve  # seeded: same curve


def test_gmm_roundtrip_and_errors(data):
    m = GaussianMixtureModel(3).fit(data)
    back = GaussianMixtureModel.from_dict(json.loads(json.dumps(m.to_dict())))
    assert back.log_likelihood(data) == m.log_likelihood(data)
    with pytest.raises(ValueError, match="n >= K"):
        GaussianMixtureModel(5).fit(data[:3])
    with pytest.raises(ValueError, match="Generator or an int"):
        GaussianMixtureModel(2, rng=None)


@pytest.mark.parametrize("in_idx", [[0], [0, 2]], ids=["time", "two_inputs"])
def test_gmr_equals_gmr_package(data, in_idx):
    from gmr import GMM

    model = GaussianMixtureModel(4).fit(data)
    ref = GMM(4, priors=model.weights_, means=model.means_, covariances=model.covariances_)
    xq = data[::37][:, in_idx]
    mean, cov = gmr(model, xq if len(in_idx) > 1 else xq[:, 0], in_idx=in_idx)
    for i, x in enumerate(xq):
        mvn = ref.condition(in_idx, x).to_mvn()
        np.testing.assert_allclose(mean[i], mvn.mean, atol=1e-8, rtol=1e-8)
        np.testing.assert_allclose(cov[i], mvn.covariance, atol=1e-8, rtol=1e-8)


def test_gmr_single_component_is_the_conditional_gaussian():
    mu = np.array([[1.0, 2.0]])
    S = np.array([[[2.0, 0.6], [0.6, 0.5]]])

    class M:
        weights_, means_, covariances_ = np.array([1.0]), mu, S

    mean, cov = gmr(M, np.array([0.0, 3.0]))
    np.testing.assert_allclose(mean[:, 0], 2.0 + 0.3 * (np.array([0.0, 3.0]) - 1.0))
    np.testing.assert_allclose(cov[:, 0, 0], 0.5 - 0.6**2 / 2.0)
    with pytest.raises(ValueError, match="in_idx"):
        gmr(M, np.zeros(2), in_idx=[2])
