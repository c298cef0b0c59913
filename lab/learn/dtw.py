"""Multi-dimensional dynamic time warping (paper section 2.3).

Local cost: squared Euclidean distance between (standardised) samples; the path minimises
its sum; the reported cost is the square root of that sum (dtaidistance's ``dtw_ndim``
convention, so costs compare one to one). Optional Sakoe-Chiba window ``|i - j| <= window``.

The warping paths come from dtaidistance's C implementation (``warping_path_fast`` with
``use_ndim``: ~10x faster than numpy here); :func:`dtw_batch_numpy` is our own numpy version,
kept as the reference the tests hold it to (same costs, same paths). Its forward pass is
vectorised per row: ``D[i, j] = min(a_j, D[i, j-1] + c_ij)`` with
``a_j = c_ij + min(D[i-1, j-1], D[i-1, j])`` is a running minimum of ``a_k - S_k`` plus the
prefix sum ``S_j`` of the row costs (``np.minimum.accumulate``), batched over sequences.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from dtaidistance import dtw as _dtai

from lab.learn.arrays import as_array

__all__ = ["align_to_reference", "dtw_batch", "dtw_batch_numpy", "dtw_path", "standardise"]


def _check(a: np.ndarray, name: str) -> np.ndarray:
    return as_array(a, name, ("n", "d"), column_if_1d=True, min_rows=1)


def standardise(seqs: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Pooled per-channel mean and std (std floored at 1e-12) of several (n_i, d) arrays."""
    allx = np.concatenate([np.asarray(s, float) for s in seqs], axis=0)
    mu = allx.mean(axis=0)
    sd = allx.std(axis=0)
    return mu, np.where(sd > 1e-12, sd, 1.0)


def _batch_args(
    A: np.ndarray, b: np.ndarray, window: int | None
) -> tuple[np.ndarray, np.ndarray, int | None]:
    b = _check(b, "dtw b")
    A = as_array(A, "dtw A", ("p", "n", b.shape[1]))
    if window is not None:
        window = int(window)
        if window < abs(A.shape[1] - b.shape[0]):
            raise ValueError(
                f"dtw window {window} < |n - m| = {abs(A.shape[1] - b.shape[0])}: no path exists"
            )
    return A, b, window


def dtw_batch(
    A: np.ndarray, b: np.ndarray, window: int | None = None
) -> tuple[np.ndarray, list[np.ndarray]]:
    """DTW of several equal-length sequences ``A`` (p, n, d) against one ``b`` (m, d).

    Returns costs (p,) and paths, each (L, 2) int pairs ``(i, j)`` from (0, 0) to
    (n-1, m-1). No standardisation here (see :func:`dtw_path`).
    """
    A, b, window = _batch_args(A, b, window)
    # dtaidistance's window counts the diagonal itself: |i - j| < window.
    kw = {} if window is None else {"window": window + 1}
    b_c = np.ascontiguousarray(b)
    found = [
        _dtai.warping_path_fast(
            np.ascontiguousarray(a), b_c, use_ndim=True, include_distance=True, **kw
        )
        for a in A
    ]
    paths = [np.asarray(path, dtype=int) for path, _ in found]
    costs = np.array([cost for _, cost in found], dtype=float)
    return costs, paths


def dtw_batch_numpy(
    A: np.ndarray, b: np.ndarray, window: int | None = None
) -> tuple[np.ndarray, list[np.ndarray]]:
    """:func:`dtw_batch` in numpy (the reference implementation; same arguments, results)."""
    A, b, window = _batch_args(A, b, window)
    p, n, _ = A.shape
    m = b.shape[0]
    # local costs c[p, i, j]
    c = (
        np.einsum("pid,pid->pi", A, A)[:, :, None]
        + np.einsum("jd,jd->j", b, b)[None, None, :]
        - 2.0 * np.einsum("pid,jd->pij", A, b)
    )
    np.maximum(c, 0.0, out=c)
    if window is not None:
        ii, jj = np.indices((n, m))
        c = np.where((np.abs(ii - jj) <= window)[None], c, np.inf)
    D = np.empty((p, n, m))
    D[:, 0] = np.cumsum(c[:, 0], axis=1)
    for i in range(1, n):
        ci = c[:, i]
        prev = D[:, i - 1]
        a = ci.copy()
        a[:, 0] += prev[:, 0]
        a[:, 1:] += np.minimum(prev[:, :-1], prev[:, 1:])
        S = np.cumsum(np.where(np.isfinite(ci), ci, 0.0), axis=1)
        with np.errstate(invalid="ignore"):
            run = np.minimum.accumulate(a - S, axis=1) + S
        D[:, i] = np.where(np.isfinite(ci), np.minimum(a, run), np.inf)
    costs = np.sqrt(D[:, -1, -1])
    paths = [_backtrack(D[k]) for k in range(p)]
    return costs, paths


