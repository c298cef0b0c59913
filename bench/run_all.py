"""End-to-end benchmark: every scenario through the whole pipeline, figures as JSON on stdout.

    .venv/bin/python bench/run_all.py [--jobs N] [--scenarios FILE ...] [--out FILE]

Two measurements (BLAS/OpenMP pinned to one thread per process, docs/traps.md; wall
times on a shared machine move with its load, so ``load_average`` is reported too):

1. ``with_recording``: all scenarios as ``lab run --jobs N`` would run them (N spawn processes,
   reports and recordings written): wall time of the whole set, and per scenario the wall time
   per stage and the real-time factor of the physics (simulated seconds per wall second while
   executing, world build excluded).
2. ``recording_overhead``: in one (warmed-up) worker process per scenario, the same run with
   and then without recording; overhead = (with - without) / without of the whole run, and
   the recording stage's own share of the recorded run (less noisy on a loaded machine). The
   two reports must agree (timings aside), which checks determinism on the way.

``stage_split_s`` sums it up: per stage (demonstrate, learn, ..., record), the mean, min and
max seconds over the scenarios of the recorded runs and the share of the mean total;
``stage_split_cpu_s`` is the same in CPU seconds (``lab.campaign.cpu.StageCPU``: thread time
per stage), which on a shared machine is the figure to compare. ``--no-overhead`` skips the
second measurement (half the benchmark's cost).

Targets: all scenarios under 60 s with recording on this 2-core machine; recording
overhead under 25 %.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
#: Set before the workers start, so every BLAS/OpenMP they load is pinned (threadpoolctl in
#: ``_init`` only reaches the libraries loaded before it is called).
THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
TARGET_TOTAL_S = 60.0
TARGET_OVERHEAD = 0.25


def _init() -> None:
    """One BLAS thread; import every stage up front so no run pays another's imports.

    ``lab.record`` (rerun) is left out on purpose: importing it is part of what recording costs.
    """
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)
    import lab.check
    import lab.demo.demonstrator
    import lab.execution
    import lab.learn
    import lab.pipeline
    import lab.sim.world
    import lab.verdict  # noqa: F401


def _init_warm() -> None:
    """``_init`` plus one unrecorded, unwritten run, so first-call costs of the stages (caches,
    lazy set-up) fall on neither side of the with/without pair."""
    _init()
    from lab.pipeline import run_scenario
    from lab.scenario import load_scenario

    run_scenario(
        load_scenario(REPO / "scenarios" / "faucet_obstacle.yaml"), out_dir=None, record=False
    )


def _run(file: str, out: str, record: bool) -> dict[str, Any]:
    from lab.campaign.cpu import StageCPU
    from lab.pipeline import run_scenario
    from lab.scenario import load_scenario

    sc = load_scenario(file)
    cpu = StageCPU()
    t0 = time.perf_counter()
    outcome = run_scenario(sc, scenario_file=file, out_dir=out, record=record, on_stage=cpu)
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "cpu_s": cpu.result(), "report": outcome.report}


def _pair(file: str, out: str) -> dict[str, Any]:
    """The same scenario with, then without recording, in this one process.

    The process was warmed up by one unrecorded run; the recorded run goes first, so what
    first-run cost is left (the rerun import, the URDF loader) counts against recording, as it
    does once per worker in ``lab run``.
    """
    from lab.report import without_timings

    b = _run(file, str(Path(out) / "with"), record=True)
    a = _run(file, str(Path(out) / "without"), record=False)
    ra, rb = without_timings(a["report"]), without_timings(b["report"])
    for r in (ra, rb):
        r.pop("recording")
        r["stages"].pop("record")
    return {
        "without_s": a["wall_s"],
        "with_s": b["wall_s"],
        "record_stage_s": b["report"]["timings_s"]["record"],
        "record_share": b["report"]["timings_s"]["record"] / b["report"]["timings_s"]["total"],
        "execute_stage_s": b["report"]["timings_s"]["execute"],
        "same_report": ra == rb,
    }


def _rtf(report: dict[str, Any]) -> float | None:
    ex = report.get("execution") or {}
    phases = report["timings_s"].get("execute_phases") or {}
    stepping = sum(phases.values())
    if not ex.get("sim_time_s") or stepping <= 0:
        return None
    return ex["sim_time_s"] / stepping


def _scenario_figures(run: dict[str, Any], pair: dict[str, Any] | None) -> dict[str, Any]:
    """One scenario's measurements: its stages, its physics and its recording overhead."""
    r = run["report"]
    ex = r.get("execution") or {}
    out = {
        "passed": r["passed"],
        "wall_s": run["wall_s"],
        "stages_s": {k: v for k, v in r["timings_s"].items() if k != "execute_phases"},
        "stages_cpu_s": run["cpu_s"],
        "execute_phases_s": r["timings_s"].get("execute_phases"),
        "sim_time_s": ex.get("sim_time_s"),
        "physics_steps": sum((ex.get("steps") or {}).values()) or None,
        "real_time_factor": _rtf(r),
    }
    if pair is None:
        return out
    return {
        **out,
        "recording": {
            **pair,
            "overhead": (pair["with_s"] - pair["without_s"]) / pair["without_s"],
            "record_vs_execute": pair["record_stage_s"] / pair["execute_stage_s"]
            if pair["execute_stage_s"] > 0
            else None,
        },
    }


