"""Approach candidates: the DMP generalised to a new goal with no field and each of the five
potential fields (paper section 2.2, Fig. 3; docs/method.md §Candidate error and selection)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from lab.learn.dmp import DMP
from lab.learn.potentials import FIELD_METHODS, METHODS, Superquadric, make_field

__all__ = ["Candidate", "DetourVariants", "end_error_pct", "plan_candidates", "side_copies"]

#: The detour variants of a field, in the order tried: the primary candidate sees the planning
#: obstacles alone; each variant adds beside every planning obstacle a copy of it, displaced
#: sideways by its largest horizontal semi-axis, on the side the detour must NOT take (``left``:
#: the copy is on the right of the start-to-goal line, so the field steers left).
DETOUR_SIDES: tuple[str, ...] = ("left", "right")
#: The methods that get detour variants: the volume fields, which see the obstacle's volume.
#: The point fields fail differently: with Table 2's gains per boundary point they barely bend
#: the path, so no side choice makes them clear the arm (no point-field variant was feasible on
#: the bench/obstacles.py failures where they were tried), and a 52-point rollout costs ~1 s.
DETOUR_METHODS: tuple[str, ...] = ("volume_static", "volume_dynamic")
#: After its detours, a volume field is tried with its strength scaled by these: a field can
#: push the route out of the arm's reach, or not far enough from the obstacle, at the gain
#: the scenario states (seen: an M30 behind the lamp at one seed, whose dynamic field left the
#: reach at lam 10 and 5, and passed at 2.5 and at 20).
GAIN_SCALES: tuple[float, ...] = (0.25, 2.0)
#: The parameter that is each volume field's strength (the one a gain variant scales).
STRENGTH: dict[str, str] = {"volume_static": "A", "volume_dynamic": "lam"}
#: The gain variants by name, and every variant the checker may ask for, in the order tried.
GAIN_VARIANTS: dict[str, float] = {f"gains x{k:g}": k for k in GAIN_SCALES}
VARIANTS: tuple[str, ...] = (*DETOUR_SIDES, *GAIN_VARIANTS)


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
    #: What planned it (reported per candidate): the gains and the planning obstacles used.
    planner: dict = field(default_factory=dict)
    #: The candidate's detour variants, rolled out on demand (``None``: it has none).
    variants: DetourVariants | None = None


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


def side_copies(
    obstacles: Sequence[Superquadric], y0: np.ndarray, goal: np.ndarray, side: str
) -> list[Superquadric]:
    """The planning obstacles and, beside each, a copy displaced horizontally across the
    start-to-goal line by its largest horizontal semi-axis, on the side opposite ``side``.

    Why: a field meets an obstacle square across its route at a saddle, and which way it goes
    round (if at all: a DMP can stall in front of it) follows from small asymmetries, not from
    where there is room for the arm. A copy on one side makes that side's obstacle wider, so
    the field goes round the other; the real obstacle is still in the set, so the variant is
    never less conservative. A copy that would hold the start or the goal is left out.
    """
    s = np.asarray(y0, dtype=float)
    g = np.asarray(goal, dtype=float)
    d = g - s
    if len(d) != 3:
        return list(obstacles)
    e = np.cross([0.0, 0.0, 1.0], d)  # horizontal, left of the route seen from above
    if float(np.linalg.norm(e)) < 1e-9:
        return list(obstacles)
    e = e / np.linalg.norm(e) * (-1.0 if side == "left" else 1.0)
    out = list(obstacles)
    for ob in obstacles:
        horizontal = np.abs(ob.rotation[:2, :]) @ ob.semi_axes  # extent along base x and y
        copy = Superquadric(
            center=ob.center + float(horizontal.max()) * e,
            semi_axes=ob.semi_axes,
            exponents=ob.exponents,
            rotation=ob.rotation,
        )
        if min(float(copy.C(s)), float(copy.C(g))) > 0.0:
            out.append(copy)
    return out


@dataclass(frozen=True, eq=False)
class DetourVariants:
    """The variants of one volume field (``VARIANTS``: its detours, then its strength scaled),
    rolled out when asked for: most candidates are feasible as planned, and a rollout costs
    about 0.15 s."""

    dmp: DMP
    method: str
    y0: np.ndarray
    goal: np.ndarray
    obstacles: tuple[Superquadric, ...]
    params: Mapping[str, float]
    dt: float
    tau: float
    reference: np.ndarray  # the ``none`` rollout up to tau, for the error

    def rollout(self, side: str) -> Candidate | None:
        """The variant ``side`` (one of ``VARIANTS``): a detour that goes round that side, or
        None when no virtual copy fits beside the obstacles (it would be the primary candidate
        again); or the field with its strength scaled (``gains x<k>``)."""
        params = dict(self.params)
        if side in DETOUR_SIDES:
            shapes = side_copies(self.obstacles, self.y0, self.goal, side)
            if len(shapes) == len(self.obstacles):
                return None
            planner = {
                "detour": side,
                "variant": side,
                "virtual_copies": len(shapes) - len(self.obstacles),
            }
        else:
            shapes = self.obstacles
            scale = GAIN_VARIANTS[side]
            params[STRENGTH[self.method]] = float(params[STRENGTH[self.method]]) * scale
            planner = {"variant": side, "gain_scale": scale}
        return _rollout(
            self.dmp,
            self.method,
            shapes,
            params,
            self.y0,
            self.goal,
            self.dt,
            self.tau,
            self.reference,
            planner,
            self.obstacles,
        )


def _rollout(
    dmp: DMP,
    method: str,
    shapes: Sequence[Superquadric],
    params: Mapping[str, float] | None,
    y0: np.ndarray,
    goal: np.ndarray,
    dt: float,
    tau: float,
    reference: np.ndarray | None,
    planner: dict,
    obstacles: Sequence[Superquadric],
) -> Candidate:
    """One method's rollout around ``shapes``; ``min_C`` is taken on the ``obstacles``."""
    field_ = make_field(method, shapes, params)
    r = dmp.rollout(y0=y0, goal=goal, tau=tau, dt=dt, coupling=field_, t_end=dmp.settle_time(tau))
    mask = r.t <= tau + 1e-12
    ref = r.Y[mask] if reference is None else reference
    dist = np.linalg.norm(r.Y[mask] - ref, axis=1)
    min_C = min((float(np.min(ob.C(r.Y))) for ob in obstacles), default=math.inf)
    return Candidate(
        method=method,
        t=r.t,
        Y=r.Y,
        V=r.V,
        error_m=float(dist.mean()),
        max_error_m=float(dist.max()),
        end_error_pct=end_error_pct(goal, r.Y[-1], y0),
        min_C=min_C,
        collided=bool(min_C <= 0.0),
        planner={"gains": dict(params or {}), "detour": None, **planner},
    )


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
    dict method -> Candidate, in ``METHODS`` order; each field candidate around obstacles
    carries its :class:`DetourVariants` (``variants``), for the checker to try when it is
    infeasible.
    """
    if set(params) != set(FIELD_METHODS):
        raise ValueError(
            f"params must give the field methods {FIELD_METHODS}, got {sorted(params)}"
        )
    tau = dmp.tau_ if tau is None else float(tau)
    obstacles = tuple(obstacles)
    g = np.asarray(goal, dtype=float)
    s = np.asarray(y0, dtype=float)
    out: dict[str, Candidate] = {}
    ref = None
    for method in METHODS:
        c = _rollout(dmp, method, obstacles, params.get(method), s, g, dt, tau, ref, {}, obstacles)
        if ref is None:
            ref = c.Y[c.t <= tau + 1e-12]
        if method in DETOUR_METHODS and obstacles:
            v = DetourVariants(dmp, method, s, g, obstacles, params[method], dt, tau, ref)
            c = dataclasses.replace(c, variants=v)
        out[method] = c
    return out
