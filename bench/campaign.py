"""Campaign throughput: the Ray engine against a plain sequential loop over the same runs,
each with and without skill reuse, in one process on this machine; JSON on stdout.

    .venv/bin/python bench/campaign.py [--workers N] [--seeds K] [--record failures|none]

The runs: bolt_m20_nylon and faucet_obstacle, K seeds, one world-only axis at a time
(thread/valve friction, grip force, and for the faucet the obstacle's y) plus the nominal run
of every scenario and seed, so each (scenario, seed) has several runs that can share a skill.

Four modes over the same runs: ``sequential`` (one run after the other in this process, every
run from scratch, what a loop of ``lab run`` does minus its process start-up), ``sequential
_reuse`` (the same loop, one prepared skill per scenario and seed), ``ray`` and ``ray_reuse``
(the campaign engine on a local Ray of N workers). The loop runs first, before Ray is started
(Ray's daemons would be charged to it); Ray is then started once (its start-up is reported
apart). This process and every Ray worker are warmed up by one unrecorded run first, so no
mode pays first-call costs (imports, caches) another does not. Every mode must
give the same reports (timings, ``demonstrations.reused`` and ``approach.plan_reused`` aside).
The reuse modes share what the engine shares: the skill of a scenario and seed, and its checked
plan among runs whose worlds differ only in friction or grip force. BLAS/OpenMP are pinned to
one thread before numpy is imported (threadpoolctl alone misses libraries loaded later).

Figures per mode: wall time and runs/s (what the issue asks, but on a shared machine it moves
with the load: ``load_average`` is reported), and CPU time, which does not: ``cpu_s`` is the
CPU of the whole process tree (this process; for Ray also its raylet, GCS and workers, read
from /proc), ``cpu_s_per_run`` its share per run, and ``runs_per_cpu_s`` (= runs/s on N idle
cores divided by N, when the N workers are kept busy). ``overhead_cpu_s`` is the CPU beyond the
runs' own (for Ray: its daemons, the workers' own threads, scheduling, serialisation; by
process in ``cpu_s_by_process``). Per stage: the mean CPU seconds of the
runs' stages (``timings_s.cpu_s``), and for the reuse modes the CPU of preparing the shared
skills (``prepare_cpu_s``, sequential: measured here; Ray: inside ``overhead_cpu_s``).
``projected_2core_runs_per_s``: runs / max(CPU / N, busiest worker's CPU) — what the mode
gives on N cores of its own.
"""

from __future__ import annotations

import os

THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
for _k, _v in THREAD_ENV.items():
    os.environ.setdefault(_k, _v)

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from lab.campaign.command import build_scenarios  # noqa: E402
from lab.campaign.engine import (  # noqa: E402
    execute_run,
    init_ray,
    pin_threads,
    prepare,
    run_campaign,
    shared_worlds,
)
from lab.campaign.plan import plan_runs  # noqa: E402
from lab.campaign.spec import load_campaign  # noqa: E402
from lab.campaign.store import RunStore  # noqa: E402
from lab.stage_results import skill_key  # noqa: E402

STAGES = ("demonstrate", "learn", "check", "execute", "record", "total")
TICK = os.sysconf("SC_CLK_TCK")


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


def _tree_cpu() -> dict[tuple[int, str], float]:
    """CPU seconds (user + system, and of reaped children) of this process and every
    descendant, by (pid, command name), from /proc (Linux)."""
    parent: dict[int, int] = {}
    cpu: dict[tuple[int, str], float] = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            text = (d / "stat").read_text()
        except OSError:
            continue
        f = text[text.rindex(")") + 2 :].split()
        pid = int(d.name)
        parent[pid] = int(f[1])
        cpu[(pid, text[text.index("(") + 1 : text.rindex(")")])] = (
            sum(int(x) for x in f[11:15]) / TICK
        )
    me = os.getpid()

    def mine(pid: int) -> bool:
        while pid > 1:
            if pid == me:
                return True
            pid = parent.get(pid, 0)
        return False

    return {key: c for key, c in cpu.items() if mine(key[0])}


def _cpu_delta(
    before: dict[tuple[int, str], float], after: dict[tuple[int, str], float]
) -> dict[tuple[int, str], float]:
    return {key: c - before.get(key, 0.0) for key, c in after.items()}


