"""Gaussian mixture model by EM with full covariances (paper Eqs. 8-10) and BIC selection.

Definitions match scikit-learn's ``GaussianMixture(covariance_type="full")``: ``reg`` is added
to every covariance diagonal, ``log_likelihood`` is the mean per-sample log density and
``bic = -2 n log_likelihood + n_params ln n`` with
``n_params = K d (d + 1) / 2 + K d + K - 1``.

Initialisations (all seeded): the first is a time-split k-bins (the data are sorted by the
first column, the time, and split into K equal bins, as pbdlib does for time-indexed
demonstrations); further ones (``n_init > 1``) are k-means++ style seeds drawn from ``rng``.
The best final log-likelihood wins.
"""

from __future__ import annotations

import math

import numpy as np

from lab.learn.arrays import as_array

__all__ = ["GaussianMixtureModel", "select_by_bic"]

SCHEMA = "screwlab.gmm/1"


def _rng(rng: np.random.Generator | int | None) -> np.random.Generator:
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or isinstance(rng, (int, np.integer)):
        if rng is None:
            raise ValueError("pass a numpy Generator or an int seed (no hidden global state)")
        return np.random.default_rng(int(rng))
    raise ValueError(f"rng must be a numpy Generator or an int seed, got {type(rng)}")


def _log_gauss(X: np.ndarray, means: np.ndarray, covs: np.ndarray) -> np.ndarray:
    """log N(x; mu_k, Sigma_k) for all samples and components, (n, K)."""
    d = X.shape[1]
    L = np.linalg.cholesky(covs)  # (K, d, d)
    Linv = np.linalg.inv(L)
    # (x - mu)^T Sigma^-1 (x - mu) = |L^-1 (x - mu)|^2 = |L^-1 x - L^-1 mu|^2
    sol = X @ np.swapaxes(Linv, 1, 2) - (Linv @ means[:, :, None])[:, None, :, 0]  # (K, n, d)
    maha = (sol * sol).sum(axis=2)
    logdet = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)
    return (-0.5 * (d * math.log(2.0 * math.pi) + logdet[:, None] + maha)).T


def _logsumexp(a: np.ndarray) -> np.ndarray:
    m = a.max(axis=1, keepdims=True)
    return (m + np.log(np.exp(a - m).sum(axis=1, keepdims=True)))[:, 0]


