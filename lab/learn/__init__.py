"""The learner: DMP + potential fields for the approach, spikes -> DTW -> GMM(BIC) -> GMR for
the twist. numpy and scipy (dtaidistance for the DTW paths); no simulator, no viewer.

Notation (docs/method.md; paper Li et al. 2024, Eqs. 4-12):

- ``t`` time (s), ``x`` DMP phase (``tau x' = -alpha_x x``), ``tau`` temporal scaling (s);
- ``y`` position (m, base frame), ``z = tau dy/dt`` the DMP velocity state, ``v = z`` in the
  coupling terms ``phi(y, v)`` (m/s^2, added unscaled to ``tau z'``, paper Eq. 5);
- ``y0`` start, ``g`` goal, ``K`` stiffness, ``D = 2 sqrt(K)`` damping, ``w`` (d, N) weights;
- ``C(y)`` superquadric isopotential: ``C <= 0`` is a collision;
- twist poses ``(x, y, z, alpha, beta, gamma)``: m and rad (unwrapped);
- quaternions are ``xyzw`` (SciPy/PyBullet order); 4x4 poses ``T_<frame>_<child>``.
"""

from lab.learn.approach import Candidate, end_error_pct, plan_candidates
from lab.learn.cartesian_dmp import QuaternionDMP
from lab.learn.dmp import DMP, DMPRollout
from lab.learn.dtw import align_to_reference, dtw_path
from lab.learn.gmm import GaussianMixtureModel, select_by_bic
from lab.learn.potentials import (
    METHODS,
    FieldSum,
    PointDynamic,
    PointStatic,
    Steering,
    Superquadric,
    VolumeDynamic,
    VolumeStatic,
    make_field,
)
from lab.learn.preprocess import SpikeResult, equidistant_delete, remove_spikes, unwrap_angles
from lab.learn.regression import gmr
from lab.learn.transfer import matrices_to_poses, poses_to_matrices, transfer_rigid
from lab.learn.twist import TwistSkill, learn_twist

__all__ = [
    "DMP",
    "METHODS",
    "Candidate",
    "DMPRollout",
    "FieldSum",
    "GaussianMixtureModel",
    "PointDynamic",
    "PointStatic",
    "QuaternionDMP",
    "SpikeResult",
    "Steering",
    "Superquadric",
    "TwistSkill",
    "VolumeDynamic",
    "VolumeStatic",
    "align_to_reference",
    "dtw_path",
    "end_error_pct",
    "equidistant_delete",
    "gmr",
    "learn_twist",
    "make_field",
    "matrices_to_poses",
    "plan_candidates",
    "poses_to_matrices",
    "remove_spikes",
    "select_by_bic",
    "transfer_rigid",
    "unwrap_angles",
]
