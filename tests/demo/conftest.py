"""Shared fixtures: scenarios and their scripted demonstrations, made once per session."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from lab.demo.data import DemoSet
from lab.demo.demonstrator import demonstrate
from lab.paths import SCENARIO_DIR
from lab.scenario import Scenario, load_scenario


def _variant(sc: Scenario, **demonstrator: object) -> Scenario:
    return sc.model_copy(update={"demonstrator": sc.demonstrator.model_copy(update=demonstrator)})


@pytest.fixture(scope="session")
def variant() -> Callable[..., Scenario]:
    """``variant(sc, **settings)``: the scenario with some demonstrator settings replaced."""
    return _variant


@pytest.fixture(scope="session")
def scenario() -> Callable[[str], Scenario]:
    return lambda name: load_scenario(SCENARIO_DIR / f"{name}.yaml")


@pytest.fixture(scope="session")
def default_demos(scenario: Callable[[str], Scenario]) -> Callable[[str], DemoSet]:
    """Demonstrations of a scenario with its own seed (cached: each costs about a second)."""
    cache: dict[str, DemoSet] = {}

    def get(name: str) -> DemoSet:
        if name not in cache:
            sc = scenario(name)
            cache[name] = demonstrate(sc, np.random.default_rng(sc.seed))
        return cache[name]

    return get
