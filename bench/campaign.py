"""Campaign throughput: the Ray engine against a plain sequential loop over the same runs,
each with and without skill reuse, in one process on this machine; JSON on stdout.

    .venv/bin/python bench/campaign.py [--workers N] [--seeds K] [--record failures|none]

The runs: bolt_m20_nylon and faucet_obstacle, K seeds, one world-only axis at a time
(thread/valve friction, grip force, and for the faucet the obstacle's y) plus the nominal run
of every scenario and seed, so each (scenario, seed) has several runs that can share a skill.

Four modes over the same runs: ``sequential`` (one run after the other in this process, every
run from scratch, what a loop of ``lab run`` does minus its process start-up), ``sequential
_reuse`` (the same loop, one prepared skill per scenario and seed), ``ray`` and ``ray_reuse``
(the campaign engine on a local Ray of N workers). Ray is started once before (its start-up
is reported apart) and its workers are warmed up with the lab's imports, so neither Ray mode
pays the other's first-call costs. Every mode must give the same reports (timings aside).
BLAS/OpenMP are pinned to one thread. Wall times on a shared machine move with its load, so
``load_average`` is reported too. Per stage: the mean of the reports' ``timings_s``, and for
the reuse modes the time of preparing the shared skills (sequential only: Ray's runs inside
its workers).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from lab.campaign.command import build_scenarios  # noqa: E402
from lab.campaign.engine import (  # noqa: E402
    THREAD_ENV,
    execute_run,
    init_ray,
    pin_threads,
    prepare,
    run_campaign,
)
from lab.campaign.plan import plan_runs  # noqa: E402
from lab.campaign.skills import skill_key  # noqa: E402
from lab.campaign.spec import load_campaign  # noqa: E402
from lab.campaign.store import RunStore  # noqa: E402

STAGES = ("demonstrate", "learn", "check", "execute", "record", "total")


def _campaign(seeds: int, tmp: Path) -> Path:
    import yaml

    data = {
        "name": "bench",
        "seed": 7,
        "scenarios": [
            str(REPO / "scenarios" / "bolt_m20_nylon.yaml"),
            str(REPO / "scenarios" / "faucet_obstacle.yaml"),
        ],
        "seeds": seeds,
        "perturbations": {
            "friction_scale": {"values": [1.5]},
            "grip_force_scale": {"values": [0.8]},
            "obstacle_dy_mm": {"values": [15]},
        },
        "plan": {"kind": "grid", "sweep": "each"},
        "budget": {"max_runs": 1000},
    }
    p = tmp / "bench.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def _stage_means(reports: list[dict[str, Any]]) -> dict[str, float]:
    return {k: sum(r["timings_s"].get(k, 0.0) for r in reports) / len(reports) for k in STAGES}


def _sequential(runs, scenarios, record: str, reuse: bool) -> dict[str, Any]:
    t0 = time.perf_counter()
    prepared: dict[str, Any] = {}
    prep_s = 0.0
    counts: dict[str, int] = {}
    for sc in scenarios:
        counts[skill_key(sc)] = counts.get(skill_key(sc), 0) + 1
    reports = []
    for run, sc in zip(runs, scenarios, strict=True):
        k = skill_key(sc)
        p = None
        if reuse and counts[k] >= 2:
            if k not in prepared:
                t = time.perf_counter()
                prepared[k] = prepare(sc)
                prep_s += time.perf_counter() - t
            p = prepared[k]
        report, _ = execute_run(run, sc, p, record)
        reports.append({"run_id": run.run_id, **report})
    wall = time.perf_counter() - t0
    return {
        "wall_s": wall,
        "runs_per_s": len(runs) / wall,
        "skills_prepared": len(prepared),
        "prepare_s": prep_s,
        "stage_mean_s": _stage_means(reports),
        "_reports": reports,
    }


def _ray(runs, scenarios, record: str, reuse: bool, workers: int) -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="screwlab-bench-") as tmp:
        store = RunStore(Path(tmp))
        cr = run_campaign(runs, scenarios, store, record=record, workers=workers, reuse=reuse)
        reports = [json.loads(store.json_path(r.run_id).read_text()) for r in runs]
    return {
        "wall_s": cr.wall_s,
        "runs_per_s": len(runs) / cr.wall_s,
        "workers": cr.workers,
        "skills_prepared": cr.skills_prepared,
        "stage_mean_s": _stage_means(reports),
        "_reports": reports,
    }


def _warm(n: int) -> float:
    """Import the lab in every worker (Ray starts them lazily) so no mode pays that."""
    import ray

    @ray.remote(num_cpus=1)
    def warm() -> int:
        pin_threads()
        import lab.pipeline
        import lab.record  # noqa: F401

        time.sleep(0.5)  # hold the CPU so the n tasks land on n workers
        return os.getpid()

    t = time.perf_counter()
    ray.get([warm.remote() for _ in range(n)])
    return time.perf_counter() - t


def _same(modes: dict[str, dict[str, Any]]) -> bool:
    def strip(r: dict[str, Any]) -> dict[str, Any]:
        out = {k: v for k, v in r.items() if k not in ("timings_s",)}
        out["stages"] = {k: v for k, v in r["stages"].items() if k != "record"}
        out["provenance"] = {k: v for k, v in r["provenance"].items() if k != "versions"}
        return out

    ref = [strip(r) for r in next(iter(modes.values()))["_reports"]]
    return all([strip(r) for r in m["_reports"]] == ref for m in modes.values())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--record", choices=("failures", "none"), default="failures")
    args = ap.parse_args()
    for k, v in THREAD_ENV.items():
        os.environ.setdefault(k, v)
    pin_threads()
    import ray

    import lab.pipeline
    import lab.record  # noqa: F401

    with tempfile.TemporaryDirectory() as tmp:
        campaign = load_campaign(_campaign(args.seeds, Path(tmp)))
        runs = plan_runs(campaign)
        scenarios = build_scenarios(campaign, runs)
    t = time.perf_counter()
    init_ray(None, args.workers)
    ray_start = time.perf_counter() - t
    warm_s = _warm(args.workers)
    load0 = os.getloadavg()
    modes: dict[str, dict[str, Any]] = {}
    try:
        modes["sequential"] = _sequential(runs, scenarios, args.record, reuse=False)
        modes["sequential_reuse"] = _sequential(runs, scenarios, args.record, reuse=True)
        modes["ray"] = _ray(runs, scenarios, args.record, False, args.workers)
        modes["ray_reuse"] = _ray(runs, scenarios, args.record, True, args.workers)
    finally:
        ray.shutdown()
    same = _same(modes)
    rps = {k: m["runs_per_s"] for k, m in modes.items()}
    out = {
        "runs": len(runs),
        "scenarios": [sc.name for _, sc in campaign.scenarios],
        "workers": args.workers,
        "record": args.record,
        "cpu_count": os.cpu_count(),
        "load_average_before": load0,
        "load_average_after": os.getloadavg(),
        "ray_start_s": ray_start,
        "ray_worker_warmup_s": warm_s,
        "modes": {
            k: {kk: vv for kk, vv in m.items() if not kk.startswith("_")} for k, m in modes.items()
        },
        "speedup": {
            "ray_vs_sequential": rps["ray"] / rps["sequential"],
            "ray_reuse_vs_sequential": rps["ray_reuse"] / rps["sequential"],
            "ray_reuse_vs_ray": rps["ray_reuse"] / rps["ray"],
            "sequential_reuse_vs_sequential": rps["sequential_reuse"] / rps["sequential"],
        },
        "runs_per_s_per_worker": {
            "ray": rps["ray"] / args.workers,
            "ray_reuse": rps["ray_reuse"] / args.workers,
        },
        "same_reports": same,
        "passed": sum(1 for r in modes["ray"]["_reports"] if r["passed"]),
    }
    print(json.dumps(out, indent=2))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