def _backtrack(D: np.ndarray) -> np.ndarray:
    n, m = D.shape
    Dl = D.tolist()
    i, j = n - 1, m - 1
    path = [(i, j)]
    while i > 0 or j > 0:
        if i == 0:
            j -= 1
        elif j == 0:
            i -= 1
        else:
            d, u, lft = Dl[i - 1][j - 1], Dl[i - 1][j], Dl[i][j - 1]
            if d <= u and d <= lft:
                i, j = i - 1, j - 1
            elif u <= lft:
                i -= 1
            else:
                j -= 1
        path.append((i, j))
    return np.asarray(path[::-1], dtype=int)


def dtw_path(
    a: np.ndarray, b: np.ndarray, window: int | None = None, standardise_channels: bool = True
) -> tuple[float, np.ndarray]:
    """DTW between ``a`` (n, d) and ``b`` (m, d).

    Channels are standardised with the pooled mean/std of ``a`` and ``b`` unless
    ``standardise_channels=False``. Returns ``(cost, path)``, path (L, 2) int ``(i, j)``.
    """
    a = _check(a, "dtw_path a")
    b = _check(b, "dtw_path b")
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"dtw_path a and b need the same channels, got {a.shape}, {b.shape}")
    if standardise_channels:
        mu, sd = standardise([a, b])
        a, b = (a - mu) / sd, (b - mu) / sd
    costs, paths = dtw_batch(a[None], b, window)
    return float(costs[0]), paths[0]


def _warp_onto(seq: np.ndarray, path: np.ndarray, n_ref: int) -> np.ndarray:
    """Average the samples of ``seq`` matched to each reference index (path (i_seq, j_ref))."""
    out = np.zeros((n_ref, seq.shape[1]))
    cnt = np.zeros(n_ref)
    np.add.at(out, path[:, 1], seq[path[:, 0]])
    np.add.at(cnt, path[:, 1], 1.0)
    return out / cnt[:, None]


def align_to_reference(
    seqs: Sequence[np.ndarray],
    ref: np.ndarray | None = None,
    window: int | None = None,
    n_iter: int = 2,
) -> list[np.ndarray]:
    """Warp each sequence onto the reference time axis (paper section 2.3).

    Parameters
    ----------
    seqs : list of (n, d) arrays of one common length n (after equidistant deletion).
    ref : (n_ref, d) reference; default the mean sequence. With ``n_iter > 1`` the mean of
        the aligned sequences becomes the next reference (only when ``ref`` is None).
    window : Sakoe-Chiba window in samples.

    Returns
    -------
    list of (n_ref, d) arrays.
    """
    seqs = [_check(s, f"seqs[{i}]") for i, s in enumerate(seqs)]
    if not seqs:
        raise ValueError("align_to_reference needs at least one sequence")
    shapes = {s.shape for s in seqs}
    if len(shapes) != 1:
        raise ValueError(f"seqs must share one shape (cut them first), got {sorted(shapes)}")
    if int(n_iter) != n_iter or n_iter < 1:
        raise ValueError(f"n_iter must be an integer >= 1, got {n_iter}")
    S = np.stack(seqs)
    mu, sd = standardise(seqs)
    Sz = (S - mu) / sd
    fixed = ref is not None
    r = _check(ref, "ref") if fixed else S.mean(axis=0)
    if r.shape[1] != S.shape[2]:
        raise ValueError(f"ref must have {S.shape[2]} channels, got {r.shape}")
    aligned = list(S)
    for _ in range(1 if fixed else int(n_iter)):
        _, paths = dtw_batch(Sz, (r - mu) / sd, window)
        aligned = [_warp_onto(s, pth, r.shape[0]) for s, pth in zip(S, paths, strict=True)]
        r = np.mean(aligned, axis=0)
    return aligned
