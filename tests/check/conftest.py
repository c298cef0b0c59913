"""Shared fixtures of the check tests: one PyBullet IK service per session (it is slow to build)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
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


@dataclass(frozen=True)
class StandIn:
    """A duck-typed stand-in for lab.learn.approach.Candidate (only what the checker reads)."""

    method: str
    t: np.ndarray
    Y: np.ndarray
    error_m: float = 0.0
    max_error_m: float = 0.0
    end_error_pct: float = 0.0


def straight(p0: np.ndarray, p1: np.ndarray, duration: float, n: int = 400) -> tuple:
    """A minimum-jerk straight line from p0 to p1: t (n,) s, Y (n, 3) m."""
    t = np.linspace(0.0, duration, n)
    s = t / duration
    mj = 10 * s**3 - 15 * s**4 + 6 * s**5
    return t, p0 + mj[:, None] * (p1 - p0)