def _by_name(delta: dict[tuple[int, str], float], skip: int) -> dict[str, float]:
    """CPU seconds per command name, this process (pid ``skip``) left out."""
    out: dict[str, float] = {}
    for (pid, name), c in delta.items():
        if pid != skip:
            out[name] = round(out.get(name, 0.0) + c, 3)
    return out


def _stage_means(reports: list[dict[str, Any]], key: str) -> dict[str, float]:
    def get(r: dict[str, Any], k: str) -> float:
        t = r["timings_s"]
        return (t.get("cpu_s") or {}).get(k, 0.0) if key == "cpu" else t.get(k, 0.0)

    return {k: round(sum(get(r, k) for r in reports) / len(reports), 4) for k in STAGES}


def _figures(
    n: int, wall: float, delta: dict[tuple[int, str], float], cores: int
) -> dict[str, Any]:
    cpu = sum(delta.values())
    busiest = max(delta.values()) if delta else 0.0
    return {
        "wall_s": round(wall, 3),
        "runs_per_s": n / wall,
        "cpu_s": round(cpu, 3),
        "cpu_s_per_run": round(cpu / n, 4),
        "runs_per_cpu_s": n / cpu,
        "busiest_process_cpu_s": round(busiest, 3),
        "projected_runs_per_s_on_own_cores": n / max(cpu / cores, busiest),
    }


def _sequential(runs, scenarios, record: str, reuse: bool) -> dict[str, Any]:
    before, t0 = _tree_cpu(), time.perf_counter()
    prepared: dict[str, Any] = {}
    prep_cpu = 0.0
    keys = [skill_key(sc) for sc in scenarios]
    counts = {k: keys.count(k) for k in keys}
    shared = {k for k, c in counts.items() if reuse and c >= 2}
    worlds = shared_worlds(list(range(len(runs))), keys, scenarios, shared)
    reports = []
    for run, sc, k in zip(runs, scenarios, keys, strict=True):
        p = None
        if k in shared:
            if k not in prepared:
                t = time.process_time()
                prepared[k] = prepare(sc, worlds.get(k, ()))
                prep_cpu += time.process_time() - t
            p = prepared[k]
        report, _ = execute_run(run, sc, p, record)
        reports.append({"run_id": run.run_id, **report})
    wall = time.perf_counter() - t0
    delta = _cpu_delta(before, _tree_cpu())
    runs_cpu = sum(r["timings_s"]["cpu_s"]["total"] for r in reports)
    return {
        **_figures(len(runs), wall, delta, 1),
        "skills_prepared": len(prepared),
        "plans_prepared": sum(len(p.plans) for p in prepared.values()),
        "prepare_cpu_s": round(prep_cpu, 3),
        "runs_cpu_s": round(runs_cpu, 3),
        "overhead_cpu_s": round(sum(delta.values()) - runs_cpu - prep_cpu, 3),
        "stage_mean_cpu_s": _stage_means(reports, "cpu"),
        "stage_mean_wall_s": _stage_means(reports, "wall"),
        "_reports": reports,
    }


def _ray(
    runs, scenarios, record: str, reuse: bool, workers: int, prepare_cpu_s: float
) -> dict[str, Any]:
    """The campaign engine; ``prepare_cpu_s``: what preparing the shared skills costs (the
    loop's measurement: the same work, done inside Ray's workers where it is not timed)."""
    before = _tree_cpu()
    with tempfile.TemporaryDirectory(prefix="screwlab-bench-") as tmp:
        store = RunStore(Path(tmp))
        cr = run_campaign(runs, scenarios, store, record=record, workers=workers, reuse=reuse)
        reports = [json.loads(store.json_path(r.run_id).read_text()) for r in runs]
    delta = _cpu_delta(before, _tree_cpu())
    runs_cpu = sum(r["timings_s"]["cpu_s"]["total"] for r in reports)
    return {
        **_figures(len(runs), cr.wall_s, delta, workers),
        "workers": cr.workers,
        "skills_prepared": cr.skills_prepared,
        "plans_prepared": cr.plans_prepared,
        "runs_cpu_s": round(runs_cpu, 3),
        "prepare_cpu_s": round(prepare_cpu_s, 3),
        "overhead_cpu_s": round(sum(delta.values()) - runs_cpu - prepare_cpu_s, 3),
        "cpu_s_by_process": _by_name(delta, os.getpid()),
        "stage_mean_cpu_s": _stage_means(reports, "cpu"),
        "stage_mean_wall_s": _stage_means(reports, "wall"),
        "_reports": reports,
    }


