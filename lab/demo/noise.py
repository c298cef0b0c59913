"""Small composable pieces of human-like variation, each drawing only from the Generator passed in.

Every function is pure: same Generator state and arguments give the same arrays, and the draws
happen in a fixed order, so a demonstration is reproducible from the scenario's seed. Times are
in s, lengths in m. The demonstrator composes them (``lab.demo.demonstrator``):

- :func:`progress_profile`: an uneven speed profile with hesitations, integrated into the
  progress ``s(t)`` from 0 to 1 along the route (not just a rescaled time);
- :func:`route_deviation`: a smooth offset of the route, zero at both ends;
- :func:`band_limited_tremor`: hand tremor, Gaussian noise restricted to a frequency band;
- :func:`slow_drift`: a slow offset growing from zero over the demonstration;
- :func:`sensor_glitches`: single- or two-sample spikes for the *recorded* pose only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Hesitations sit in this part of a demonstration (fractions of its duration).
HESITATION_SPAN = (0.2, 0.8)
#: A hesitation slows the hand to between 0 and 15 % of its speed ...
HESITATION_DEPTH = (0.85, 1.0)
#: ... for this long (s, the flat bottom of the dip).
HESITATION_WIDTH_S = (0.3, 0.6)
#: A hand slows into and out of a hesitation over this long (s, raised-cosine ramps).
HESITATION_RAMP_S = 0.7
#: The random part of the speed profile varies on this time scale (s): hand speed changes
#: over a second or two, not within a sample.
SPEED_MODE_PERIOD_S = (1.0, 4.0)
#: The speed factor never drops below this fraction outside hesitations (no reversing).
SPEED_FACTOR_MIN = 0.25


@dataclass(frozen=True)
class Progress:
    """Progress along the route and how it was shaped.

    Attributes
    ----------
    s : (n,) progress 0..1, non-decreasing, s[0] = 0, s[-1] = 1.
    speed : (n,) ds/dt (1/s).
    hesitation_times_s : centres of the hesitations (s).
    """

    s: np.ndarray
    speed: np.ndarray
    hesitation_times_s: tuple[float, ...]


def smooth_unit_noise(
    rng: np.random.Generator, t: np.ndarray, period_s: tuple[float, float], modes: int = 4
) -> np.ndarray:
    """(n,) smooth zero-mean random function with unit RMS over ``t``: a few random sinusoids.

    Used for speed variation; periods are drawn in ``period_s`` so the variation is smooth.
    """
    periods = rng.uniform(period_s[0], period_s[1], size=modes)
    phases = rng.uniform(0.0, 2.0 * np.pi, size=modes)
    weights = rng.normal(size=modes)
    g = np.sin(2.0 * np.pi * t[:, None] / periods[None, :] + phases[None, :]) @ weights
    g = g - g.mean()
    rms = float(np.sqrt(np.mean(g**2)))
    return g / rms if rms > 0 else g


def base_speed(tau: np.ndarray, kind: str) -> np.ndarray:
    """Nominal speed shape over normalised time ``tau`` in [0, 1] (zero at both ends).

    ``"bell"``: minimum-jerk reaching (approach). ``"plateau"``: steady turning with smooth
    0.15-long ramps at both ends (twist).
    """
    if kind == "bell":
        return 30.0 * tau**2 * (1.0 - tau) ** 2
    if kind == "plateau":
        ramp = 0.15
        up = np.clip(tau / ramp, 0.0, 1.0)
        down = np.clip((1.0 - tau) / ramp, 0.0, 1.0)
        return np.minimum(0.5 - 0.5 * np.cos(np.pi * up), 0.5 - 0.5 * np.cos(np.pi * down))
    raise ValueError(f"unknown speed profile kind {kind!r}; expected 'bell' or 'plateau'")


def hesitation_dip(t: np.ndarray, centre: float, width: float, ramp: float) -> np.ndarray:
    """(n,) 0..1 dip: 1 for ``width`` s around ``centre``, raised-cosine ramps of ``ramp`` s."""
    u = np.abs(t - centre) - 0.5 * width
    return np.where(u <= 0, 1.0, np.where(u < ramp, 0.5 + 0.5 * np.cos(np.pi * u / ramp), 0.0))


def progress_profile(
    rng: np.random.Generator,
    t: np.ndarray,
    kind: str,
    variation: float,
    hesitations: tuple[int, int],
) -> Progress:
    """Uneven progress ``s(t)``: base shape x (1 + variation·g(t)) x hesitation dips.

    ``variation`` is the relative RMS of the speed about its base shape outside hesitations
    (the scenario's ``speed_variation``); the number of hesitations is drawn in ``hesitations``.
    ``t`` is a fine time grid (n,) s from 0 to the demonstration's duration.
    """
    T = float(t[-1])
    tau = t / T
    factor = 1.0 + variation * smooth_unit_noise(rng, t, SPEED_MODE_PERIOD_S)
    factor = np.maximum(factor, SPEED_FACTOR_MIN)
    count = int(rng.integers(hesitations[0], hesitations[1] + 1))
    centres: list[float] = []
    if count:
        lo, hi = HESITATION_SPAN[0] * T, HESITATION_SPAN[1] * T
        slot = (hi - lo) / count
        for i in range(count):
            # Each hesitation in its own slot (middle 60 %), so two never merge into one.
            c = lo + slot * (i + rng.uniform(0.2, 0.8))
            depth = rng.uniform(*HESITATION_DEPTH)
            width = rng.uniform(*HESITATION_WIDTH_S)
            dip = hesitation_dip(t, c, width, HESITATION_RAMP_S)
            factor = factor * (1.0 - depth * dip)
            centres.append(float(c))
    speed = base_speed(tau, kind) * factor
    # Trapezoidal integral, normalised so that s runs exactly from 0 to 1.
    s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))])
    total = s[-1]
    return Progress(s=s / total, speed=speed / total, hesitation_times_s=tuple(centres))


def route_deviation(
    rng: np.random.Generator, s: np.ndarray, max_m: float, modes: int = 3
) -> np.ndarray:
    """(n, 3) m smooth offset of the route over progress ``s``, zero at s = 0 and s = 1.

    A sum of sine modes ``sin(k π s)`` with decaying random weights, scaled so its largest
    norm is drawn in [0.5, 1] x ``max_m``.
    """
    k = np.arange(1, modes + 1)
    weights = rng.normal(size=(modes, 3)) / k[:, None]
    scale = rng.uniform(0.5, 1.0) * max_m
    d = np.sin(np.pi * s[:, None] * k[None, :]) @ weights
    peak = float(np.max(np.linalg.norm(d, axis=1)))
    return d * (scale / peak) if peak > 0 else d


def band_limited_tremor(
    rng: np.random.Generator,
    n: int,
    dt: float,
    band_hz: tuple[float, float],
    amplitude: float,
    channels: int = 3,
) -> np.ndarray:
    """(n, channels) Gaussian noise with its spectrum limited to ``band_hz`` (physiological
    tremor, 6-12 Hz by default).

    ``amplitude`` is per channel and defined as sqrt(2)·RMS (the amplitude of a sine with the
    same power), so a band-pass of the signal recovers it. ``dt`` s is the grid step; it must
    resolve the band (dt < 1 / (2 band_hz[1])).
    """
    if dt * 2.0 * band_hz[1] >= 1.0:
        raise ValueError(
            f"tremor band up to {band_hz[1]} Hz needs a time step < {0.5 / band_hz[1]} s"
        )
    white = rng.normal(size=(n, channels))
    spec = np.fft.rfft(white, axis=0)
    f = np.fft.rfftfreq(n, dt)
    spec[(f < band_hz[0]) | (f > band_hz[1])] = 0.0
    x = np.fft.irfft(spec, n=n, axis=0)
    rms = np.sqrt(np.mean(x**2, axis=0))
    rms[rms == 0] = 1.0
    return x * (amplitude / np.sqrt(2.0) / rms)


def slow_drift(rng: np.random.Generator, tau: np.ndarray, max_m: float) -> np.ndarray:
    """(n, 3) m slow drift over normalised time ``tau`` in [0, 1]: zero at the start, growing
    smoothly (a random mix of linear and quadratic) to a random direction and a size drawn in
    [0, ``max_m``] at the end."""
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    size = rng.uniform(0.0, max_m)
    a = rng.uniform(0.0, 1.0)
    shape = a * tau + (1.0 - a) * tau**2
    return shape[:, None] * (size * direction)[None, :]


def sensor_glitches(
    rng: np.random.Generator,
    n: int,
    count: tuple[int, int],
    size_m: tuple[float, float],
    edge: int = 2,
) -> tuple[np.ndarray, tuple[int, ...]]:
    """Spikes for the recorded positions: (n, 3) m offsets and the affected sample indices.

    The number of glitches is drawn in ``count``; each hits one sample or two consecutive
    samples (same offset: a stuck reading) by a size drawn in ``size_m`` in a random direction.
    Glitches keep ``edge`` samples away from both ends and from each other (each gets its own
    slot), so they stay isolated singular points as in the paper's raw data.
    """
    offsets = np.zeros((n, 3))
    k = int(rng.integers(count[0], count[1] + 1))
    if k == 0:
        return offsets, ()
    lo, hi = edge, n - edge - 2  # a 2-sample glitch starting at hi still ends before the edge
    slot = (hi - lo) / k
    if slot < 2 * edge + 2:
        raise ValueError(f"{k} glitches do not fit isolated into {n} samples")
    hit: list[int] = []
    for i in range(k):
        start = int(lo + slot * i + edge + rng.integers(0, max(1, int(slot) - 2 * edge - 1)))
        width = int(rng.integers(1, 3))
        v = rng.normal(size=3)
        v *= rng.uniform(size_m[0], size_m[1]) / np.linalg.norm(v)
        for j in range(start, start + width):
            offsets[j] = v
            hit.append(j)
    return offsets, tuple(hit)
