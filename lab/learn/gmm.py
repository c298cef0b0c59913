"""Gaussian mixture model by EM with full covariances (paper Eqs. 8-10) and BIC selection.

Definitions match scikit-learn's ``GaussianMixture(covariance_type="full")``: ``reg`` is added
to every covariance diagonal, ``log_likelihood`` is the mean per-sample log density and
``bic = -2 n log_likelihood + n_params ln n`` with
``n_params = K d (d + 1) / 2 + K d + K - 1``. One EM step is scikit-learn's (E-step with the
current parameters, its mean log density is the lower bound; M-step; stop when the bound
changed by less than ``tol``), so from the same initialisation both reach the same parameters.

Initialisations (all seeded): the first is a time-split k-bins (the data are sorted by the
first column, the time, and split into K equal bins, as pbdlib does for time-indexed
demonstrations); further ones (``n_init > 1``) are k-means++ seeds drawn from ``rng``, each
refined by a few Lloyd steps. The best final log-likelihood wins (the first on a tie).

Why it is fast: every EM run of a fit, and of a whole BIC scan (all K, all initialisations),
advances in one batch. The components of all runs lie along one axis, so one E-step and one
M-step are a handful of numpy calls whatever the number of runs; the per-run log-sum-exp is a
segmented reduction. A run leaves the batch once it has converged.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from lab.learn.arrays import as_array

__all__ = ["N_INIT", "GaussianMixtureModel", "select_by_bic"]

SCHEMA = "screwlab.gmm/1"
#: Initialisations per K of the twist's BIC scan: the k-bins split and four k-means++ seeds.
N_INIT = 5
#: Lloyd steps that refine each k-means++ seed before EM starts from its labels.
LLOYD_STEPS = 5
_LOG_2PI = math.log(2.0 * math.pi)
_EPS10 = 10 * np.finfo(float).eps  # scikit-learn's guard against empty components


def _rng(rng: np.random.Generator | int | None) -> np.random.Generator:
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or isinstance(rng, (int, np.integer)):
        if rng is None:
            raise ValueError("pass a numpy Generator or an int seed (no hidden global state)")
        return np.random.default_rng(int(rng))
    raise ValueError(f"rng must be a numpy Generator or an int seed, got {type(rng)}")


# --------------------------------------------------------------------------- batched EM core
# Components of several mixtures ("runs") lie along one axis C, runs of equal K next to each
# other (:func:`_groups`); ``seg`` (C,) is the run of each component.


def _m_step(X: np.ndarray, R: np.ndarray, reg: float) -> tuple[np.ndarray, ...]:
    """Weights (C,), means (C, d), covariances (C, d, d) from responsibilities R (C, n).

    The exact (centred) form, scikit-learn's; used for the first step and by the tests.
    """
    nk = R.sum(axis=1) + _EPS10
    means = (R @ X) / nk[:, None]
    diff = X[None, :, :] - means[:, None, :]  # (C, n, d)
    covs = np.swapaxes(diff * R[:, :, None], 1, 2) @ diff
    covs /= nk[:, None, None]
    covs += reg * np.eye(X.shape[1])
    return nk / X.shape[0], means, covs


@functools.lru_cache(maxsize=16)
def _triangle(d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Upper-triangle indices of a d x d matrix and the weight of each entry in ``x^T P x``
    (1 on the diagonal, 2 off it): a symmetric matrix's d (d + 1) / 2 distinct entries."""
    iu, ju = np.triu_indices(d)
    return iu, ju, np.where(iu == ju, 1.0, 2.0)


def _outer_moments(X: np.ndarray) -> np.ndarray:
    """(n, d (d + 1) / 2): the distinct products ``x_i x_j`` (i <= j) of every sample."""
    iu, ju, _ = _triangle(X.shape[1])
    return X[:, iu] * X[:, ju]


def _m_step_moments(
    X: np.ndarray, XX: np.ndarray, R: np.ndarray, reg: float
) -> tuple[np.ndarray, ...]:
    """:func:`_m_step` by moments, ``Sigma = E_r[x x^T] - mu mu^T``: two GEMMs for all C, on
    the distinct entries of ``x x^T`` only (``XX`` from :func:`_outer_moments`).

    X must be centred and scaled (the scan standardises it), so the moment form loses only
    about ``eps |x|^2 / sigma^2`` relative to the centred one (1e-12 here): the EM path moves
    by that much, its fixed point does not.
    """
    n, d = X.shape
    iu, ju, _ = _triangle(d)
    nk = R.sum(axis=1) + _EPS10
    means = (R @ X) / nk[:, None]
    upper = (R @ XX) / nk[:, None]  # (C, T)
    covs = np.empty((R.shape[0], d, d))
    covs[:, iu, ju] = upper
    covs[:, ju, iu] = upper
    covs -= means[:, :, None] * means[:, None, :]
    covs += reg * np.eye(d)
    return nk / n, means, covs


