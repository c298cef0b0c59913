"""Approach candidates: the DMP generalised to a new goal with no field and each of the five
potential fields (paper section 2.2, Fig. 3; docs/method.md §Candidate error and selection)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from lab.learn.dmp import DMP
from lab.learn.potentials import FIELD_METHODS, METHODS, Superquadric, make_field

__all__ = ["Candidate", "end_error_pct", "plan_candidates"]


@dataclass(frozen=True, eq=False)
class Candidate:
    """One planned approach.

    method : one of ``METHODS``. t : (n,) s. Y : (n, 3) m, base frame. V : (n, 3) m/s.
    error_m / max_error_m : mean / max distance to the ``"none"`` rollout over the common
    normalised time grid ``t / tau in [0, 1]`` (the settling tail is excluded so that it does
    not dilute the mean). end_error_pct : paper Eq. 11 at the settled end. min_C : smallest
    isopotential value of any obstacle along the path (``inf`` without obstacles).
    collided : ``min_C <= 0``.
    """

    method: str
    t: np.ndarray
    Y: np.ndarray
    V: np.ndarray
    error_m: float
    max_error_m: float
    end_error_pct: float
    min_C: float
    collided: bool


def end_error_pct(goal: np.ndarray, y_end: np.ndarray, y0: np.ndarray) -> float:
    """Paper Eq. 11: ``|g - y_end| / |g - y0| * 100`` (%).

    With ``g = y0`` the ratio is undefined: 0.0 if ``y_end = g`` (to 1e-12 m), else inf.
    """
    g, ye, s = (np.asarray(a, dtype=float).reshape(-1) for a in (goal, y_end, y0))
    if not (g.shape == ye.shape == s.shape):
        raise ValueError(f"goal, y_end, y0 must share one shape, got {g.shape}, {ye.shape}")
    num, den = float(np.linalg.norm(g - ye)), float(np.linalg.norm(g - s))
    if den < 1e-12:
        return 0.0 if num < 1e-12 else math.inf
    return 100.0 * num / den


def plan_candidates(
    dmp: DMP,
    y0: np.ndarray,
    goal: np.ndarray,
    obstacles: Sequence[Superquadric],
    params: Mapping[str, Mapping[str, float]],
    dt: float,
    tau: float | None = None,
) -> dict[str, Candidate]:
    """Roll out the DMP from ``y0`` to ``goal`` with each method until settled.

    Parameters
    ----------
    dmp : fitted position DMP (d = 2 or 3).
    y0, goal : (d,) m. obstacles : superquadrics (their fields sum).
    params : the hyperparameters of every field method, e.g. ``{"point_static": {"p0": 0.1,
        "eta": 1.0}, ...}`` (``lab.scenario.Potentials.as_dicts()`` gives the paper's Table 2).
    dt : integration step (s). tau : temporal scaling (s), default the demonstration's.

    Returns
    -------
    dict method -> Candidate, in ``METHODS`` order.
    """
    if set(params) != set(FIELD_METHODS):
        raise ValueError(
            f"params must give the field methods {FIELD_METHODS}, got {sorted(params)}"
        )
    tau = dmp.tau_ if tau is None else float(tau)
    t_end = dmp.settle_time(tau)
    obstacles = list(obstacles)
    g = np.asarray(goal, dtype=float)
    s = np.asarray(y0, dtype=float)
    out: dict[str, Candidate] = {}
    ref = None
    for method in METHODS:
        field = make_field(method, obstacles, params.get(method))
        r = dmp.rollout(y0=s, goal=g, tau=tau, dt=dt, coupling=field, t_end=t_end)
        if ref is None:
            ref = r
            mask = r.t <= tau + 1e-12
        dist = np.linalg.norm(r.Y[mask] - ref.Y[mask], axis=1)
        min_C = min((float(np.min(ob.C(r.Y))) for ob in obstacles), default=math.inf)
        out[method] = Candidate(
            method=method,
            t=r.t,
            Y=r.Y,
            V=r.V,
            error_m=float(dist.mean()),
            max_error_m=float(dist.max()),
            end_error_pct=end_error_pct(g, r.Y[-1], s),
            min_C=min_C,
            collided=bool(min_C <= 0.0),
        )
    return out
