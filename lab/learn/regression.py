"""Gaussian mixture regression (paper section 2.3; docs/method.md).

``h_k(x) ∝ pi_k N(x; mu_in,k, S_in,k)``, ``mu_out|in,k = mu_out,k + S_out,in,k S_in,k^-1
(x - mu_in,k)``, ``S_out|in,k = S_out,k - S_out,in,k S_in,k^-1 S_in,out,k``; mean
``sum_k h_k mu_k``; covariance by moment matching ``sum_k h_k (S_k + mu_k mu_k^T) - mu mu^T``
(the paper's ``sum h_k^2 S_k`` is the variance of the weighted mean of independent
components, not the predictive covariance; we follow docs/method.md §GMR and the ``gmr`` package).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from lab.learn.arrays import as_array

__all__ = ["gmr"]


def gmr(model, x_query: np.ndarray, in_idx: Sequence[int] = (0,)) -> tuple[np.ndarray, np.ndarray]:
    """Condition a GMM on its input dimensions at all query points at once.

    Parameters
    ----------
    model : object with ``weights_`` (K,), ``means_`` (K, D), ``covariances_`` (K, D, D).
    x_query : (m,) or (m, n_in) input values. in_idx : the n_in input dimensions.

    Returns
    -------
    mean (m, d_out), cov (m, d_out, d_out); output dimensions in increasing index order.
    """
    w = np.asarray(model.weights_, float)
    mu = np.asarray(model.means_, float)
    S = np.asarray(model.covariances_, float)
    K, Dd = mu.shape
    i_in = np.asarray(list(in_idx), dtype=int)
    if (
        i_in.size == 0
        or len(set(i_in.tolist())) != i_in.size
        or np.any(i_in < 0)
        or np.any(i_in >= Dd)
    ):
        raise ValueError(f"in_idx must be distinct indices in [0, {Dd}), got {list(in_idx)}")
    i_out = np.setdiff1d(np.arange(Dd), i_in)
    if i_out.size == 0:
        raise ValueError("in_idx leaves no output dimension")
    x = np.asarray(x_query, dtype=float)
    if x.ndim == 1:
        x = x[:, None] if i_in.size == 1 else x[None, :]
    x = as_array(x, "gmr x_query", ("m", i_in.size))
    S_ii = S[np.ix_(range(K), i_in, i_in)]
    S_oi = S[np.ix_(range(K), i_out, i_in)]
    S_oo = S[np.ix_(range(K), i_out, i_out)]
    L = np.linalg.cholesky(S_ii)
    diff = x[None, :, :] - mu[:, None, i_in]  # (K, m, n_in)
    sol = np.linalg.solve(L, np.swapaxes(diff, 1, 2))  # (K, n_in, m)
    maha = np.einsum("kim,kim->km", sol, sol)
    logdet = 2.0 * np.log(np.diagonal(L, axis1=1, axis2=2)).sum(axis=1)
    logp = np.log(w)[:, None] - 0.5 * (i_in.size * math.log(2 * math.pi) + logdet[:, None] + maha)
    logp -= logp.max(axis=0, keepdims=True)
    h = np.exp(logp)
    h /= h.sum(axis=0, keepdims=True)  # (K, m)
    gain = np.linalg.solve(S_ii, np.swapaxes(S_oi, 1, 2))  # (K, n_in, d_out) = S_ii^-1 S_io
    mu_c = mu[:, None, i_out] + np.einsum("kmi,kio->kmo", diff, gain)  # (K, m, d_out)
    S_c = S_oo - np.einsum("koi,kip->kop", S_oi, gain)  # (K, d_out, d_out)
    mean = np.einsum("km,kmo->mo", h, mu_c)
    second = np.einsum("km,kop->mop", h, S_c) + np.einsum("km,kmo,kmp->mop", h, mu_c, mu_c)
    cov = second - np.einsum("mo,mp->mop", mean, mean)
    cov = 0.5 * (cov + np.swapaxes(cov, 1, 2))
    return mean, cov
