"""The run's generators: one child per stage, in a fixed order, from the scenario's seed."""

from __future__ import annotations

import numpy as np

from lab.paths import SCENARIO_DIR
from lab.rng import RNG_ORDER, demo_rng, run_rngs
from lab.scenario import load_scenario

BOLT = SCENARIO_DIR / "bolt_m30_nylon.yaml"


def test_demo_rng_is_the_demonstrators_child() -> None:
    sc = load_scenario(BOLT)
    children = np.random.default_rng(sc.seed).spawn(len(RNG_ORDER))
    a = demo_rng(sc).random(5)
    np.testing.assert_array_equal(a, children[RNG_ORDER.index("demonstrate")].random(5))


def test_each_stage_has_its_own_stream_and_the_seed_moves_them() -> None:
    sc = load_scenario(BOLT)
    draws = {k: g.random(5) for k, g in run_rngs(sc).items()}
    assert list(draws) == list(RNG_ORDER)
    assert not np.allclose(draws["demonstrate"], draws["learn"])
    other = run_rngs(sc.model_copy(update={"seed": sc.seed + 1}))["learn"].random(5)
    assert not np.allclose(other, draws["learn"])
    np.testing.assert_array_equal(run_rngs(sc)["learn"].random(5), draws["learn"])