class GaussianMixtureModel:
    """EM Gaussian mixture, full covariances.

    Parameters
    ----------
    n_components : K >= 1. reg : diagonal regularisation added to each covariance.
    n_init : number of initialisations (1 = time-split k-bins only).
    max_iter, tol : EM stops when the mean log-likelihood improves by less than ``tol``.
    rng : numpy Generator or int seed (used only when ``n_init > 1``).

    Attributes (after fit): ``weights_`` (K,), ``means_`` (K, d), ``covariances_`` (K, d, d),
    ``converged_``, ``n_iter_``, ``lower_bound_`` (mean log-likelihood).
    """

    def __init__(
        self,
        n_components: int,
        reg: float = 1e-6,
        n_init: int = 1,
        max_iter: int = 200,
        tol: float = 1e-4,
        rng: np.random.Generator | int = 0,
    ) -> None:
        if int(n_components) != n_components or n_components < 1:
            raise ValueError(f"n_components must be an integer >= 1, got {n_components}")
        if not reg >= 0:
            raise ValueError(f"reg must be >= 0, got {reg}")
        if int(n_init) != n_init or n_init < 1:
            raise ValueError(f"n_init must be an integer >= 1, got {n_init}")
        self.n_components = int(n_components)
        self.reg = float(reg)
        self.n_init = int(n_init)
        self.max_iter = int(max_iter)
        self.tol = float(tol)
        self.rng = _rng(rng)

    # ------------------------------------------------------------------ init
    def _m_step(self, X: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, ...]:
        nk = R.sum(axis=0) + 10 * np.finfo(float).eps
        means = (R.T @ X) / nk[:, None]
        diff = X[None, :, :] - means[:, None, :]  # (K, n, d)
        covs = np.swapaxes(diff * R.T[:, :, None], 1, 2) @ diff / nk[:, None, None]
        covs += self.reg * np.eye(X.shape[1])
        return nk / X.shape[0], means, covs

    def _init_kbins(self, X: np.ndarray) -> np.ndarray:
        n, K = X.shape[0], self.n_components
        order = np.argsort(X[:, 0], kind="stable")
        R = np.zeros((n, K))
        R[order, np.minimum((np.arange(n) * K) // n, K - 1)] = 1.0
        return R

    def _init_kmeanspp(self, X: np.ndarray) -> np.ndarray:
        n, K = X.shape[0], self.n_components
        Xs = (X - X.mean(0)) / np.where(X.std(0) > 0, X.std(0), 1.0)
        centers = [Xs[self.rng.integers(n)]]
        for _ in range(1, K):
            d2 = np.min([((Xs - c) ** 2).sum(1) for c in centers], axis=0)
            p = d2 / d2.sum() if d2.sum() > 0 else np.full(n, 1.0 / n)
            centers.append(Xs[self.rng.choice(n, p=p)])
        lab = np.argmin([((Xs - c) ** 2).sum(1) for c in centers], axis=0)
        R = np.zeros((n, K))
        R[np.arange(n), lab] = 1.0
        return R

    # ------------------------------------------------------------------- fit
    def fit(self, X: np.ndarray) -> GaussianMixtureModel:
        """Fit by EM. X : (n, d), n >= K; the first column is used by the k-bins init."""
        X = as_array(X, "GMM.fit X", ("n", "d"))
        if X.shape[0] < self.n_components:
            raise ValueError(f"GMM.fit needs n >= K = {self.n_components}, got n = {X.shape[0]}")
        best = None
        for k in range(self.n_init):
            R = self._init_kbins(X) if k == 0 else self._init_kmeanspp(X)
            params = self._m_step(X, R)
            ll_old = -np.inf
            converged = False
            n_it = 0
            for it in range(1, self.max_iter + 1):
                n_it = it
                logp = _log_gauss(X, params[1], params[2]) + np.log(params[0])
                lse = _logsumexp(logp)
                ll = float(lse.mean())
                R = np.exp(logp - lse[:, None])
                params = self._m_step(X, R)
                if abs(ll - ll_old) < self.tol:
                    converged = True
                    break
                ll_old = ll
            ll = float(self._score(X, *params).mean())
            if best is None or ll > best[0]:
                best = (ll, params, converged, n_it)
        ll, (w, mu, cov), self.converged_, self.n_iter_ = best
        self.weights_, self.means_, self.covariances_ = w, mu, cov
        self.lower_bound_ = ll
        return self

    def _score(self, X, w, mu, cov) -> np.ndarray:
        return _logsumexp(_log_gauss(X, mu, cov) + np.log(w))

    def score_samples(self, X: np.ndarray) -> np.ndarray:
        """Per-sample log density, (n, d) -> (n,)."""
        X = as_array(X, "GMM.score_samples X", ("n", self.means_.shape[1]))
        return self._score(X, self.weights_, self.means_, self.covariances_)

    def log_likelihood(self, X: np.ndarray) -> float:
        """Mean per-sample log-likelihood (scikit-learn's ``score``)."""
        return float(self.score_samples(X).mean())

    def n_parameters(self) -> int:
        """Free parameters: ``K d (d+1)/2 + K d + K - 1``."""
        K, d = self.means_.shape
        return int(K * d * (d + 1) / 2 + K * d + K - 1)

    def bic(self, X: np.ndarray) -> float:
        """``-2 n log_likelihood + n_params ln n`` (scikit-learn's definition)."""
        n = np.asarray(X).shape[0]
        return float(-2.0 * self.log_likelihood(X) * n + self.n_parameters() * math.log(n))

    def to_dict(self) -> dict:
        """JSON-able, versioned parameters."""
        return {
            "schema": SCHEMA,
            "weights": self.weights_.tolist(),
            "means": self.means_.tolist(),
            "covariances": self.covariances_.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict) -> GaussianMixtureModel:
        """Rebuild from :meth:`to_dict` output."""
        if data.get("schema") != SCHEMA:
            raise ValueError(
                f"GMM.from_dict: schema must be {SCHEMA!r}, got {data.get('schema')!r}"
            )
        w = np.asarray(data["weights"], float)
        m = cls(n_components=len(w))
        m.weights_ = w
        m.means_ = np.asarray(data["means"], float)
        m.covariances_ = np.asarray(data["covariances"], float)
        K = len(w)
        if m.means_.ndim != 2 or m.means_.shape[0] != K or m.covariances_.shape[:1] != (K,):
            raise ValueError("GMM.from_dict: inconsistent weights/means/covariances shapes")
        return m


def select_by_bic(
    X: np.ndarray,
    k_max: int = 8,
    rng: np.random.Generator | int = 0,
    n_init: int = 1,
    reg: float = 1e-6,
) -> tuple[GaussianMixtureModel, dict[int, float]]:
    """Fit K = 1..k_max and return the model with the lowest BIC and the whole BIC curve."""
    if int(k_max) != k_max or k_max < 1:
        raise ValueError(f"k_max must be an integer >= 1, got {k_max}")
    gen = _rng(rng)
    n = np.asarray(X).shape[0]
    k_max = min(int(k_max), n)
    models, curve = {}, {}
    for k in range(1, k_max + 1):
        m = GaussianMixtureModel(k, reg=reg, n_init=n_init, rng=gen).fit(X)
        models[k] = m
        curve[k] = m.bic(X)
    best = min(curve, key=lambda k: (curve[k], k))
    return models[best], curve