def _log_weighted(X: np.ndarray, w: np.ndarray, means: np.ndarray, covs: np.ndarray) -> np.ndarray:
    """log pi_c + log N(x; mu_c, Sigma_c) for all components and samples, (C, n); exact
    (centred) form, used for every reported likelihood."""
    L = np.linalg.cholesky(covs)  # (C, d, d)
    Linv = np.linalg.inv(L)
    # (x - mu)^T Sigma^-1 (x - mu) = |L^-1 x - L^-1 mu|^2
    sol = X @ np.swapaxes(Linv, 1, 2)
    sol -= (Linv @ means[:, :, None])[:, None, :, 0]  # (C, n, d)
    maha = np.einsum("cnd,cnd->cn", sol, sol)
    logdet = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)
    return (np.log(w) - 0.5 * (X.shape[1] * _LOG_2PI + logdet))[:, None] - 0.5 * maha


def _log_weighted_moments(
    X: np.ndarray, XX: np.ndarray, w: np.ndarray, means: np.ndarray, covs: np.ndarray
) -> np.ndarray:
    """:func:`_log_weighted` by ``x^T P x - 2 x^T P mu + mu^T P mu`` (``P = Sigma^-1``): one
    GEMM for all C on the distinct entries of ``x x^T`` (``XX`` from :func:`_outer_moments`);
    for centred, scaled X (see :func:`_m_step_moments`)."""
    d = X.shape[1]
    iu, ju, twice = _triangle(d)
    L = np.linalg.cholesky(covs)
    Linv = np.linalg.inv(L)
    P = np.swapaxes(Linv, 1, 2) @ Linv  # (C, d, d)
    Pmu = (P @ means[:, :, None])[:, :, 0]  # (C, d)
    maha = (P[:, iu, ju] * twice) @ XX.T  # (C, n)
    maha -= 2.0 * (Pmu @ X.T)
    maha += (Pmu * means).sum(axis=1)[:, None]
    logdet = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)
    return (np.log(w) - 0.5 * (d * _LOG_2PI + logdet))[:, None] - 0.5 * maha


def _groups(sizes: np.ndarray) -> list[tuple[int, int, int]]:
    """``(first component, runs, K)`` for each stretch of consecutive runs of equal K.

    A stretch is one (runs, K, n) view of the (C, n) array, so a per-run reduction over its
    components is one contiguous ``max``/``sum`` over axis 1; numpy's ``reduceat`` over the
    component axis does the same about ten times slower (``bench/learn.py``).
    """
    out: list[tuple[int, int, int]] = []
    first = 0
    for k in sizes.tolist():
        if out and out[-1][2] == k:
            c, r, _ = out[-1]
            out[-1] = (c, r + 1, k)
        else:
            out.append((first, 1, k))
        first += k
    return out


def _responsibilities(logp: np.ndarray, groups: list[tuple[int, int, int]]) -> np.ndarray:
    """Normalise ``exp(logp)`` within each run, in place; the per-run mean log density (M,)."""
    ll = []
    for c, r, k in groups:
        block = logp[c : c + r * k].reshape(r, k, -1)
        mx = block.max(axis=1, keepdims=True)
        block -= mx
        np.exp(block, out=block)
        total = block.sum(axis=1, keepdims=True)
        block /= total
        ll.append((mx[:, 0] + np.log(total[:, 0])).mean(axis=1))
    return np.concatenate(ll)


def _segment_lse(logp: np.ndarray, groups: list[tuple[int, int, int]]) -> np.ndarray:
    """log sum_k exp(logp) over the components of each run, (M, n)."""
    out = []
    for c, r, k in groups:
        block = logp[c : c + r * k].reshape(r, k, -1)
        mx = block.max(axis=1)
        out.append(mx + np.log(np.exp(block - mx[:, None]).sum(axis=1)))
    return np.concatenate(out)


def _run_of_component(sizes: np.ndarray) -> np.ndarray:
    return np.repeat(np.arange(sizes.size), sizes)


@dataclass
class _Run:
    """One EM run's end: parameters, final mean log-likelihood, convergence."""

    weights: np.ndarray
    means: np.ndarray
    covariances: np.ndarray
    log_likelihood: float
    converged: bool
    n_iter: int


