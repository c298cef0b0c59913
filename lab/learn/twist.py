"""The twist pipeline (paper sections 2.3 and 4.1): ten noisy demonstrations -> one smooth
pose curve with a covariance band.

unwrap angles -> remove spikes (local polynomial test) -> equidistant deletion to a common length L
-> DTW of each demonstration onto the mean sequence (channels scaled by their noise, iterated)
-> GMM on (t, pose) with K chosen by BIC over 1..k_max (data standardised per column)
-> GMR at the L sample times.

Smoothness statistics (paper Fig. 10). The paper compares "peak-to-peak" and "variance" of
the raw demonstrations, their mean and the GMR curve and calls the smaller ones "smoother",
so both are measured on the sample-to-sample increments, not on the level of the signal
(which is dominated by the twist itself and equal for all three):

- ``r(s) = dx/ds``: finite-difference rate of a channel over the normalised phase
  ``s in [0, 1]`` (``np.diff(x) * (n - 1)``), so sequences of different lengths compare;
- ``peak_to_peak = max r - min r`` and ``variance = var r`` per channel;
- ``jerk``: RMS of the third finite difference rate ``d^3 x/ds^3``.

``"raw"`` averages the per-demonstration figures of the DTW-aligned demonstrations, ``"mean"``
is their mean and ``"gmr"`` the GMR mean: all three on the same time base. (Measured on the
demonstrations before alignment instead, a steep channel such as the 300 deg twist angle is
smoother raw than its aligned mean: warping by sample index repeats samples and adds rate
steps of about one sample's increment, larger than the tremor.)
For noisy demonstrations raw >= mean >= gmr is the paper's claim.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from lab.learn.arrays import as_array
from lab.learn.dtw import _warp_onto, dtw_batch
from lab.learn.gmm import N_INIT, GaussianMixtureModel, _rng, select_by_bic
from lab.learn.preprocess import equidistant_delete, remove_spikes, unwrap_angles
from lab.learn.regression import gmr
from lab.learner_needs import MIN_DEMO_SAMPLES

__all__ = ["MIN_SAMPLES", "TwistSkill", "learn_twist", "smoothness"]

SCHEMA = "screwlab.twist/1"
CHANNELS = ("x", "y", "z", "alpha", "beta", "gamma")
#: Fewest samples per demonstration and shortest common length L (see ``lab.learner_needs``).
MIN_SAMPLES = MIN_DEMO_SAMPLES


def smoothness(X: np.ndarray) -> dict[str, np.ndarray]:
    """Per-channel ``peak_to_peak``, ``variance`` (of dx/ds) and ``jerk`` of X (n, d)."""
    X = np.asarray(X, dtype=float)
    n = X.shape[0]
    if n < 4:
        raise ValueError(f"smoothness needs >= 4 samples, got {n}")
    r = np.diff(X, axis=0) * (n - 1)
    j = np.diff(X, n=3, axis=0) * (n - 1) ** 3
    return {
        "peak_to_peak": np.ptp(r, axis=0),
        "variance": r.var(axis=0),
        "jerk": np.sqrt((j**2).mean(axis=0)),
    }


@dataclass(frozen=True, eq=False)
class TwistSkill:
    """A learned twist (plain arrays).

    t : (L,) s. mean : (L, 6) x, y, z (m), alpha, beta, gamma (rad, unwrapped).
    cov : (L, 6, 6). n_components : K chosen by BIC. bic : {K: BIC}. outliers_removed :
    total spike samples replaced. aligned : DTW-aligned demonstrations, each (L, 6).
    stats : ``stats[measure][source]`` -> (6,), measure in peak_to_peak / variance / jerk,
    source in raw / mean / gmr (see the module docstring); the smoothness of "gmr" is taken
    after the end anchoring. gmm : the GMM in standardised
    units as a dict (``GaussianMixtureModel.to_dict``) plus ``scale_mean``/``scale_std``.
    """

    t: np.ndarray
    mean: np.ndarray
    cov: np.ndarray
    n_components: int
    bic: dict[int, float]
    outliers_removed: int
    aligned: list[np.ndarray]
    stats: dict[str, dict[str, np.ndarray]]
    gmm: dict = field(default_factory=dict)
    #: (2, 6): what the end anchoring added at the start and at the end (see ``learn_twist``).
    end_correction: np.ndarray = field(default_factory=lambda: np.zeros((2, 6)))

    def to_dict(self) -> dict:
        """JSON-able, versioned."""
        return {
            "schema": SCHEMA,
            "t": self.t.tolist(),
            "mean": self.mean.tolist(),
            "cov": self.cov.tolist(),
            "n_components": self.n_components,
            "bic": {str(k): v for k, v in self.bic.items()},
            "outliers_removed": self.outliers_removed,
            "aligned": [a.tolist() for a in self.aligned],
            "stats": {m: {s: v.tolist() for s, v in d.items()} for m, d in self.stats.items()},
            "gmm": self.gmm,
            "end_correction": self.end_correction.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict) -> TwistSkill:
        """Rebuild from :meth:`to_dict` output."""
        if data.get("schema") != SCHEMA:
            raise ValueError(
                f"TwistSkill.from_dict: schema must be {SCHEMA!r}, got {data.get('schema')!r}"
            )
        try:
            return cls(
                t=np.asarray(data["t"], float),
                mean=np.asarray(data["mean"], float),
                cov=np.asarray(data["cov"], float),
                n_components=int(data["n_components"]),
                bic={int(k): float(v) for k, v in data["bic"].items()},
                outliers_removed=int(data["outliers_removed"]),
                aligned=[np.asarray(a, float) for a in data["aligned"]],
                stats={
                    m: {s: np.asarray(v, float) for s, v in d.items()}
                    for m, d in data["stats"].items()
                },
                gmm=dict(data.get("gmm", {})),
                end_correction=np.asarray(data.get("end_correction", np.zeros((2, 6))), float),
            )
        except KeyError as e:
            raise ValueError(f"TwistSkill.from_dict: missing field {e.args[0]!r}") from e


def _clean_demos(
    demos: Sequence[np.ndarray], spike_window: int, spike_sigmas: float
) -> tuple[list[np.ndarray], int]:
    """Unwrapped, spike-free demonstrations on one 2 pi branch, and how many samples changed."""
    clean, n_out = [], 0
    for d in demos:
        u = unwrap_angles(d, columns=slice(3, 6))
        res = remove_spikes(u, window=spike_window, n_sigmas=spike_sigmas)
        clean.append(res.X)
        n_out += res.n_replaced
    # keep the unwrapped angles of all demonstrations on the same 2 pi branch as the first
    ref0 = clean[0][0, 3:6]
    for c in clean[1:]:
        c[:, 3:6] -= 2 * np.pi * np.round((c[0, 3:6] - ref0) / (2 * np.pi))
    return clean, n_out


def _noise_scale(seqs: np.ndarray) -> np.ndarray:
    """(d,) robust per-channel noise level: the MAD of second differences, as a white-noise sigma.

    Why not the channels' spread (``lab.learn.dtw.align_to_reference`` standardises by it): in a
    twist five channels are tremor and drift about a fixed pose, so standardised they weigh as
    much as the turning angle, and DTW matches their noise instead of the turn (on bottle_cap
    the aligned angles then scattered by 43 deg, more than the 29 deg of no alignment at all).
    Scaled by their noise, each channel counts by its signal-to-noise ratio.
    """
    d2 = np.diff(seqs, n=2, axis=1).reshape(-1, seqs.shape[2])
    sigma = np.median(np.abs(d2), axis=0) / (0.6745 * np.sqrt(6.0))
    return np.where(sigma > 1e-12, sigma, 1.0)


def _align(cut: Sequence[np.ndarray], window: int | None, n_iter: int) -> list[np.ndarray]:
    """DTW of each demonstration onto the mean sequence, iterated; channels scaled by their
    noise (:func:`_noise_scale`). Returns the aligned demonstrations, each (L, 6)."""
    S = np.stack(cut)
    mu, scale = S.reshape(-1, S.shape[2]).mean(axis=0), _noise_scale(S)
    ref = S.mean(axis=0)
    aligned = list(S)
    for _ in range(int(n_iter)):
        _, paths = dtw_batch((S - mu) / scale, (ref - mu) / scale, window)
        aligned = [_warp_onto(s, p, len(ref)) for s, p in zip(S, paths, strict=True)]
        ref = np.mean(aligned, axis=0)
    return aligned


def _fit_gmr(
    aligned: Sequence[np.ndarray],
    t: np.ndarray,
    k_max: int,
    gen: np.random.Generator,
    n_init: int,
) -> tuple[GaussianMixtureModel, dict[int, float], np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """GMM chosen by BIC on standardised (t, pose) data; GMR mean and covariance over ``t``.

    Returns the model, the BIC curve, mean (L, 6), cov (L, 6, 6) and the scaling (mu, sd).
    """
    data = np.concatenate([np.column_stack([t, a]) for a in aligned], axis=0)
    mu, sd = data.mean(axis=0), data.std(axis=0)
    sd = np.where(sd > 1e-12, sd, 1.0)
    Z = (data - mu) / sd
    model, curve = select_by_bic(Z, k_max=k_max, rng=gen, n_init=n_init)
    m_z, c_z = gmr(model, (t - mu[0]) / sd[0], in_idx=[0])
    mean = m_z * sd[1:] + mu[1:]
    cov = c_z * np.outer(sd[1:], sd[1:])[None]
    return model, curve, mean, cov, mu, sd


def _end_correction(aligned: Sequence[np.ndarray], avg: np.ndarray, mean: np.ndarray) -> np.ndarray:
    """(2, 6) start and end offsets of the demonstrations' average from the GMR curve."""
    end_correction = np.stack([avg[0] - mean[0], avg[-1] - mean[-1]])
    # Correct only a bias the demonstrations can tell from their own scatter (3 standard
    # errors of the mean): elsewhere the anchor would only add the mean's noise at the ends.
    ends = np.stack([np.stack([a[0], a[-1]]) for a in aligned])  # (N, 2, 6)
    stderr = ends.std(axis=0) / np.sqrt(len(aligned))
    return np.where(np.abs(end_correction) > 3.0 * stderr, end_correction, 0.0)


