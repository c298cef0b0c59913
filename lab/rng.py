"""The random generators of one run, all from ``numpy.random.default_rng(scenario.seed)``.

Why spawned up front in a fixed order: a stage that is skipped, or demonstrations loaded from
files instead of drawn, must never shift another stage's random stream. ``check`` and
``execute`` draw nothing today; their children are reserved so that a future draw there does
not move the others. ``lab demos`` uses :func:`demo_rng`, so ``lab run --demos DIR`` on its
files reproduces the scripted run exactly.
"""

from __future__ import annotations

import numpy as np

from lab.scenario import Scenario

#: Order in which the run's child generators are spawned (fixed; never reorder or insert).
RNG_ORDER = ("demonstrate", "learn", "check", "execute")


def run_rngs(scenario: Scenario) -> dict[str, np.random.Generator]:
    """One child generator per stage of ``RNG_ORDER``, seeded by the scenario's seed."""
    children = np.random.default_rng(scenario.seed).spawn(len(RNG_ORDER))
    return dict(zip(RNG_ORDER, children, strict=True))


def demo_rng(scenario: Scenario) -> np.random.Generator:
    """The demonstrator's generator of a run (what ``lab demos`` draws its files from)."""
    return run_rngs(scenario)["demonstrate"]
