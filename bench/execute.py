"""Executor benchmark: wall time per phase, real-time factor, and our per-step overhead.

For one scenario, runs the executor with an ideal twist and a smooth approach (a straight line
lifted over any obstacle, joint path by IK), and next to every phase a bare ``stepSimulation``
loop of the same world, from the phase's start state, at the same solver settings, in the same
run: ``bare_held`` (stepSimulation only, arm held still: contacts settle and the solver exits
early, a lower bound) and ``replay`` (the phase's recorded motor commands replayed through
World.step: the same motion without our control and measurement code). Overhead vs replay =
(phase wall - replay wall) / replay wall; ``overhead_in_loop`` = time outside World.step /
time inside it, in the run itself. Prints JSON.

    .venv/bin/python bench/execute.py [--scenario bolt_m30_nylon] [--twist-s 4.0]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np
import pybullet as pb
from scipy.spatial.transform import Rotation
from threadpoolctl import threadpool_limits

from lab.execution import ExecutionPlan, execute, ideal_twist
from lab.paths import SCENARIO_DIR
from lab.scenario import Scenario, load_scenario
from lab.sim.ik import IKSolver
from lab.sim.world import build_world
from lab.verdict import judge


def approach_path(sc: Scenario, ik: IKSolver, n: int = 80) -> tuple[np.ndarray, np.ndarray]:
    """Start -> pre-grasp, min-jerk timed over 4 s, lifted 0.15 m mid-way if obstacles exist."""
    T0, T1 = sc.T_base_start(), sc.T_base_pregrasp()
    u = np.linspace(0.0, 1.0, n)
    s = 10 * u**3 - 15 * u**4 + 6 * u**5
    P = T0[:3, 3] + np.outer(s, T1[:3, 3] - T0[:3, 3])
    if sc.obstacles:
        P[:, 2] += 0.15 * np.sin(np.pi * s)
    r0, r1 = Rotation.from_matrix(T0[:3, :3]), Rotation.from_matrix(T1[:3, :3])
    rel = (r1 * r0.inv()).as_rotvec()
    Q = np.array([(Rotation.from_rotvec(rel * x) * r0).as_quat() for x in s])
    q0 = ik.solve(P[0], Q[0]).q
    return 4.0 * u, np.array([r.q for r in ik.solve_path(P, Q, q0)])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="bolt_m30_nylon")
    ap.add_argument("--twist-s", type=float, default=4.0, help="duration of the ideal twist")
    args = ap.parse_args(argv)
    sc = load_scenario(SCENARIO_DIR / f"{args.scenario}.yaml")
    with threadpool_limits(limits=1), IKSolver() as ik:
        t, q = approach_path(sc, ik)
        tt, TT = ideal_twist(sc, duration_s=args.twist_s)
        client = pb.connect(pb.DIRECT)
        try:
            world = build_world(sc, client)
            w0 = time.perf_counter()
            ex = execute(sc, world, ExecutionPlan(t, q, tt, TT), ik=ik, bench=True)
            total_wall = time.perf_counter() - w0
        finally:
            pb.disconnect(client)
    phases = {}
    for p, wall in ex.wall_s.items():
        bare = ex.bare_wall_s[p]
        replay = ex.replay_wall_s[p]
        ours = wall - ex.physics_wall_s[p]
        sim = ex.figures.phase_sim_time_s[p]
        phases[p] = {
            "steps": ex.steps[p],
            "solver_iterations": ex.solver_iterations[p],
            "sim_s": round(sim, 4),
            "wall_s": round(wall, 4),
            "real_time_factor": round(sim / wall, 2),
            "bare_held_wall_s": round(bare, 4),
            "replay_wall_s": round(replay, 4),
            "in_world_step_s": round(ex.physics_wall_s[p], 4),
            "ours_us_per_step": round(1e6 * ours / ex.steps[p], 1),
            "overhead_vs_replay": round((wall - replay) / replay, 3),
            "overhead_in_loop": round(ours / ex.physics_wall_s[p], 3),
        }
    wall = sum(ex.wall_s.values())
    bare = sum(ex.bare_wall_s.values())
    replay = sum(ex.replay_wall_s.values())
    physics = sum(ex.physics_wall_s.values())
    sim = sum(ex.figures.phase_sim_time_s.values())
    verdict = judge(sc, ex.figures)
    out = {
        "benchmark": "execute.phases",
        "scenario": sc.name,
        "python": sys.version.split()[0],
        "threads": 1,
        "plan_wall_s": round(ex.plan_wall_s, 4),
        "execute_call_wall_s": round(total_wall, 4),
        "phases": phases,
        "total": {
            "steps": sum(ex.steps.values()),
            "sim_s": round(sim, 4),
            "wall_s": round(wall, 4),
            "real_time_factor": round(sim / wall, 2),
            "bare_held_wall_s": round(bare, 4),
            "replay_wall_s": round(replay, 4),
            "in_world_step_s": round(physics, 4),
            "overhead_vs_replay": round((wall - replay) / replay, 3),
            "overhead_in_loop": round((wall - physics) / physics, 3),
            "overhead_target": 0.30,
        },
        "verdict": {"passed": verdict.passed, "failures": verdict.failures},
        "figures": ex.figures.as_dict(),
    }
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
