"""What the learner needs of its input, in a module without imports.

Why a module of its own: the demonstration file loader refuses files the learner could not
use with these same numbers, and importing ``lab.learn`` (its package imports every stage,
SciPy's signal and stats modules among them) costs about a second of CPU, which a refusal of
a bad file should not.
"""

#: Fewest samples per twist demonstration, and shortest common length L, the twist learner
#: takes (``lab.learn.twist.learn_twist``): its spike test fits local polynomials of degree
#: ``window - 5`` and does nothing below 7 samples, so shorter data would pass uncleaned.
MIN_DEMO_SAMPLES = 8

#: The approach methods in the paper's order: the plain DMP (``none``) and the five potential
#: fields. ``lab.learn.potentials.METHODS`` is this tuple; the scenario schema's
#: ``expect.selected_method`` takes its values from here without importing the learner.
METHODS: tuple[str, ...] = (
    "none",
    "point_static",
    "point_dynamic",
    "steering",
    "volume_static",
    "volume_dynamic",
)
