"""Quaternion DMP for the tool orientation (Ude 2014 style, Pastor-type goal term).

Notation (quaternions ``xyzw``, rotation vectors in the base frame)::

    e(q)  = 2 log(g * q^-1)                 rotation vector from q to the goal g (rad)
    tau eta' = K e(q) - D eta - K e(q0) x + K f(x)       (paper Eq. 5 applied to orientation)
    tau q'   = 1/2 eta * q                  (eta = tau * omega, omega in rad/s)

The forcing term uses the same basis, phase and LWR weights as :class:`lab.learn.dmp.DMP`.
Integration: semi-implicit Euler on eta, exact quaternion exponential on q, so q stays a unit
quaternion by construction.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from lab.learn.arrays import as_array, as_times
from lab.learn.dmp import DMP

__all__ = ["QuaternionDMP"]

SCHEMA = "screwlab.quaternion_dmp/1"


def _unit_quats(Q: np.ndarray, name: str) -> np.ndarray:
    Q = as_array(Q, name, ("n", 4))
    nrm = np.linalg.norm(Q, axis=1)
    if np.any(nrm < 1e-9):
        raise ValueError(f"{name} contains a zero quaternion")
    Q = Q / nrm[:, None]
    for i in range(1, len(Q)):  # sign-align consecutive samples
        if Q[i] @ Q[i - 1] < 0:
            Q[i] = -Q[i]
    return Q


def _qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def _qexp(r0, r1, r2):
    """Unit quaternion of the rotation vector r (rad)."""
    th = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    s = 0.5 if th < 1e-12 else math.sin(0.5 * th) / th
    return (r0 * s, r1 * s, r2 * s, math.cos(0.5 * th))


def _qlog2(q):
    """Rotation vector 2 log(q) of a unit quaternion, shortest way (rad)."""
    x, y, z, w = q
    if w < 0:
        x, y, z, w = -x, -y, -z, -w
    vn = math.sqrt(x * x + y * y + z * z)
    if vn < 1e-12:
        return (2.0 * x, 2.0 * y, 2.0 * z)
    s = 2.0 * math.atan2(vn, w) / vn
    return (x * s, y * s, z * s)


def _conj(q):
    return (-q[0], -q[1], -q[2], q[3])


class QuaternionDMP:
    """Orientation DMP.

    Parameters
    ----------
    n_basis, K, alpha_x, overlap : as :class:`lab.learn.dmp.DMP`.
    """

    def __init__(
        self,
        n_basis: int = 50,
        K: float = 1050.0,
        alpha_x: float = math.log(100.0),
        overlap: float = 0.1,
    ) -> None:
        self._basis = DMP(n_basis=n_basis, K=K, alpha_x=alpha_x, overlap=overlap)
        self.n_basis, self.K, self.D = self._basis.n_basis, self._basis.K, self._basis.D
        self.alpha_x, self.overlap = self._basis.alpha_x, self._basis.overlap

    def fit(self, t: np.ndarray, Q_xyzw: np.ndarray) -> QuaternionDMP:
        """Learn from one demonstration. t : (n,) s increasing; Q_xyzw : (n, 4)."""
        Q = _unit_quats(Q_xyzw, "QuaternionDMP.fit Q_xyzw")
        t = as_times(t, "QuaternionDMP.fit t", Q.shape[0])
        R = Rotation.from_quat(Q)
        n = len(t)
        # angular velocity (base frame) by central differences of the rotation
        omega = np.zeros((n, 3))
        omega[1:-1] = (R[2:] * R[:-2].inv()).as_rotvec() / (t[2:] - t[:-2])[:, None]
        omega[0] = (R[1] * R[0].inv()).as_rotvec() / (t[1] - t[0])
        omega[-1] = (R[-1] * R[-2].inv()).as_rotvec() / (t[-1] - t[-2])
        domega = np.gradient(omega, t, axis=0)
        tau = float(t[-1] - t[0])
        x = np.exp(-self.alpha_x * (t - t[0]) / tau)
        g = R[-1]
        e = (g * R.inv()).as_rotvec()
        e0 = e[0]
        K, D = self.K, self.D
        F = (tau**2 * domega - K * e + D * tau * omega + K * e0 * x[:, None]) / K
        b = self._basis
        psi = np.exp(-b.widths * (x[:, None] - b.centers) ** 2)
        num = (psi * x[:, None]).T @ F
        den = (psi * (x**2)[:, None]).sum(axis=0)
        b.w_ = (num / np.maximum(den, 1e-300)[:, None]).T
        b._cache = {}
        self.w_ = b.w_
        self.tau_ = tau
        self.q0_ = Q[0].copy()
        self.goal_ = Q[-1].copy()
        return self

    def rollout(
        self,
        q0: np.ndarray | None = None,
        goal: np.ndarray | None = None,
        tau: float | None = None,
        dt: float = 0.001,
        t_end: float | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Integrate from rest at ``q0`` to ``goal`` (xyzw). Returns t (n,) s, Q (n, 4) xyzw."""
        if not hasattr(self, "w_"):
            raise ValueError("QuaternionDMP.rollout called before fit()")
        q0 = self.q0_ if q0 is None else _unit_quats(np.reshape(q0, (1, 4)), "q0")[0]
        g = self.goal_ if goal is None else _unit_quats(np.reshape(goal, (1, 4)), "goal")[0]
        tau = self.tau_ if tau is None else float(tau)
        if not (tau > 0 and dt > 0):
            raise ValueError(f"tau and dt must be > 0, got {tau}, {dt}")
        t_end = tau if t_end is None else float(t_end)
        n = round(t_end / dt) + 1
        t = np.arange(n) * dt
        x = np.exp(-self.alpha_x * t / tau)
        Fk = (self.K * self._basis.forcing(x)).tolist()
        xs = x.tolist()
        gq = tuple(g.tolist())
        q = tuple(q0.tolist())
        e0 = _qlog2(_qmul(gq, _conj(q)))
        K, D = self.K, self.D
        ka, kb = dt / tau, dt / tau
        h0 = h1 = h2 = 0.0
        out = [q]
        for k in range(n - 1):
            e = _qlog2(_qmul(gq, _conj(q)))
            xk, f = xs[k], Fk[k]
            h0 += ka * (K * (e[0] - e0[0] * xk) - D * h0 + f[0])
            h1 += ka * (K * (e[1] - e0[1] * xk) - D * h1 + f[1])
            h2 += ka * (K * (e[2] - e0[2] * xk) - D * h2 + f[2])
            q = _qmul(_qexp(kb * h0, kb * h1, kb * h2), q)
            out.append(q)
        Q = np.asarray(out)
        return t, Q / np.linalg.norm(Q, axis=1, keepdims=True)

    def settle_time(self, tau: float | None = None, x_end: float = 1e-8) -> float:
        """Time (s) after which the phase is below ``x_end``."""
        tau = self.tau_ if tau is None else float(tau)
        return tau * math.log(1.0 / x_end) / self.alpha_x

    def to_dict(self) -> dict:
        """JSON-able, versioned."""
        return {
            "schema": SCHEMA,
            "n_basis": self.n_basis,
            "K": self.K,
            "alpha_x": self.alpha_x,
            "overlap": self.overlap,
            "w": self.w_.tolist(),
            "tau": self.tau_,
            "q0": self.q0_.tolist(),
            "goal": self.goal_.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict) -> QuaternionDMP:
        """Rebuild from :meth:`to_dict`."""
        if data.get("schema") != SCHEMA:
            raise ValueError(f"QuaternionDMP.from_dict: schema must be {SCHEMA!r}")
        m = cls(data["n_basis"], data["K"], data["alpha_x"], data["overlap"])
        m._basis.w_ = np.asarray(data["w"], float)
        m._basis._cache = {}
        m.w_ = m._basis.w_
        m.tau_ = float(data["tau"])
        m.q0_ = np.asarray(data["q0"], float)
        m.goal_ = np.asarray(data["goal"], float)
        return m
