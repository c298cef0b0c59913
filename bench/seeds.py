"""Seed robustness: every scenario under many seeds, pass counts and each failure's reason.

    .venv/bin/python bench/seeds.py [--seeds 1-20] [--jobs 2] [--scenarios FILE ...]
                                    [--log FILE.jsonl] [--summarise FILE.jsonl]

A scenario is only trustworthy when it passes under any seed, not only under its file's own.
Each (scenario, seed) pair runs the whole pipeline (no recording, nothing written) in a spawn
process pool; the JSON on stdout lists per scenario ``passed``/``runs``, the failing seeds and
their verdict failures, and the phases that were retimed with their factors (largest seen).
The runs go seed by seed (every scenario under seed 1, then seed 2, ...) and each finished run
is appended to ``--log`` at once, so an interrupted measurement still covers every scenario
evenly and ``--summarise LOG`` prints what it has.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]


def _init() -> None:
    """One BLAS thread per process (two processes share two cores)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)


def _one(file: str, seed: int) -> dict[str, Any]:
    """Run one scenario file under ``seed``; the verdict and the retiming of the run.

    ``executed`` says whether the physics ran (False: refused before it, with the reasons in
    ``failures``); a file the lab refuses as bad input (``lab run`` exit 2) is a row with its
    one-line message in ``bad_input`` and the file's stem as its name.
    """
    from lab.pipeline import run_scenario
    from lab.scenario import ScenarioError, load_scenario

    try:
        scenario = load_scenario(file, seed=seed)
    except ScenarioError as exc:
        name = Path(file).stem
        return {
            "scenario": name,
            "seed": seed,
            "passed": False,
            "executed": False,
            "failures": [],
            "retimed": {},
            "bugs": [],
            "bad_input": str(exc),
        }
    out = run_scenario(scenario, scenario_file=file, out_dir=None, record=False)
    ex = out.report.get("execution") or {}
    peak, limit = ex.get("peak_joint_torque_nm"), ex.get("max_joint_torque_nm")
    return {
        "scenario": scenario.name,
        "seed": seed,
        "passed": out.passed,
        "executed": bool(ex.get("executed")),
        # the largest executed joint torque as a fraction of its data-sheet limit
        "torque_fraction": max(p / m for p, m in zip(peak, limit, strict=True))
        if peak and limit
        else None,
        "failures": list(out.report.get("failures", [])),
        "retimed": dict(ex.get("retimed") or {}),
        "bugs": list(out.bugs),
    }


def parse_seeds(text: str) -> list[int]:
    """``1-20`` or ``1,4,9`` -> the seeds."""
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out.extend(range(int(a), int(b or a) + 1))
    return out


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Per scenario: pass/runs, the failing seeds with their reasons, the largest retimings."""
    out: dict[str, Any] = {}
    for r in sorted(rows, key=lambda r: (r["scenario"], r["seed"])):
        s = out.setdefault(r["scenario"], {"passed": 0, "runs": 0, "failures": {}, "retimed": {}})
        s["runs"] += 1
        s["passed"] += int(r["passed"])
        if not r["passed"]:
            bad = [f"bad input: {r['bad_input']}"] if r.get("bad_input") else []
            s["failures"][str(r["seed"])] = r["failures"] + r["bugs"] + bad
        for phase, f in r["retimed"].items():
            s["retimed"][phase] = max(s["retimed"].get(phase, 0.0), float(f))
    for s in out.values():
        s["pass"] = f"{s['passed']}/{s['runs']}"
    return out


def run_rows(
    files: list[str], seeds: list[int], jobs: int, log: Path | None = None
) -> list[dict[str, Any]]:
    """Every (file, seed) pair in a spawn pool of ``jobs``, seed by seed; the rows of
    :func:`_one`, each appended to ``log`` (JSON lines) as it finishes."""
    ctx = mp.get_context("spawn")
    rows: list[dict[str, Any]] = []
    with ProcessPoolExecutor(jobs, mp_context=ctx, initializer=_init) as pool:
        futures = [pool.submit(_one, f, s) for s in seeds for f in files]
        for fut in as_completed(futures):
            rows.append(fut.result())
            if log is not None:
                with log.open("a") as fh:
                    fh.write(json.dumps(rows[-1], ensure_ascii=False) + "\n")
    return rows


def _run(args: argparse.Namespace) -> list[dict[str, Any]]:
    files = args.scenarios or sorted(str(f) for f in (REPO / "scenarios").glob("*.yaml"))
    return run_rows(files, parse_seeds(args.seeds), args.jobs, args.log)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default="1-20", help="e.g. 1-20 or 1,4,9")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--scenarios", nargs="*", default=None)
    p.add_argument("--log", type=Path, default=None, help="append each run's row (JSON lines)")
    p.add_argument("--summarise", type=Path, default=None, help="only summarise this log")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    if args.summarise is not None:
        lines = args.summarise.read_text().splitlines()
        rows = [json.loads(line) for line in lines if line.strip()]
    else:
        rows = _run(args)
    result = {
        "seeds": args.seeds,
        "wall_s": round(time.perf_counter() - t0, 1),
        "total": f"{sum(r['passed'] for r in rows)}/{len(rows)}",
        "scenarios": summarise(rows),
    }
    json.dump(result, sys.stdout, indent=1, ensure_ascii=False)
    print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