def _warm_run() -> None:
    """One unrecorded, unwritten run: imports, caches and first calls paid up front."""
    pin_threads()
    from lab.pipeline import run_scenario
    from lab.scenario import load_scenario

    run_scenario(load_scenario(REPO / "scenarios" / "faucet_to_stop.yaml"), out_dir=None)


def _warm(n: int) -> float:
    """The warm-up run in every Ray worker (Ray starts them lazily), so no mode pays it."""
    import ray

    @ray.remote(num_cpus=1)
    def warm() -> int:
        _warm_run()
        return os.getpid()

    t = time.perf_counter()
    pids = ray.get([warm.remote() for _ in range(n)])
    if len(set(pids)) < n:  # pragma: no cover - Ray put two on one worker
        print(f"warning: warm-up reached {len(set(pids))} of {n} workers", file=sys.stderr)
    return time.perf_counter() - t


def _strip(r: dict[str, Any]) -> dict[str, Any]:
    out = {k: v for k, v in r.items() if k not in ("timings_s", "recording")}
    out["stages"] = {k: v for k, v in r["stages"].items() if k != "record"}
    out["provenance"] = {k: v for k, v in r["provenance"].items() if k != "versions"}
    out["demonstrations"] = {k: v for k, v in r["demonstrations"].items() if k != "reused"}
    out["approach"] = {k: v for k, v in r["approach"].items() if k != "plan_reused"}
    return out


def _differences(modes: dict[str, dict[str, Any]]) -> list[str]:
    """Runs whose report differs from the first mode's (timings and ``reused`` aside)."""
    sys.path.insert(0, str(REPO / "bench"))
    from same_reports import differences

    first, *rest = modes
    out = []
    for name in rest:
        for a, b in zip(modes[first]["_reports"], modes[name]["_reports"], strict=True):
            diff = differences(_strip(a), _strip(b))
            if diff:
                out.append(f"{name}: {a['run_id']}: {diff[0]} (+{len(diff) - 1} more)")
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--record", choices=("failures", "none"), default="failures")
    args = ap.parse_args()
    pin_threads()
    import ray

    with tempfile.TemporaryDirectory() as tmp:
        campaign = load_campaign(_campaign(args.seeds, Path(tmp)))
        runs = plan_runs(campaign)
        scenarios = build_scenarios(campaign, runs)
    _warm_run()
    load0 = os.getloadavg()
    modes: dict[str, dict[str, Any]] = {}
    # the loop first, with no Ray running (its daemons would be charged to the loop)
    modes["sequential"] = _sequential(runs, scenarios, args.record, reuse=False)
    modes["sequential_reuse"] = _sequential(runs, scenarios, args.record, reuse=True)
    t = time.perf_counter()
    init_ray(None, args.workers)
    ray_start = time.perf_counter() - t
    try:
        warm_s = _warm(args.workers)
        modes["ray"] = _ray(runs, scenarios, args.record, False, args.workers, 0.0)
        prep = modes["sequential_reuse"]["prepare_cpu_s"]
        modes["ray_reuse"] = _ray(runs, scenarios, args.record, True, args.workers, prep)
    finally:
        ray.shutdown()
    diffs = _differences(modes)
    rps = {k: m["runs_per_s"] for k, m in modes.items()}
    rpc = {k: m["runs_per_cpu_s"] for k, m in modes.items()}
    proj = {k: m["projected_runs_per_s_on_own_cores"] for k, m in modes.items()}

    def ratios(v: dict[str, float]) -> dict[str, float]:
        return {
            "ray_vs_sequential": round(v["ray"] / v["sequential"], 3),
            "ray_reuse_vs_sequential": round(v["ray_reuse"] / v["sequential"], 3),
            "ray_reuse_vs_ray": round(v["ray_reuse"] / v["ray"], 3),
            "sequential_reuse_vs_sequential": round(v["sequential_reuse"] / v["sequential"], 3),
        }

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
        "speedup_wall": ratios(rps),
        "speedup_cpu_per_run": ratios(rpc),
        "speedup_projected_on_own_cores": ratios(proj),
        "same_reports": not diffs,
        "differences": diffs,
        "passed": sum(1 for r in modes["ray"]["_reports"] if r["passed"]),
    }
    print(json.dumps(out, indent=2))
    return 0 if not diffs else 1


if __name__ == "__main__":
    sys.exit(main())