def _em_batch(
    X: np.ndarray, inits: list[np.ndarray], reg: float, tol: float, max_iter: int
) -> list[_Run]:
    """Run EM from each initial responsibility matrix (n, K_i) at once; one result per init."""
    sizes = np.array([R.shape[1] for R in inits], dtype=np.intp)
    n_runs = sizes.size
    w, mu, cov = _m_step(X, np.concatenate([R.T for R in inits], axis=0), reg)
    live = np.arange(n_runs)  # runs still iterating, in component order
    ll_old = np.full(n_runs, -np.inf)
    n_iter = np.zeros(n_runs, dtype=int)
    converged = np.zeros(n_runs, dtype=bool)
    final_w, final_mu, final_cov = np.empty_like(w), np.empty_like(mu), np.empty_like(cov)
    where = np.concatenate([[0], np.cumsum(sizes)])  # a run's components in the final arrays
    comp_pos = np.arange(sizes.sum())  # position of each live component in the final arrays
    groups, seg = _groups(sizes), _run_of_component(sizes)
    XX = _outer_moments(X)
    for it in range(1, max_iter + 1):
        E = _log_weighted_moments(X, XX, w, mu, cov)
        ll = _responsibilities(E, groups)  # the lower bound: mean log density
        w, mu, cov = _m_step_moments(X, XX, E, reg)
        n_iter[live] = it
        done = np.abs(ll - ll_old[live]) < tol
        ll_old[live] = ll
        if it == max_iter:
            done[:] = True
        else:
            converged[live[done]] = True
        if done.any():
            leaving = done[seg]
            pos = comp_pos[leaving]
            final_w[pos], final_mu[pos], final_cov[pos] = w[leaving], mu[leaving], cov[leaving]
            stay = ~leaving
            w, mu, cov, comp_pos = w[stay], mu[stay], cov[stay], comp_pos[stay]
            live = live[~done]
            if live.size == 0:
                break
            groups, seg = _groups(sizes[live]), _run_of_component(sizes[live])
    ll_final = _segment_lse(_log_weighted(X, final_w, final_mu, final_cov), _groups(sizes)).mean(
        axis=1
    )
    return [
        _Run(
            final_w[where[r] : where[r + 1]],
            final_mu[where[r] : where[r + 1]],
            final_cov[where[r] : where[r + 1]],
            float(ll_final[r]),
            bool(converged[r]),
            int(n_iter[r]),
        )
        for r in range(n_runs)
    ]


# --------------------------------------------------------------------------- initialisations


