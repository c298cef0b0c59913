"""screwlab: learn screwing skills from noisy demonstrations and verify them in PyBullet physics.

Conventions (the one page): SI units inside (m, rad, s, N, Nm); YAML and report keys carry
their unit when it is not SI (``_mm``, ``_deg``). The robot base frame is the world frame, z up.
Quaternions are ``xyzw`` (PyBullet and SciPy order) everywhere. Poses as 4x4 matrices are named
``T_<frame>_<child>`` (``T_base_tcp``: the TCP in the base frame).
"""

__version__ = "0.1.0"