def _smoothness_stats(
    aligned: Sequence[np.ndarray], avg: np.ndarray, mean: np.ndarray
) -> dict[str, dict[str, np.ndarray]]:
    """Smoothness of the raw demonstrations (averaged), their mean and the GMR curve."""
    raw_stats = [smoothness(a) for a in aligned]
    s_mean, s_gmr = smoothness(avg), smoothness(mean)
    return {
        m: {
            "raw": np.mean([r[m] for r in raw_stats], axis=0),
            "mean": s_mean[m],
            "gmr": s_gmr[m],
        }
        for m in ("peak_to_peak", "variance", "jerk")
    }


def learn_twist(
    demos: Sequence[np.ndarray],
    dt: float = 0.1,
    length: int | None = None,
    k_max: int = 8,
    rng: np.random.Generator | int = 0,
    dtw_window: int | None = None,
    n_init: int = N_INIT,
    spike_window: int = 13,
    spike_sigmas: float = 2.5,
    dtw_iter: int = 2,
    anchor_ends: bool = True,
) -> TwistSkill:
    """Learn a twist from demonstrations.

    Parameters
    ----------
    demos : list of (n_i, 6) arrays x, y, z (m), alpha, beta, gamma (rad), sampled every dt.
    dt : sample period (s). length : common length L (default: the shortest demonstration).
    k_max : largest K of the BIC scan. rng : Generator or int seed. dtw_window : Sakoe-Chiba
    window (samples). n_init : GMM initialisations per K (the k-bins split, then k-means++
    seeds from ``rng``). anchor_ends : add, per channel, the straight ramp in t that makes the
    GMR curve start and end where the aligned demonstrations
    do on average, where that offset exceeds 3 standard errors of their mean. GMR's locally
    linear components carry their slope past the outermost component centres: on
    bolt_m30_nylon the plain GMR curve turns 305.9 deg for demonstrations that all turn
    300.0 deg. The ramp has a constant rate, so it leaves the rate-based smoothness figures
    (peak-to-peak, variance, jerk) unchanged; its size is kept in ``TwistSkill.end_correction``.
    """
    demos = [
        as_array(d, f"demos[{i}]", ("n", 6), min_rows=MIN_SAMPLES) for i, d in enumerate(demos)
    ]
    if len(demos) < 1:
        raise ValueError("learn_twist needs at least one demonstration")
    if not dt > 0:
        raise ValueError(f"dt must be > 0, got {dt}")
    gen = _rng(rng)
    L = min(d.shape[0] for d in demos) if length is None else int(length)
    if L < MIN_SAMPLES or min(d.shape[0] for d in demos) < L:
        raise ValueError(f"length must be in [{MIN_SAMPLES}, shortest demo], got {length}")
    clean, n_out = _clean_demos(demos, spike_window, spike_sigmas)
    cut = [equidistant_delete(c, L) for c in clean]
    aligned = _align(cut, dtw_window, dtw_iter)
    t = np.arange(L) * dt
    model, curve, mean, cov, mu, sd = _fit_gmr(aligned, t, k_max, gen, n_init)
    avg = np.mean(aligned, axis=0)
    end_correction = _end_correction(aligned, avg, mean)
    if anchor_ends:
        s = (t / t[-1])[:, None]
        mean = mean + (1.0 - s) * end_correction[0] + s * end_correction[1]
    stats = _smoothness_stats(aligned, avg, mean)
    gmm_d = model.to_dict()
    gmm_d["scale_mean"] = mu.tolist()
    gmm_d["scale_std"] = sd.tolist()
    return TwistSkill(
        t=t,
        mean=mean,
        cov=cov,
        n_components=model.n_components,
        bic=curve,
        outliers_removed=n_out,
        aligned=aligned,
        stats=stats,
        gmm=gmm_d,
        end_correction=end_correction if anchor_ends else np.zeros_like(end_correction),
    )
