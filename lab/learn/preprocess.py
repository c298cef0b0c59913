"""Preprocessing of demonstrations: angle unwrapping, spike (singular point) removal and
equidistant deletion to a common length (paper section 4.1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lab.learn.arrays import as_array

__all__ = ["SpikeResult", "equidistant_delete", "remove_spikes", "unwrap_angles"]

_MAD_TO_SIGMA = 1.4826  # MAD of a normal distribution -> standard deviation
_ROUNDS = 2


@dataclass(frozen=True, eq=False)
class SpikeResult:
    """X : (n, d) cleaned copy. mask : (n,) bool, samples where any channel was replaced.
    n_replaced : number of such samples."""

    X: np.ndarray
    mask: np.ndarray
    n_replaced: int


def _as_2d(X: np.ndarray, name: str) -> np.ndarray:
    return as_array(X, name, ("n", "d"), column_if_1d=True, min_rows=1)


def unwrap_angles(X: np.ndarray, columns: slice | list[int] | None = None) -> np.ndarray:
    """Unwrap angle channels (rad) so that a crossing of +-pi has no 2 pi jump.

    X : (n, d). columns : which channels are angles (default: all). Returns a copy.
    """
    X = _as_2d(X, "unwrap_angles X").copy()
    cols = slice(None) if columns is None else columns
    X[:, cols] = np.unwrap(X[:, cols], axis=0)
    return X


def remove_spikes(
    X: np.ndarray,
    window: int = 13,
    n_sigmas: float = 2.5,
    degree: int = 6,
    max_width: int = 2,
    neighbours: int = 3,
) -> SpikeResult:
    """Find and replace spikes (singular points): samples that jump away from a smooth motion
    and back, one or ``max_width`` consecutive samples long (paper section 4.1).

    Test: a local polynomial (``degree``, centred ``window``, shifted inside the data at the
    ends) fitted to the samples *around* a candidate set S predicts S; the residual is
    standardised per channel by the channel's robust (MAD) noise scale and by the variance
    of the prediction, and averaged over S and the channels (``t2``, ~1 for noise). The
    polynomial removes the motion however fast it is, so a 5 mm glitch is visible on a TCP
    moving 20 mm per sample, which a running-median rank test cannot see. Motion the
    polynomial cannot follow (a 10 Hz record of a hand speeding up from 2 to 40 mm per
    sample within 0.3 s) leaves residuals of its own on *consecutive* samples, so the
    threshold is relative to the same statistic at the ``neighbours`` samples on each side
    (computed with S left out too): ``t2 > n_sigmas**2 * max(1, local t2)``. A spike stands
    alone; a burst of motion does not.

    Spikes are taken greedily, strongest first (one sample or a run of up to ``max_width``:
    a two-sample glitch shifts every single-sample fit next to it), each left out of all later
    fits; then, weakest first, any sample that is no longer significant with the other spikes
    left out is given back. Two rounds: the noise scale is re-estimated without the first
    round's spikes. Spikes are replaced by the polynomial prediction from their clean
    neighbours (all channels of a spike sample).

    Parameters
    ----------
    X : (n, d), e.g. 10 Hz poses with unwrapped angles (all channels are tested jointly).
    window : odd >= 5, samples of a local fit. n_sigmas : > 0, threshold (see above).
    degree : >= 1, of the local polynomial (lowered to ``window - 5`` for short data).
    max_width : longest run of consecutive samples taken as one spike. neighbours : >= 1.
    """
    X = _as_2d(X, "remove_spikes X")
    _check_spike_args(window, n_sigmas, degree, max_width, neighbours)
    n = X.shape[0]
    w = min(int(window), n - (1 - n % 2))  # odd, <= n
    deg = min(int(degree), w - 5)
    if deg < 1:
        return SpikeResult(X.copy(), np.zeros(n, bool), 0)
    fit = _LocalFit(n, w, deg)
    # noise-free data: the polynomial's own error is not a spike (0.1 % of a typical step)
    step = np.median(np.abs(np.diff(X, axis=0)), axis=0)
    floor = 1e-3 * step + 1e-9 * (1.0 + np.abs(X).max(axis=0))
    thr = float(n_sigmas) ** 2
    runs = _candidate_runs(n, int(max_width))
    # scores change only near a new spike: rescore the runs within reach of it
    reach = w + int(neighbours) + int(max_width)
    excl = np.zeros(n, bool)
    for _ in range(_ROUNDS):
        Z = X / _noise_scale(fit, X, excl, floor)
        excl = _take_spikes(fit, Z, runs, reach, int(neighbours), thr)
        _give_back(fit, Z, excl, int(neighbours), thr)
    out = X.copy()
    if excl.any():
        idx = np.flatnonzero(excl)
        r, _ = fit.residual(X, idx[:, None], excl, idx[:, None], idx)
        out[idx] = X[idx] - r
    return SpikeResult(out, excl, int(excl.sum()))


def _check_spike_args(
    window: int, n_sigmas: float, degree: int, max_width: int, neighbours: int
) -> None:
    """One line naming the first bad parameter of :func:`remove_spikes`."""
    if int(window) != window or window < 5 or window % 2 == 0:
        raise ValueError(f"remove_spikes window must be an odd integer >= 5, got {window}")
    if not n_sigmas > 0:
        raise ValueError(f"remove_spikes n_sigmas must be > 0, got {n_sigmas}")
    if int(degree) != degree or degree < 1:
        raise ValueError(f"remove_spikes degree must be an integer >= 1, got {degree}")
    if int(max_width) != max_width or max_width < 1:
        raise ValueError(f"remove_spikes max_width must be an integer >= 1, got {max_width}")
    if int(neighbours) != neighbours or neighbours < 1:
        raise ValueError(f"remove_spikes neighbours must be an integer >= 1, got {neighbours}")


def _noise_scale(fit: _LocalFit, X: np.ndarray, excl: np.ndarray, floor: np.ndarray) -> np.ndarray:
    """Per-channel robust (MAD) noise scale of the single-sample leave-one-out residuals of
    the samples not in ``excl``, at least ``floor``."""
    n = X.shape[0]
    every = np.arange(n)[:, None]
    r, q = fit.residual(X, every, excl, every, every[:, 0])
    r = r / np.sqrt(q)[:, None]
    sigma = _MAD_TO_SIGMA * np.median(np.abs(r[~excl] - np.median(r[~excl], 0)), axis=0)
    return np.maximum(sigma, floor)


def _candidate_runs(n: int, max_width: int) -> np.ndarray:
    """Every run of 1..``max_width`` consecutive samples, (m, max_width); a shorter run padded
    by repeating its last index."""
    return np.concatenate(
        [
            np.minimum(
                np.arange(n - k + 1)[:, None] + np.arange(max_width),
                np.arange(n - k + 1)[:, None] + k - 1,
            )
            for k in range(1, max_width + 1)
        ]
    )


def _take_spikes(
    fit: _LocalFit, Z: np.ndarray, runs: np.ndarray, reach: int, neighbours: int, thr: float
) -> np.ndarray:
    """Greedily, strongest first, the runs scoring above ``thr`` (each left out of all later
    fits; at most a third of the samples): the mask of samples taken."""
    n = Z.shape[0]
    excl = np.zeros(n, bool)
    score = np.full(len(runs), -np.inf)
    todo = np.ones(len(runs), bool)
    while excl.sum() < n // 3:
        free = ~excl[runs].any(axis=1)
        score[~free] = -np.inf
        todo &= free
        if todo.any():
            score[todo] = _score(fit, Z, excl, runs[todo], neighbours, thr)
        j = int(np.argmax(score))
        if not score[j] > thr:
            break
        excl[runs[j]] = True
        todo = np.abs(runs[:, 0] - runs[j, 0]) <= reach
    return excl


def _give_back(
    fit: _LocalFit, Z: np.ndarray, excl: np.ndarray, neighbours: int, thr: float
) -> None:
    """Clear in ``excl``, weakest first, every sample that is no longer a spike with the
    others left out (in place)."""
    n = Z.shape[0]
    while excl.any():
        idx = np.flatnonzero(excl)
        others = np.broadcast_to(excl, (idx.size, n)).copy()
        others[np.arange(idx.size), idx] = False
        s = _score(fit, Z, others, idx[:, None], neighbours)
        k = int(np.argmin(s))
        if s[k] > thr:
            break
        excl[idx[k]] = False


def _score(
    fit: _LocalFit,
    Z: np.ndarray,
    excl: np.ndarray,
    members: np.ndarray,
    neighbours: int,
    above: float = 0.0,
) -> np.ndarray:
    """Spike score of each candidate run ``members[k]`` (m, width; consecutive indices, a
    shorter run padded by repeating its last) of standardised ``Z``: mean squared residual
    per channel of the run (~1 for noise) over the same figure at the ``neighbours`` samples
    on each side (with the run left out too), the latter floored at 1. The neighbours are
    fitted only for runs whose own figure exceeds ``above`` (the others get that upper bound
    of their score)."""
    n, d = Z.shape
    r, q = fit.residual(Z, members, excl, members, (members[:, 0] + members[:, -1]) // 2)
    score = (r * r).sum(axis=1) / (q * d)
    sel = np.flatnonzero(score > above)
    if not sel.size:
        return score
    mem = members[sel]
    exs = excl if excl.ndim == 1 else excl[sel]
    owner, pos, drop = [], [], []
    for j in [mem[:, 0] - o for o in range(1, neighbours + 1)] + [
        mem[:, -1] + o for o in range(1, neighbours + 1)
    ]:
        ok = (j >= 0) & (j < n)
        ok[ok] &= ~(exs[j[ok]] if excl.ndim == 1 else exs[np.flatnonzero(ok), j[ok]])
        owner.append(np.flatnonzero(ok))
        pos.append(j[ok])
    own = np.concatenate(owner)
    if not own.size:
        return score
    jk = np.concatenate(pos)
    drop = np.column_stack([mem[own], jk])
    rj, qj = fit.residual(Z, jk[:, None], exs if excl.ndim == 1 else exs[own], drop, jk)
    ref = np.bincount(own, weights=(rj * rj).sum(axis=1) / (qj * d), minlength=sel.size)
    cnt = np.bincount(own, minlength=sel.size)
    score[sel] /= np.maximum(ref / np.maximum(cnt, 1), 1.0)
    return score


class _LocalFit:
    """Leave-set-out local polynomial predictions on a fixed window grid."""

    def __init__(self, n: int, w: int, deg: int) -> None:
        self.n, self.w = n, w
        u = (np.arange(w) - (w - 1) / 2) / ((w - 1) / 2)
        self.V = np.vander(u, deg + 1, increasing=True)  # (w, p)
        self.VV = (self.V[:, :, None] * self.V[:, None, :]).reshape(w, -1)
        self.ridge = 1e-9 * np.eye(deg + 1)

    def residual(
        self,
        X: np.ndarray,
        pos: np.ndarray,
        excl: np.ndarray,
        drop: np.ndarray,
        centre: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Mean residual of ``X[pos[k]]`` (pos (m, kp)) against the local fit, (m, d), and
        its variance factor (m,) for unit white noise. Fit k uses the window centred on
        ``centre[k]`` (shifted inside the data) and leaves out the samples ``drop[k]``
        (m, kd), which must include ``pos[k]``, and those where ``excl`` (n,) or ``excl[k]``
        (m, n) is True."""
        n, w = self.n, self.w
        start = np.clip(centre - w // 2, 0, n - w)
        win = start[:, None] + np.arange(w)  # (m, w)
        keep = ~(excl[win] if excl.ndim == 1 else np.take_along_axis(excl, win, axis=1))
        keep &= ~(win[:, :, None] == drop[:, None, :]).any(axis=2)
        off = pos - start[:, None]  # (m, kp)
        # the maps depend only on the keep pattern and the offsets: solve each distinct one once
        bits = int(w).bit_length()
        if w + bits * off.shape[1] <= 52:
            # exact in a double below 2**53 (a float matmul is faster than an integer one)
            code = keep @ 2.0 ** np.arange(w) + off @ 2.0 ** (w + bits * np.arange(off.shape[1]))
            _, first, inv = np.unique(code, return_index=True, return_inverse=True)
        else:
            first, inv = np.arange(len(pos)), np.arange(len(pos))
        Wt, ou = keep[first].astype(float), off[first]
        A = (Wt @ self.VV).reshape(-1, *self.ridge.shape) + self.ridge
        e = self.V[ou].mean(axis=1)  # (u, p)
        g = np.linalg.solve(A, e[:, :, None])[..., 0]
        Lu = -(g @ self.V.T) * Wt  # (u, w): minus the prediction weights ...
        Lu += (np.arange(w)[None, :, None] == ou[:, None, :]).mean(axis=2)
        L = Lu[inv.ravel()]  # ... plus the mean of the members' unit vectors
        return np.einsum("mw,mwd->md", L, X[win]), np.einsum("mw,mw->m", L, L)


def equidistant_delete(X: np.ndarray, length: int) -> np.ndarray:
    """Cut ``X`` (n, d) to ``length`` samples by deleting equidistant samples (paper 4.1).

    Keeps indices ``round(linspace(0, n - 1, length))`` (first and last always kept).
    """
    X = _as_2d(X, "equidistant_delete X")
    n = X.shape[0]
    if int(length) != length or length < 2 or length > n:
        raise ValueError(f"equidistant_delete length must be an integer in [2, {n}], got {length}")
    idx = np.round(np.linspace(0, n - 1, int(length))).astype(int)
    return X[idx].copy()