def _init_kbins(X: np.ndarray, K: int) -> np.ndarray:
    """Hard responsibilities (n, K): the samples sorted by time, split into K equal bins."""
    n = X.shape[0]
    order = np.argsort(X[:, 0], kind="stable")
    R = np.zeros((n, K))
    R[order, np.minimum((np.arange(n) * K) // n, K - 1)] = 1.0
    return R


def _init_kmeanspp(X: np.ndarray, K: int, rng: np.random.Generator) -> np.ndarray:
    """Hard responsibilities (n, K): k-means++ seeds (standardised data), then Lloyd steps."""
    n = X.shape[0]
    sd = X.std(0)
    Xs = (X - X.mean(0)) / np.where(sd > 0, sd, 1.0)
    centers = np.empty((K, X.shape[1]))
    centers[0] = Xs[rng.integers(n)]
    d2 = ((Xs - centers[0]) ** 2).sum(1)
    for k in range(1, K):
        total = d2.sum()
        p = d2 / total if total > 0 else np.full(n, 1.0 / n)
        centers[k] = Xs[rng.choice(n, p=p)]
        d2 = np.minimum(d2, ((Xs - centers[k]) ** 2).sum(1))
    sq = (Xs * Xs).sum(1)
    for step in range(LLOYD_STEPS + 1):
        lab = np.argmin(sq[None] - 2.0 * centers @ Xs.T + (centers * centers).sum(1)[:, None], 0)
        if step == LLOYD_STEPS:
            break
        onehot = lab[None, :] == np.arange(K)[:, None]  # (K, n)
        counts = onehot.sum(axis=1)
        filled = counts > 0  # an emptied cluster keeps its centre
        centers[filled] = (onehot @ Xs)[filled] / counts[filled, None]
    R = np.zeros((n, K))
    R[np.arange(n), lab] = 1.0
    return R


def _inits(X: np.ndarray, K: int, n_init: int, rng: np.random.Generator) -> list[np.ndarray]:
    """k-bins, then ``n_init - 1`` k-means++ seeds (K = 1 has one partition: one run)."""
    if K == 1:
        return [_init_kbins(X, 1)]
    return [_init_kbins(X, K)] + [_init_kmeanspp(X, K, rng) for _ in range(n_init - 1)]


def _best(runs: list[_Run]) -> _Run:
    best = runs[0]
    for r in runs[1:]:
        if r.log_likelihood > best.log_likelihood:
            best = r
    return best


# --------------------------------------------------------------------------- the model


class GaussianMixtureModel:
    """EM Gaussian mixture, full covariances.

    Parameters
    ----------
    n_components : K >= 1. reg : diagonal regularisation added to each covariance.
    n_init : number of initialisations (1 = time-split k-bins only).
    max_iter, tol : EM stops when the mean log-likelihood improves by less than ``tol``.
    rng : numpy Generator or int seed (used only when ``n_init > 1``).

    Attributes (after fit): ``weights_`` (K,), ``means_`` (K, d), ``covariances_`` (K, d, d),
    ``converged_``, ``n_iter_``, ``lower_bound_`` (final mean log-likelihood).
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
        if int(max_iter) != max_iter or max_iter < 1:
            raise ValueError(f"max_iter must be an integer >= 1, got {max_iter}")
        if not tol >= 0:
            raise ValueError(f"tol must be >= 0, got {tol}")
        self.n_components = int(n_components)
        self.reg = float(reg)
        self.n_init = int(n_init)
        self.max_iter = int(max_iter)
        self.tol = float(tol)
        self.rng = _rng(rng)

    # ------------------------------------------------------------------ init
    def _init_kbins(self, X: np.ndarray) -> np.ndarray:
        """The k-bins initial responsibilities (n, K) (the first initialisation)."""
        return _init_kbins(X, self.n_components)

    def _m_step(self, X: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, ...]:
        """Weights (K,), means (K, d), covariances (K, d, d) from responsibilities R (n, K)."""
        return _m_step(X, np.asarray(R, float).T, self.reg)

    # ------------------------------------------------------------------- fit
    def fit(self, X: np.ndarray) -> GaussianMixtureModel:
        """Fit by EM. X : (n, d), n >= K; the first column is used by the k-bins init."""
        X = as_array(X, "GMM.fit X", ("n", "d"))
        if X.shape[0] < self.n_components:
            raise ValueError(f"GMM.fit needs n >= K = {self.n_components}, got n = {X.shape[0]}")
        inits = _inits(X, self.n_components, self.n_init, self.rng)
        return self._adopt(_best(_em_batch(X, inits, self.reg, self.tol, self.max_iter)))

    def _adopt(self, run: _Run) -> GaussianMixtureModel:
        self.weights_, self.means_, self.covariances_ = run.weights, run.means, run.covariances
        self.converged_, self.n_iter_ = run.converged, run.n_iter
        self.lower_bound_ = run.log_likelihood
        return self

    def score_samples(self, X: np.ndarray) -> np.ndarray:
        """Per-sample log density, (n, d) -> (n,)."""
        X = as_array(X, "GMM.score_samples X", ("n", self.means_.shape[1]))
        logp = _log_weighted(X, self.weights_, self.means_, self.covariances_)
        return _segment_lse(logp, [(0, 1, logp.shape[0])])[0]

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
    tol: float = 1e-4,
    max_iter: int = 200,
) -> tuple[GaussianMixtureModel, dict[int, float]]:
    """Fit K = 1..k_max (``n_init`` runs each, all in one EM batch) and return the model with
    the lowest BIC and the whole BIC curve.

    The seeds are drawn K by K in increasing order, so the result equals fitting
    ``GaussianMixtureModel(K, n_init=n_init, rng=gen)`` for K = 1, 2, ... with one generator.
    """
    if int(k_max) != k_max or k_max < 1:
        raise ValueError(f"k_max must be an integer >= 1, got {k_max}")
    gen = _rng(rng)
    X = as_array(X, "select_by_bic X", ("n", "d"))
    k_max = min(int(k_max), X.shape[0])
    proto = {
        k: GaussianMixtureModel(k, reg, n_init, max_iter, tol, gen) for k in range(1, k_max + 1)
    }
    inits = {k: _inits(X, k, n_init, gen) for k in proto}
    runs = iter(_em_batch(X, [R for k in proto for R in inits[k]], reg, tol, max_iter))
    models = {k: m._adopt(_best([next(runs) for _ in inits[k]])) for k, m in proto.items()}
    curve = {k: m.bic(X) for k, m in models.items()}
    best = min(curve, key=lambda k: (curve[k], k))
    return models[best], curve
