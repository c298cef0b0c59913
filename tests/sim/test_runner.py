"""The per-step runner: bounded clearance queries, finger reads, the robot's start state."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest
from scipy.spatial.transform import Rotation

from lab.paths import SCENARIO_DIR
from lab.scenario import load_scenario
from lab.sim.ik import IKSolver
from lab.sim.runner import CLEARANCE_RANGE_M, Runner, place_robot
from lab.sim.world import build_world


def test_bounded_clearance_query_equals_the_unbounded_one() -> None:
    sc = load_scenario(SCENARIO_DIR / "faucet_obstacle.yaml")
    T_pre = sc.T_base_pregrasp()
    P = T_pre[:3, 3] + np.outer(np.linspace(0.3, 0.0, 10), [0.0, 0.0, 1.0])
    Q = np.tile(Rotation.from_matrix(T_pre[:3, :3]).as_quat(), (10, 1))
    client = pb.connect(pb.DIRECT)
    try:
        with IKSolver() as ik, build_world(sc, client) as world:
            q = [r.q for r in ik.solve_path(P, Q, ik.solve(P[0], Q[0]).q)]
            run = Runner(world)
            (lamp,) = world.obstacles.values()
            for qi in q:
                world.robot.set_arm(qi)
                pb.performCollisionDetection(physicsClientId=client)
                pts = pb.getClosestPoints(
                    world.robot.body, lamp, CLEARANCE_RANGE_M, physicsClientId=client
                )
                expected = min((p[8] for p in pts), default=CLEARANCE_RANGE_M)
                assert run._clearance_to(lamp) == expected
    finally:
        pb.disconnect(client)


def test_place_robot_sets_arm_and_fingers_at_rest_and_begin_sets_iterations() -> None:
    sc = load_scenario(SCENARIO_DIR / "bolt_m30_nylon.yaml")
    client = pb.connect(pb.DIRECT)
    try:
        with build_world(sc, client) as world:
            q = np.linspace(-0.3, 0.3, 7)
            place_robot(world, q, 0.02)
            np.testing.assert_allclose(world.robot.arm_q(), q, atol=1e-12)
            run = Runner(world)
            assert run.finger_speeds() == [0.0, 0.0]
            states = pb.getJointStates(
                world.robot.body, world.robot.fingers, physicsClientId=client
            )
            assert [s[0] for s in states] == pytest.approx([0.02, 0.02])
            run.begin("close", 200)
            run.step()
            run.begin("twist")
            run.finish()
            assert world.solver_iterations == 200
            assert run.solver_iterations == {"close": 200}
            assert run.phase_steps == {"close": 1, "twist": 0}
    finally:
        pb.disconnect(client)