def stage_split(stages: list[dict[str, float]]) -> dict[str, dict[str, float]]:
    """Per stage over the scenarios (recorded runs): mean, min, max seconds and share of the
    mean total, the per-stage split a campaign multiplies."""
    names = [k for k in stages[0] if k != "total"] if stages else []
    mean_total = sum(s.get("total", 0.0) for s in stages) / max(len(stages), 1)
    split = {}
    for k in names + (["total"] if stages and "total" in stages[0] else []):
        v = [s.get(k, 0.0) for s in stages]
        m = sum(v) / len(v)
        split[k] = {
            "mean": round(m, 4),
            "min": round(min(v), 4),
            "max": round(max(v), 4),
            "share_of_total": round(m / mean_total, 4) if mean_total > 0 else None,
        }
    return split


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--scenarios", nargs="*", type=Path, default=None)
    p.add_argument("--out", type=Path, default=None, help="also write the JSON here")
    p.add_argument("--no-overhead", action="store_true", help="skip the with/without pairs")
    args = p.parse_args(argv)
    for k, v in THREAD_ENV.items():
        os.environ.setdefault(k, v)
    files = [str(f) for f in (args.scenarios or sorted((REPO / "scenarios").glob("*.yaml")))]
    ctx = mp.get_context("spawn")
    result: dict[str, Any] = {
        "jobs": args.jobs,
        "cpus": os.cpu_count(),
        "load_average_before": os.getloadavg(),
        "scenarios": {},
    }
    with tempfile.TemporaryDirectory(prefix="screwlab_bench_") as tmp:
        with ProcessPoolExecutor(args.jobs, mp_context=ctx, initializer=_init) as pool:
            t0 = time.perf_counter()
            runs = list(pool.map(_run, files, [f"{tmp}/rec"] * len(files), [True] * len(files)))
            total = time.perf_counter() - t0
        pairs: list[dict[str, Any] | None] = [None] * len(files)
        if not args.no_overhead:
            with ProcessPoolExecutor(args.jobs, mp_context=ctx, initializer=_init_warm) as pool:
                dirs = [f"{tmp}/pair/{i}" for i in range(len(files))]
                pairs = list(pool.map(_pair, files, dirs))
    for run, pair in zip(runs, pairs, strict=True):
        result["scenarios"][run["report"]["scenario"]] = _scenario_figures(run, pair)
    sc = result["scenarios"].values()
    result["with_recording"] = {
        "wall_s": total,
        "target_s": TARGET_TOTAL_S,
        "meets_target": total < TARGET_TOTAL_S,
    }
    result["stage_split_s"] = stage_split([s["stages_s"] for s in sc])
    result["stage_split_cpu_s"] = stage_split([s["stages_cpu_s"] for s in sc])
    if not args.no_overhead:
        result["recording_overhead"] = _overhead(sc)
    result["load_average_after"] = os.getloadavg()
    text = json.dumps(result, indent=2)
    print(text)
    if args.out is not None:
        args.out.write_text(text + "\n")
    return 0


def _overhead(sc: Any) -> dict[str, Any]:
    """The recording's overhead over all scenarios (the with/without pairs)."""
    with_s = sum(s["recording"]["with_s"] for s in sc)
    without_s = sum(s["recording"]["without_s"] for s in sc)
    overhead = (with_s - without_s) / without_s
    record_s = sum(s["recording"]["record_stage_s"] for s in sc)
    return {
        "with_s": with_s,
        "without_s": without_s,
        "overhead": overhead,
        "record_stage_s": record_s,
        "record_stage_share": record_s / with_s,
        "target": TARGET_OVERHEAD,
        "meets_target": overhead < TARGET_OVERHEAD,
        "all_reports_identical_without_timings": all(s["recording"]["same_report"] for s in sc),
    }


if __name__ == "__main__":
    sys.exit(main())
