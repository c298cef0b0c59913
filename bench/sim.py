"""Physics speed of a scenario world: steps/s at 50 and 200 solver iterations, printed as JSON.

Three loads, each at both iteration counts: ``bare`` (``pb.stepSimulation`` alone, robot idle),
``world_step`` (``World.step``, i.e. plus the thread coupling update), and ``gripping`` (arm at
the grasp pose, pads closed on the part with the scenario's force, the part turned by an
external torque above its friction, so contacts and the thread are all active).

    .venv/bin/python bench/sim.py [scenario.yaml] [--steps N]
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pybullet as pb
from scipy.spatial.transform import Rotation

from lab.paths import SCENARIO_DIR
from lab.scenario import Scenario, load_scenario
from lab.sim.ik import IKSolver
from lab.sim.world import World, build_world


def _rate(fn: Callable[[], object], steps: int) -> float:
    fn()  # warm up caches / contact manifolds
    t0 = time.perf_counter()
    for _ in range(steps):
        fn()
    return steps / (time.perf_counter() - t0)


def _grip(w: World, sc: Scenario, ik: IKSolver) -> None:
    T = sc.T_base_grasp()
    res = ik.solve(T[:3, 3], Rotation.from_matrix(T[:3, :3]).as_quat())
    w.robot.set_arm(res.q)
    for j, qi, tau in zip(w.robot.arm, res.q, w.robot.max_torque, strict=True):
        pb.setJointMotorControl2(
            w.robot.body,
            j,
            pb.POSITION_CONTROL,
            targetPosition=float(qi),
            force=float(tau),
            physicsClientId=w.client,
        )
    for j in w.robot.fingers:
        pb.setJointMotorControl2(
            w.robot.body,
            j,
            pb.VELOCITY_CONTROL,
            targetVelocity=-0.05,
            force=sc.grasp.force_n,
            physicsClientId=w.client,
        )
    w.step(240)  # close onto the part


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", type=Path, default=SCENARIO_DIR / "bolt_m30_nylon.yaml")
    ap.add_argument("--steps", type=int, default=2000)
    args = ap.parse_args()
    sc = load_scenario(args.scenario)
    out: dict[str, object] = {
        "benchmark": "sim.steps_per_s",
        "scenario": sc.name,
        "steps": args.steps,
        "python": platform.python_version(),
        "pybullet": pb.getAPIVersion(),
        "results": {},
    }
    results: dict[str, dict[str, float]] = {}
    with IKSolver() as ik:
        for it in (50, 200):
            row: dict[str, float] = {}
            c = pb.connect(pb.DIRECT)
            w = build_world(sc, c, solver_iterations=it)
            row["bare"] = _rate(lambda c=c: pb.stepSimulation(physicsClientId=c), args.steps)
            row["world_step"] = _rate(w.step, args.steps)
            _grip(w, sc, ik)
            z = sc.T_base_object()[:3, 2]
            tau = (2.0 * w.object.friction_torque_nm * sc.turn_sign * z).tolist()

            def twist(w: World = w, tau: list[float] = tau) -> None:
                pb.applyExternalTorque(
                    w.object.body, w.part_link, tau, pb.WORLD_FRAME, physicsClientId=w.client
                )
                w.step()

            row["gripping"] = _rate(twist, args.steps)
            row["gripping_turned_deg"] = math.degrees(w.object_angle())
            row["coupling_error_um"] = abs(w.thread_coupling_error()) * 1e6
            w.remove()
            pb.disconnect(c)
            results[f"iterations_{it}"] = {k: float(np.round(v, 3)) for k, v in row.items()}
    out["results"] = results
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
