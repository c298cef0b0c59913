"""Shared fixtures of the check tests: one PyBullet IK service per session (it is slow to build)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from lab.paths import SCENARIO_DIR
from lab.scenario import load_scenario
from lab.sim.ik import IKSolver


@pytest.fixture(scope="session")
def ik() -> Iterator[IKSolver]:
    with IKSolver() as solver:
        yield solver


@pytest.fixture(scope="session")
def faucet():
    return load_scenario(SCENARIO_DIR / "faucet_obstacle.yaml")
