"""Preprocessing of demonstrations: angle unwrapping, spike (singular point) removal and
equidistant deletion to a common length (paper section 4.1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

__all__ = ["SpikeResult", "equidistant_delete", "remove_spikes", "unwrap_angles"]

_MAD_TO_SIGMA = 1.4826  # MAD of a normal distribution -> standard deviation


@dataclass(frozen=True, eq=False)
class SpikeResult:
    """X : (n, d) cleaned copy. mask : (n,) bool, samples where any channel was replaced.
    n_replaced : number of such samples."""

    X: np.ndarray
    mask: np.ndarray
    n_replaced: int


def _as_2d(X: np.ndarray, name: str) -> np.ndarray:
    X = np.asarray(X, dtype=float)
    if X.ndim == 1:
        X = X[:, None]
    if X.ndim != 2 or X.shape[0] < 1 or not np.all(np.isfinite(X)):
        raise ValueError(f"{name} must be a finite (n, d) array, got shape {X.shape}")
    return X


def unwrap_angles(X: np.ndarray, columns: slice | list[int] | None = None) -> np.ndarray:
    """Unwrap angle channels (rad) so that a crossing of +-pi has no 2 pi jump.

    X : (n, d). columns : which channels are angles (default: all). Returns a copy.
    """
    X = _as_2d(X, "unwrap_angles X").copy()
    cols = slice(None) if columns is None else columns
    X[:, cols] = np.unwrap(X[:, cols], axis=0)
    return X


def remove_spikes(
    X: np.ndarray, window: int = 7, n_sigmas: float = 5.0, max_iter: int = 5
) -> SpikeResult:
    """Hampel-type filter: replace samples far from their running median.

    A channel value is a spike if ``|x - med| > n_sigmas * sigma``, where ``med`` is the
    median of the other samples of the centred ``window`` (odd; the ends are padded by point
    reflection, which keeps a linear trend) and ``sigma`` the channel's robust (MAD) scale of
    ``x - med`` over the whole sequence. The textbook Hampel filter uses the local MAD of the
    window instead, which on a steep trend (a twist turns ~0.1 rad per sample) is the trend
    itself and hides spikes; the residual from the running median is trend-free. ``sigma`` is
    floored at 5 % of the median sample-to-sample step so noise-free curvature is not
    flagged. Spikes are replaced by ``med``. Only the window maximum is flagged per pass (a
    spike shifts its neighbours' medians), so runs of up to ``max_iter`` neighbouring spikes
    are removed.

    Parameters
    ----------
    X : (n, d), e.g. 10 Hz poses with unwrapped angles. window : odd >= 3. n_sigmas : > 0.
    max_iter : detection passes (each replaces the strongest spike of every window).
    """
    X = _as_2d(X, "remove_spikes X")
    if int(window) != window or window < 3 or window % 2 == 0:
        raise ValueError(f"remove_spikes window must be an odd integer >= 3, got {window}")
    if not n_sigmas > 0:
        raise ValueError(f"remove_spikes n_sigmas must be > 0, got {n_sigmas}")
    n = X.shape[0]
    h = int(window) // 2
    if n < window:
        return SpikeResult(X.copy(), np.zeros(n, bool), 0)
    others = np.r_[0:h, h + 1 : int(window)]

    def residual(Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # point reflection at the ends keeps a linear trend (no false edge spikes); the sample
        # itself is left out of its median (else the residual distribution is peaked at 0 and
        # its MAD underestimates the tails)
        Yp = np.pad(Y, ((h, h), (0, 0)), mode="reflect", reflect_type="odd")
        med = np.median(sliding_window_view(Yp, window, axis=0)[:, :, others], axis=2)
        return Y - med, med

    resid, med = residual(X)
    sigma = _MAD_TO_SIGMA * np.median(np.abs(resid - np.median(resid, axis=0)), axis=0)
    # floor for noise-free data: 5 % of the typical sample-to-sample step
    step = np.median(np.abs(np.diff(X, axis=0)), axis=0)
    sigma = np.maximum(sigma, 0.05 * step + 1e-12 * (1.0 + np.abs(X).max(axis=0)))[None, :]
    out = X.copy()
    replaced = np.zeros(X.shape, dtype=bool)
    for _ in range(max_iter):
        z = np.abs(resid) / sigma
        # a spike on a steep trend shifts its neighbours' medians by one rank, so only the
        # local maximum of |z| within the window is flagged; repeat for the next ones
        zp = np.pad(z, ((h, h), (0, 0)), mode="constant")
        local_max = z >= sliding_window_view(zp, window, axis=0).max(axis=2)
        bad = (z > n_sigmas) & local_max
        if not bad.any():
            break
        out = np.where(bad, med, out)
        replaced |= bad
        resid, med = residual(out)
    mask = replaced.any(axis=1)
    return SpikeResult(out, mask, int(mask.sum()))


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
