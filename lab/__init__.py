"""screwlab: learn screwing skills from noisy demonstrations and verify them in PyBullet physics.

Conventions (the one page): SI units inside (m, rad, s, N, Nm); YAML and report keys carry
their unit when it is not SI (``_mm``, ``_deg``). The robot base frame is the world frame, z up.
Quaternions are ``xyzw`` (PyBullet and SciPy order) everywhere. Poses as 4x4 matrices are named
``T_<frame>_<child>`` (``T_base_tcp``: the TCP in the base frame).
"""

__version__ = "0.1.0"

import os as _os

# One BLAS/OpenMP thread unless the caller chose otherwise: a reduction split over another
# number of threads rounds differently, and contact physics amplifies the last bits into
# visible figures, so `lab run X` and `lab run X --jobs 2` would give different reports. Set
# before numpy is first imported (the lab's modules import it after this package).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")
