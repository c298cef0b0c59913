"""Shared set-up of the execution tests: ideal twists and a short straight approach.

The twist plans here are ideal rotations about the object axis (``ideal_twist``), so these
tests do not depend on the learner; the approach is a short straight drop onto the pre-grasp.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pybullet as pb
import pytest
from scipy.spatial.transform import Rotation

from lab import catalog
from lab.check.twist import check_twist
from lab.execution import Execution, ExecutionPlan, execute, ideal_twist
from lab.paths import SCENARIO_DIR
from lab.scenario import Scenario, load_scenario
from lab.sim.ik import IKSolver
from lab.sim.world import build_world

#: Pad friction (robot URDF) for the Coulomb check.
PAD_FRICTION = 1.2


@pytest.fixture(scope="module")
def ik() -> Iterator[IKSolver]:
    solver = IKSolver()
    yield solver
    solver.close()


def scenario(name: str, **updates: dict[str, float]) -> Scenario:
    """A shipped scenario with some blocks' keys replaced (``grasp={"force_n": 20.0}``)."""
    sc = load_scenario(SCENARIO_DIR / f"{name}.yaml")
    changes = {k: getattr(sc, k).model_copy(update=v) for k, v in updates.items()}
    return sc.model_copy(update=changes)


def short_approach(sc: Scenario, ik: IKSolver, drop_m: float = 0.1) -> tuple[np.ndarray, ...]:
    """A 1 s min-jerk straight drop onto the pre-grasp (joint path by IK, warm starts)."""
    T_pre = sc.T_base_pregrasp()
    start = T_pre[:3, 3] + np.array([0.0, 0.0, drop_m])
    u = np.linspace(0.0, 1.0, 30)
    s = 10 * u**3 - 15 * u**4 + 6 * u**5
    P = start + np.outer(s, T_pre[:3, 3] - start)
    Q = np.tile(Rotation.from_matrix(T_pre[:3, :3]).as_quat(), (u.size, 1))
    q0 = ik.solve(P[0], Q[0]).q
    q = np.array([r.q for r in ik.solve_path(P, Q, q0)])
    return u, q


def run(
    sc: Scenario,
    ik: IKSolver,
    turn_deg: float | None = None,
    duration_s: float = 1.5,
    obstacles: bool = False,
    allow_regrasp: bool = True,
    checked: bool = False,
) -> Execution:
    """Execute an ideal twist after the short approach in a fresh world; ``checked``: the
    twist is checked here (as the pipeline's check stage would) instead of by ``execute``."""
    t, q = short_approach(sc, ik)
    tt, TT = ideal_twist(sc, turn_deg=turn_deg, duration_s=duration_s)
    twist = None
    if checked:
        twist = check_twist(sc, ik, tt, TT, q[-1], allow_regrasp=allow_regrasp)
    client = pb.connect(pb.DIRECT)
    try:
        with build_world(sc, client, with_obstacles=obstacles) as world:
            plan = ExecutionPlan(t, q, tt, TT, allow_regrasp=allow_regrasp, twist=twist)
            ex = execute(sc, world, plan, ik=ik)
            # No weld: nothing but contacts may join gripper and object.
            assert pb.getNumConstraints(physicsClientId=client) == 0
            return ex
    finally:
        pb.disconnect(client)


def coulomb_torque(sc: Scenario) -> float:
    """2·μ·F·r for a round part between two pads (μ = product of the two frictions)."""
    mu = PAD_FRICTION * catalog.MATERIALS[sc.object.material].friction
    return 2.0 * mu * sc.grasp.force_n * catalog.CAP_DIAMETER_M / 2.0
