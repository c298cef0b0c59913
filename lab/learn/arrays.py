"""The learner's input checks, done once at its boundary.

Why one validator: every public learner entry point takes arrays from outside (demonstrations,
goals, obstacles, query points). Each converts them here to float arrays of a known shape and
refuses a wrong shape or a NaN/inf with one message naming the argument, the expected shape and
the shape it got; the numerical code behind the boundary then trusts its inputs.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["as_array", "as_times"]


def _spec(shape: Sequence[int | str]) -> str:
    return "(" + ", ".join(str(s) for s in shape) + (",)" if len(shape) == 1 else ")")


def as_array(
    value: object,
    name: str,
    shape: Sequence[int | str | tuple[int, ...]],
    *,
    column_if_1d: bool = False,
    min_rows: int = 0,
) -> np.ndarray:
    """``value`` as a finite float array of ``shape``.

    ``shape`` gives each axis as a size (int), a choice of sizes (tuple, e.g. ``(2, 3)``) or any
    size (a name such as ``"n"``). ``column_if_1d`` reads a 1-D input as one column of an
    (n, d) spec; ``min_rows`` is the least length of the first axis.
    """
    a = np.asarray(value, dtype=float)
    if column_if_1d and a.ndim == 1 and len(shape) == 2:
        a = a[:, None]
    fits = a.ndim == len(shape) and all(
        isinstance(s, str)
        or (isinstance(s, tuple) and size in s)
        or (isinstance(s, int) and size == s)
        for size, s in zip(a.shape, shape, strict=False)
    )
    spec = _spec(["|".join(map(str, s)) if isinstance(s, tuple) else s for s in shape])
    if not fits or (a.ndim and a.shape[0] < min_rows):
        rows = f" with at least {min_rows} rows" if min_rows else ""
        raise ValueError(f"{name} must be a finite {spec} array{rows}, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite {spec} array, got a NaN or infinite value")
    return a


def as_times(value: object, name: str, n: int, min_len: int = 3) -> np.ndarray:
    """Sample times ``(n,)`` s, strictly increasing, ``n >= min_len``."""
    t = np.asarray(value, dtype=float)
    if t.ndim != 1 or t.shape[0] != n or n < min_len:
        raise ValueError(f"{name} must be ({n},) with n >= {min_len}, got shape {t.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)):
        raise ValueError(f"{name} must be finite and strictly increasing")
    return t
