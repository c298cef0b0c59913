"""Discrete dynamic movement primitive (paper Eq. 5, Pastor 2009 form; Ijspeert form option).

Notation (docs/method.md)::

    tau x' = -alpha_x x,                  x(0) = 1
    tau z' = K (g - y) - D z - K (g - y0) x + K f(x) + phi(y, z)     (pastor, paper Eq. 5)
    tau z' = K (g - y) - D z + K (g - y0) f(x) + phi(y, z)           (ijspeert)
    tau y' = z,                           D = 2 sqrt(K)
    f(x) = x sum_i psi_i(x) w_i / sum_i psi_i(x),   psi_i = exp(-h_i (x - c_i)^2)

Centres ``c_i = exp(-alpha_x i / (N - 1))`` (equally spaced in time), widths
``h_i = -ln(overlap) / (c_{i+1} - c_i)^2`` (movement_primitives' rule). Weights by locally
weighted regression (paper Eq. 4) ``w_i = s^T G_i f / s^T G_i s`` with ``s_t = x_t``, or by
least squares. The Ijspeert form divides by ``g - y0`` when fitting; a dimension with
``g = y0`` then cannot learn a shape (its weights are set to zero: the known failure mode).

Integration: an exponential integrator. The linear spring-damper part is integrated exactly
(matrix exponential, precomputed once), the phase-dependent input at each step's midpoint
(second order) and the coupling term held over the step from the state at its start (first
order). Without a coupling term the result is dt-independent to ~1e-7 of the motion.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm
from scipy.signal import lfilter

from lab.learn.arrays import as_array, as_times
from lab.learn.potentials import Coupling

__all__ = ["DMP", "DMPRollout"]

SCHEMA = "screwlab.dmp/1"


@dataclass(frozen=True, eq=False)
class DMPRollout:
    """Result of :meth:`DMP.rollout`.

    t : (n,) s. Y : (n, d) m. V : (n, d) m/s (dy/dt). A : (n, d) m/s^2.
    min_C : smallest isopotential value of the coupling's volume shapes seen along the
    rollout (<= 0 means collision); nan when the coupling has no volume shape.
    """

    t: np.ndarray
    Y: np.ndarray
    V: np.ndarray
    A: np.ndarray
    min_C: float


class DMP:
    """Discrete DMP for any number of dimensions (paper Eq. 5).

    Parameters
    ----------
    n_basis : number N of Gaussian basis functions.
    K : spring stiffness (paper Table/Eq. 5 uses 1050); ``D = 2 sqrt(K)`` unless given.
    alpha_x : canonical decay; default ``ln 100`` (x(tau) = 0.01).
    form : ``"pastor"`` (paper Eq. 5) or ``"ijspeert"``.
    weights : ``"lwr"`` (paper Eq. 4) or ``"ls"`` (least squares).
    overlap : basis overlap at neighbouring centres, in (0, 1).
    D : damping; default critical ``2 sqrt(K)``.
    anchor_start : set the first weight so that ``f(1)`` equals the target at t = 0 (no
        acceleration jump at the start from the fit's bias).
    """

    BAND = 17

    def __init__(
        self,
        n_basis: int = 50,
        K: float = 1050.0,
        alpha_x: float = math.log(100.0),
        form: str = "pastor",
        weights: str = "lwr",
        overlap: float = 0.1,
        D: float | None = None,
        anchor_start: bool = True,
    ) -> None:
        if int(n_basis) != n_basis or n_basis < 2:
            raise ValueError(f"DMP.n_basis must be an integer >= 2, got {n_basis}")
        if not (K > 0 and math.isfinite(K)):
            raise ValueError(f"DMP.K must be > 0, got {K}")
        if not (alpha_x > 0 and math.isfinite(alpha_x)):
            raise ValueError(f"DMP.alpha_x must be > 0, got {alpha_x}")
        if form not in ("pastor", "ijspeert"):
            raise ValueError(f"DMP.form must be 'pastor' or 'ijspeert', got {form!r}")
        if weights not in ("lwr", "ls"):
            raise ValueError(f"DMP.weights must be 'lwr' or 'ls', got {weights!r}")
        if not 0.0 < overlap < 1.0:
            raise ValueError(f"DMP.overlap must be in (0, 1), got {overlap}")
        self.n_basis = int(n_basis)
        self.K = float(K)
        self.D = 2.0 * math.sqrt(self.K) if D is None else float(D)
        if not self.D > 0:
            raise ValueError(f"DMP.D must be > 0, got {D}")
        self.alpha_x = float(alpha_x)
        self.form = form
        self.weights = weights
        self.overlap = float(overlap)
        self.anchor_start = bool(anchor_start)
        i = np.arange(self.n_basis)
        self.centers = np.exp(-self.alpha_x * i / (self.n_basis - 1))
        h = -math.log(self.overlap) / np.diff(self.centers) ** 2
        self.widths = np.append(h, h[-1])

    # ----------------------------------------------------------------- basis
    def _features(self, x: np.ndarray) -> np.ndarray:
        """Normalised, phase-gated features ``x psi_i(x)/sum psi``, (n,) -> (n, N)."""
        psi = np.exp(-self.widths * (x[:, None] - self.centers) ** 2)
        return x[:, None] * psi / np.maximum(psi.sum(axis=1, keepdims=True), 1e-300)

    def forcing(self, x: np.ndarray) -> np.ndarray:
        """Forcing term ``f(x)``, (n,) -> (n, d) (before the K or K (g - y0) factor).

        Only the ``BAND`` basis functions nearest to each x are evaluated (the others are
        below 2**-80 of the nearest with the default overlap), which makes this 3x faster.
        """
        x = np.asarray(x, float)
        N, band = self.n_basis, self.BAND
        if band >= N:
            return self._features(x) @ self.w_.T
        j = np.searchsorted(-self.centers, -x)  # centres decrease
        start = np.clip(j - band // 2, 0, N - band)
        idx = start[:, None] + np.arange(band)
        psi = np.exp(-self.widths[idx] * (x[:, None] - self.centers[idx]) ** 2)
        num = np.einsum("nb,dnb->nd", psi, self.w_[:, idx])
        return x[:, None] * num / np.maximum(psi.sum(axis=1), 1e-300)[:, None]

    # ------------------------------------------------------------------- fit
    def fit(self, t: np.ndarray, Y: np.ndarray) -> DMP:
        """Learn weights from one demonstration.

        Parameters
        ----------
        t : (n,) s, strictly increasing. Y : (n, d) m (or any unit).
        """
        Y = as_array(Y, "DMP.fit Y", ("n", "d"), column_if_1d=True)
        t = as_times(t, "DMP.fit t", Y.shape[0])
        tau = float(t[-1] - t[0])
        y0, g = Y[0].copy(), Y[-1].copy()
        Yd = np.gradient(Y, t, axis=0)
        Ydd = np.gradient(Yd, t, axis=0)
        x = np.exp(-self.alpha_x * (t - t[0]) / tau)
        K, D = self.K, self.D
        # tau z' = tau^2 y'', z = tau y'
        rhs = tau**2 * Ydd - K * (g - Y) + D * tau * Yd
        if self.form == "pastor":
            F = (rhs + K * (g - y0) * x[:, None]) / K
        else:
            scale = K * (g - y0)
            ok = np.abs(g - y0) > 1e-12
            F = np.where(ok, rhs / np.where(ok, scale, 1.0), 0.0)
        if self.weights == "lwr":
            psi = np.exp(-self.widths * (x[:, None] - self.centers) ** 2)  # (n, N)
            num = (psi * x[:, None]).T @ F  # (N, d)
            den = (psi * (x**2)[:, None]).sum(axis=0)  # (N,)
            W = (num / np.maximum(den, 1e-300)[:, None]).T
        else:
            Phi = self._features(x)
            W = np.linalg.lstsq(Phi, F, rcond=None)[0].T
        if self.anchor_start:
            # make f(1) equal the target at t = 0 by adjusting the first weight only: the
            # rollout then starts with the demonstration's acceleration instead of the local
            # fit's bias (which LWR's near piecewise-constant fit leaves at the steep start)
            psi1 = np.exp(-self.widths * (1.0 - self.centers) ** 2)
            W[:, 0] = (F[0] * psi1.sum() - W[:, 1:] @ psi1[1:]) / psi1[0]
        if self.form == "ijspeert":
            W[~(np.abs(g - y0) > 1e-12)] = 0.0
        self.w_ = W  # (d, N)
        self._cache: dict = {}
        self.tau_ = tau
        self.y0_ = y0
        self.goal_ = g
        return self

    @property
    def n_dims(self) -> int:
        """Number of dimensions d of the fitted DMP."""
        return int(self.w_.shape[0])

    # -------------------------------------------------------------- rollout
    def settle_time(self, tau: float | None = None, x_end: float = 1e-8) -> float:
        """Time (s) after which the phase is below ``x_end`` (the system has settled)."""
        tau = self.tau_ if tau is None else float(tau)
        return tau * math.log(1.0 / x_end) / self.alpha_x

    def _propagator(self, tau: float, dt: float) -> tuple[float, ...]:
        """Exact ZOH step of ``d/dt [y, z] = ([0 1; -K -D][y z] + [0, b]) / tau``."""
        M = np.zeros((3, 3))
        M[0, 1] = 1.0 / tau
        M[1, 0] = -self.K / tau
        M[1, 1] = -self.D / tau
        M[1, 2] = 1.0 / tau
        E = expm(M * dt)
        # plain floats: numpy scalars would make every operation of the hot loop 2x slower
        return tuple(float(E[i, j]) for i, j in ((0, 0), (0, 1), (1, 0), (1, 1), (0, 2), (1, 2)))

    def rollout(
        self,
        y0: np.ndarray | None = None,
        goal: np.ndarray | None = None,
        tau: float | None = None,
        dt: float = 0.001,
        coupling: Coupling | None = None,
        t_end: float | None = None,
    ) -> DMPRollout:
        """Integrate the DMP from rest at ``y0`` towards ``goal``.

        Parameters
        ----------
        y0, goal : (d,) start and goal; default the demonstration's.
        tau : temporal scaling (s); default the demonstration's duration.
        dt : fixed step (s).
        coupling : a coupling term (d = 2 or 3), added unscaled (paper Eq. 5).
        t_end : duration (s); default ``tau``. Use :meth:`settle_time` to settle.
        """
        y0, g, tau, t_end = self._rollout_args(y0, goal, tau, dt, coupling, t_end)
        d = self.n_dims
        n = round(t_end / dt) + 1
        t = np.arange(n) * dt
        K, D = self.K, self.D
        xh, fh, prop = self._phase_grid(tau, dt, n)
        # phase-dependent input b(t) = K g - K (g - y0) x + K f(x)   (pastor)
        #                           = K g + K (g - y0) f(x)          (ijspeert)
        if self.form == "pastor":
            Bh = K * g - K * (g - y0) * xh[:, None] + K * fh
        else:
            Bh = K * g + K * (g - y0) * fh
        B_mid, B_at = Bh[1::2], Bh[::2]
        if coupling is None:
            Y, Z = _linear_response(y0, B_mid, prop)
            Phi, min_C = np.zeros((n, d)), math.nan
        else:
            Y, Z, Phi, min_C = self._coupled(coupling, y0, B_mid, prop)
        V = Z / tau
        A = (B_at - K * Y - D * Z + Phi) / tau**2
        return DMPRollout(t=t, Y=Y, V=V, A=A, min_C=float(min_C))

    def _rollout_args(
        self,
        y0: np.ndarray | None,
        goal: np.ndarray | None,
        tau: float | None,
        dt: float,
        coupling: Coupling | None,
        t_end: float | None,
    ) -> tuple[np.ndarray, np.ndarray, float, float]:
        """:meth:`rollout`'s arguments checked, defaults filled: ``(y0, goal, tau, t_end)``."""
        if not hasattr(self, "w_"):
            raise ValueError("DMP.rollout called before fit()/from_dict()")
        d = self.n_dims
        y0 = self.y0_ if y0 is None else as_array(np.reshape(y0, -1), "DMP.rollout y0", (d,))
        g = self.goal_ if goal is None else as_array(np.reshape(goal, -1), "DMP.rollout goal", (d,))
        tau = self.tau_ if tau is None else float(tau)
        if not (tau > 0 and math.isfinite(tau)):
            raise ValueError(f"tau must be > 0, got {tau}")
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt must be > 0, got {dt}")
        t_end = tau if t_end is None else float(t_end)
        if not t_end > 0:
            raise ValueError(f"t_end must be > 0, got {t_end}")
        if coupling is not None and (coupling.dim != d or d not in (2, 3)):
            raise ValueError(
                f"coupling of dimension {coupling.dim} does not fit a {d}-D DMP "
                "(fields need d = 2 or 3)"
            )
        return y0, g, tau, t_end

    def _phase_grid(
        self, tau: float, dt: float, n: int
    ) -> tuple[np.ndarray, np.ndarray, tuple[float, ...]]:
        """Phase and forcing on the half-step grid and the step's propagator: independent of
        y0 and goal, so cached per ``(tau, dt, n)`` (candidates share them)."""
        key = (tau, float(dt), n)
        cached = self._cache.get(key)
        if cached is None:
            th = np.arange(2 * n - 1) * (0.5 * dt)
            xh = np.exp(-self.alpha_x * th / tau)
            cached = (xh, self.forcing(xh), self._propagator(tau, dt))
            if len(self._cache) > 8:
                self._cache.clear()
            self._cache[key] = cached
        return cached

    def _coupled(
        self, coupling: Coupling, y0: np.ndarray, B_mid: np.ndarray, prop: tuple[float, ...]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """Integrate with the coupling term: ``(Y, Z, Phi, min_C)`` (``min_C`` NaN without
        obstacle shapes)."""
        d = self.n_dims
        fr = coupling.frame()
        if fr is None:
            Y, Z, Phi, min_C = _loop_coupled(coupling.kernel(), y0, B_mid, prop, d)
        else:
            # integrate in the field's frame y = R y_l + c (exact: the DMP is isotropic)
            R, c = fr[0][:d, :d], fr[1][:d]
            Yl, Zl, Phil, min_C = _loop_coupled(
                coupling.kernel(local=True), (y0 - c) @ R, (B_mid - self.K * c) @ R, prop, d
            )
            Y, Z, Phi = Yl @ R.T + c, Zl @ R.T, Phil @ R.T
        if not coupling.shapes():
            min_C = math.nan
        return Y, Z, Phi, min_C

    # ---------------------------------------------------------- persistence
    def to_dict(self) -> dict:
        """JSON-able, versioned description that rebuilds the fitted DMP."""
        if not hasattr(self, "w_"):
            raise ValueError("DMP.to_dict called before fit()")
        return {
            "schema": SCHEMA,
            "n_basis": self.n_basis,
            "K": self.K,
            "D": self.D,
            "alpha_x": self.alpha_x,
            "form": self.form,
            "weights": self.weights,
            "overlap": self.overlap,
            "anchor_start": self.anchor_start,
            "w": self.w_.tolist(),
            "tau": self.tau_,
            "y0": self.y0_.tolist(),
            "goal": self.goal_.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict) -> DMP:
        """Rebuild a DMP written by :meth:`to_dict`."""
        if data.get("schema") != SCHEMA:
            raise ValueError(
                f"DMP.from_dict: schema must be {SCHEMA!r}, got {data.get('schema')!r}"
            )
        try:
            dmp = cls(
                n_basis=data["n_basis"],
                K=data["K"],
                alpha_x=data["alpha_x"],
                form=data["form"],
                weights=data["weights"],
                overlap=data["overlap"],
                D=data["D"],
                anchor_start=data.get("anchor_start", True),
            )
            w = np.asarray(data["w"], dtype=float)
            if w.ndim != 2 or w.shape[1] != dmp.n_basis:
                raise ValueError(f"DMP.from_dict: w must be (d, {dmp.n_basis}), got {w.shape}")
            dmp.w_ = w
            dmp._cache = {}
            dmp.tau_ = float(data["tau"])
            dmp.y0_ = np.asarray(data["y0"], dtype=float)
            dmp.goal_ = np.asarray(data["goal"], dtype=float)
        except KeyError as e:
            raise ValueError(f"DMP.from_dict: missing field {e.args[0]!r}") from e
        return dmp


def _linear_response(
    y0: np.ndarray, B_mid: np.ndarray, prop: tuple[float, ...]
) -> tuple[np.ndarray, np.ndarray]:
    """Exact recursion ``s_{k+1} = P s_k + q b_k`` from rest at y0, as an IIR filter.

    Same numbers as the per-step loop (to rounding), vectorised with scipy.signal.lfilter:
    ``y = [q0 z^-1 + (p01 q1 - p11 q0) z^-2] / (1 - tr z^-1 + det z^-2) b`` plus the free
    response from ``(y0, 0)``.
    """
    p00, p01, p10, p11, q0, q1 = prop
    tr, det = p00 + p11, p00 * p11 - p01 * p10
    den = [1.0, -tr, det]
    n = B_mid.shape[0] + 1
    b = np.zeros((n, B_mid.shape[1]))
    b[1:] = B_mid  # b[k] drives the state at sample k (one-step delay included below)
    y = lfilter([q0, p01 * q1 - p11 * q0], den, b, axis=0)
    z = lfilter([q1, p10 * q0 - p00 * q1], den, b, axis=0)
    imp = np.zeros(n)
    imp[0] = 1.0
    fy = lfilter([1.0, p00 - tr], den, imp)  # free response y_k / y0: 1, p00, ...
    fz = lfilter([0.0, p10], den, imp)  # z_k / y0: 0, p10, ...
    return y + fy[:, None] * y0, z + fz[:, None] * y0


def _loop_coupled(
    k: Callable,
    y0: np.ndarray,
    B_mid: np.ndarray,
    prop: tuple[float, ...],
    d: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Hot loop with a coupling term, plain floats (d = 2 or 3, padded to 3)."""
    p00, p01, p10, p11, q0, q1 = prop
    n = B_mid.shape[0] + 1
    Bp = np.zeros((n, 3))  # one extra row: the state after the last step is recorded too
    Bp[:-1, :d] = B_mid
    ya, yb, yc = [*y0.tolist(), 0.0][:3]
    za = zb = zc = 0.0
    rows: list[float] = []
    app = rows.extend
    cmin = math.inf
    for b0, b1, b2 in Bp.tolist():
        a0, a1, a2, c = k(ya, yb, yc, za, zb, zc)
        if c < cmin:
            cmin = c
        app((ya, yb, yc, za, zb, zc, a0, a1, a2))
        u0 = b0 + a0
        u1 = b1 + a1
        u2 = b2 + a2
        ya, za = p00 * ya + p01 * za + q0 * u0, p10 * ya + p11 * za + q1 * u0
        yb, zb = p00 * yb + p01 * zb + q0 * u1, p10 * yb + p11 * zb + q1 * u1
        yc, zc = p00 * yc + p01 * zc + q0 * u2, p10 * yc + p11 * zc + q1 * u2
    arr = np.array(rows).reshape(n, 9)
    return arr[:, :d], arr[:, 3 : 3 + d], arr[:, 6 : 6 + d], cmin
