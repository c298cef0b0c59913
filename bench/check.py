"""Speed of the candidate checks: all six faucet candidates, IK included, printed as JSON.

The six candidates are planned by ``lab.learn.plan_candidates`` from a DMP fitted on a
minimum-jerk demonstration (start -> teaching pre-grasp), around the obstacles grown as the
pipeline grows them (the tool column, ``learner.obstacle_inflation_m`` wide; ``--no-inflation``
for the bare ones), then checked at ``--waypoints`` waypoints each: warm-started IK with the
null-space objectives (joint limits; the upper arm's FCL distances to the obstacles), joint
limits and speeds, certified FCL clearance, self-collision. All times are CPU time of this
process (``time.process_time``; the machine may be shared, wall time says little).
``cold_cpu_s`` includes building the robot model, the self-collision pair list and the scene;
``six_cpu_s`` is the median of ``--repeats`` further calls checking the six candidates as
planned (``detours=False``); ``with_detours_cpu_s`` the same with the detour variants of the
infeasible volume fields rolled out and checked, as the pipeline does. BLAS threads are pinned
to one (docs/traps.md §Benchmark threads: thread counts change timings on 2 cores).

    .venv/bin/python bench/check.py [scenario.yaml] [--waypoints 200] [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation
from threadpoolctl import threadpool_limits

from lab.learn.approach import plan_candidates
from lab.learn.demos import superquadrics, tool_column_obstacles
from lab.learn.dmp import DMP
from lab.paths import SCENARIO_DIR
from lab.scenario import Scenario, load_scenario
from lab.sim.ik import IKSolver


def _candidates(sc: Scenario, inflation_m: float) -> dict:
    T0, Tg = sc.T_base_start(), sc.T_base_pregrasp()
    t = np.arange(0.0, 4.5 + 1e-9, sc.demonstrator.sample_period_s)
    s = t / t[-1]
    mj = 10 * s**3 - 15 * s**4 + 6 * s**5
    taught = Tg[:3, 3] + np.asarray(sc.demonstrator.teach_offset_m)
    cfg = sc.learner.dmp
    dmp = DMP(n_basis=cfg.n_basis, K=cfg.K, alpha_x=cfg.alpha_x, form=cfg.form)
    dmp.fit(t, T0[:3, 3] + mj[:, None] * (taught - T0[:3, 3]))
    if inflation_m > 0:  # the pipeline's view: the tool column's configuration-space obstacles
        obstacles = [g.shape for g in tool_column_obstacles(sc, T0[:3, 3], Tg[:3, 3])]
    else:
        obstacles = superquadrics(sc)
    return plan_candidates(
        dmp, T0[:3, 3], Tg[:3, 3], obstacles, sc.learner.potentials.as_dicts(), cfg.dt
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default=str(SCENARIO_DIR / "faucet_obstacle.yaml"))
    ap.add_argument("--waypoints", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument(
        "--no-inflation",
        action="store_true",
        help="plan around the bare obstacles: every candidate infeasible, so every start "
        "branch is retried (the checker's worst case)",
    )
    args = ap.parse_args()
    sc = load_scenario(Path(args.scenario))
    sc = sc.model_copy(
        update={"checks": sc.checks.model_copy(update={"waypoints": args.waypoints})}
    )
    with threadpool_limits(limits=1):
        inflation = 0.0 if args.no_inflation else sc.learner.obstacle_inflation_m
        cands = _candidates(sc, inflation)
        quat = Rotation.from_matrix(sc.T_base_start()[:3, :3]).as_quat()
        with IKSolver() as ik:
            from lab.check import check_candidates, select_candidate  # timed cold below

            t0 = time.process_time()
            checks = check_candidates(sc, cands, quat, ik, detours=False)
            cold = time.process_time() - t0
            six, full = [], []
            for _ in range(args.repeats):
                t0 = time.process_time()
                check_candidates(sc, cands, quat, ik, detours=False)
                six.append(time.process_time() - t0)
                t0 = time.process_time()
                checks = check_candidates(sc, cands, quat, ik)
                full.append(time.process_time() - t0)
    sel = select_candidate(checks)
    out = {
        "bench": "check",
        "scenario": sc.name,
        "candidates": len(checks),
        "waypoints": args.waypoints,
        "planning_inflation_m": inflation,
        "cold_cpu_s": round(cold, 4),
        "six_cpu_s": round(statistics.median(six), 4),
        "six_all_cpu_s": [round(w, 4) for w in six],
        "with_detours_cpu_s": round(statistics.median(full), 4),
        "target_s": 0.5,
        "per_candidate": [
            {
                "method": c.method,
                "feasible": c.feasible,
                "error_mm": round(c.error_m * 1000, 2),
                "max_error_mm": round(c.max_error_m * 1000, 2),
                "tcp_min_C": round(float(cands[c.method].min_C), 3),
                "min_clearance_mm": None
                if c.min_clearance_m is None
                else round(c.min_clearance_m * 1000, 1),
                "closest": f"{c.min_clearance_link} / {c.min_clearance_obstacle}",
                "at_s": None
                if c.min_clearance_time_s is None
                else round(c.min_clearance_time_s, 2),
                "peak_speed_ratio": round(c.peak_speed_ratio, 3),
                "start_branch": c.start_branch,
                "planner": c.planner,
                "ik_max_residual_m": c.ik_max_residual_m,
                "clearance_samples": c.clearance_samples,
                "distance_queries": c.distance_queries,
                "reasons": c.reasons,
            }
            for c in checks.values()
        ],
        "selected": sel.method,
        "selection_reasons": sel.reasons[:1],
        "python": platform.python_version(),
        "machine": platform.machine(),
    }
    print(json.dumps(out, indent=2, ensure_ascii=False))


if __name__ == "__main__":
    main()
