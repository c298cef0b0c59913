"""The arm's target while a gripped part turns: stiff along the screw motion, soft across it.

While the pads hold the part, the thread's joints hold it on its axis: two translations and
two tilts across the axis are fixed by the thread, only the turn about the axis and the
advance along it are free. The planned joints put the TCP on the planned axis; the real arm,
pads and part settle a fraction of a millimetre and some hundredths of a degree from it, and
a stiff position motor that pulls the arm back across the axis pushes against the thread's
joints through the pads: nothing moves and the torque grows with the gain. A torque-sensing
arm screws in impedance mode for this reason: stiff about and along the axis, soft across it.

PyBullet's position motors have per-joint gains only, so the Cartesian stiffness is given
through the target: the joint error (plan - measured) is split by the TCP Jacobian into its
motion along the screw (advance, turn about the axis), which the motors correct at their
gain, and across it, of which the target forgives all but ``across_gain / gain``.
"""

from __future__ import annotations

import numpy as np

#: Damping of the least-squares solve of A1..A6: far below the Jacobian's singular values on a
#: reachable posture (~0.1), so it only keeps a near-singular posture finite.
JACOBIAN_DAMPING = 1e-6


def across_axis_projection(jacobian: np.ndarray, R_base_object: np.ndarray) -> np.ndarray:
    """The (7, 7) matrix that takes a joint error (7,) rad to its part across the object axis.

    ``jacobian (6, 7)``: the TCP's linear and angular Jacobian in the base frame at the
    measured joints; ``R_base_object (3, 3)``: the object frame (its +z the axis). Moving a
    target by ``P @ error`` moves the TCP across the axis and tilts it, to first order, and
    nothing else; A7's row and column are 0 (A7 turns the part and keeps its own error). While
    the part turns, A1..A6 move by the advance only (µm) and the TCP lies on A7's axis, so the
    matrix holds for many steps.
    """
    R = np.asarray(R_base_object, dtype=float)
    J = np.asarray(jacobian, dtype=float)[:, :6]
    J_obj = np.vstack([R.T @ J[:3], R.T @ J[3:]])  # TCP twist in object axes
    across = np.diag([1.0, 1.0, 0.0, 1.0, 1.0, 0.0])  # not along the axis, not about it
    JtJ = J_obj.T @ J_obj + JACOBIAN_DAMPING**2 * np.eye(6)
    out = np.zeros((7, 7))
    out[:6, :6] = np.linalg.solve(JtJ, J_obj.T @ across @ J_obj)
    return out
