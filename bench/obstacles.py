"""Obstacle campaign: random obstacles on the approach of every shipped bolt scenario, run end to
end in physics; prints the pass rate, the selected method and the reasons of every failure (JSON).

Why: one obstacle placed by hand says little about the approach; obstacles nobody tuned for do.
Each variant adds ONE obstacle to a shipped bolt scenario (the scenario's own obstacles, if any,
are kept): an ellipsoid or a box-like superquadric (exponents 4), semi-axes uniform in
[30, 60] mm, any yaw, centred near the middle of the straight start-to-pre-grasp segment (a
uniform offset of up to ``--offset-mm`` per axis) and with its surface at least 120 mm from the
start and the pre-grasp TCP, so that a detour exists. Draws come from a generator seeded by the
scenario's seed and the variant's index, so a variant is the same on every run and machine.

A variant passes when the run passes (the verdict's own judgement) AND the executed least
clearance to the obstacles is at least ``checks.clearance_margin_m``. The skill (demonstrations
and learning) is prepared once per scenario and reused, as ``lab.pipeline.prepare_skill``
allows for scenarios that differ only in obstacles. Runs write nothing (``--no-record``).

    .venv/bin/python bench/obstacles.py [--per-scenario 10] [--jobs 2] [--scenario FILE ...]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from lab.paths import SCENARIO_DIR
from lab.scenario import Scenario, load_scenario

#: Least distance of the obstacle's surface from the start and the pre-grasp TCP, m.
MIN_END_DISTANCE_M = 0.12
SEMI_AXES_M = (0.03, 0.06)
BOX_EXPONENTS = (4, 4, 4)
#: Tries to draw a placement before the variant is given up (reported, never silently dropped).
PLACEMENT_TRIES = 200


def bolt_scenarios() -> list[Path]:
    """The shipped bolt scenarios without obstacles that are expected to pass (file name order).
    One that must fail (the weak grip that slips) would fail with any obstacle and says nothing
    here; those shipped with obstacles are variants of these (the campaign's obstacle would
    come on top)."""
    out = []
    for p in sorted(SCENARIO_DIR.glob("*.yaml")):
        sc = load_scenario(p)
        if sc.object.kind == "bolt" and sc.expect.passed is not False and not sc.obstacles:
            out.append(p)
    return out


def random_obstacle(sc: Scenario, index: int, offset_m: float) -> dict[str, Any] | None:
    """The ``index``-th random obstacle of ``sc`` as a scenario ``obstacles`` entry, or None."""
    rng = np.random.default_rng([sc.seed, index])
    p0, pg = sc.T_base_start()[:3, 3], sc.T_base_pregrasp()[:3, 3]
    mid = 0.5 * (p0 + pg)
    for _ in range(PLACEMENT_TRIES):
        box = bool(rng.random() < 0.5)
        semi = rng.uniform(*SEMI_AXES_M, size=3)
        yaw = float(rng.uniform(0.0, 360.0))
        centre = mid + rng.uniform(-offset_m, offset_m, size=3)
        reach = float(np.linalg.norm(semi))  # bounds the surface's distance from the centre
        if (
            min(np.linalg.norm(centre - p0), np.linalg.norm(centre - pg)) - reach
            < MIN_END_DISTANCE_M
        ):
            continue
        return {
            "name": f"rand{index}",
            "shape": "superquadric" if box else "ellipsoid",
            "position_m": [round(float(c), 5) for c in centre],
            "rpy_deg": [0.0, 0.0, round(yaw, 2)],
            "semi_axes_m": [round(float(a), 4) for a in semi],
            "exponents": list(BOX_EXPONENTS if box else (1, 1, 1)),
        }
    return None


def variant(sc: Scenario, obstacle: dict[str, Any]) -> Scenario:
    """``sc`` with ``obstacle`` added, re-validated (a placement the schema refuses raises).

    The file's ``expect.regrasps`` is dropped: it states how many grips the shipped placement
    needs, and a detour may end in a wrist posture where the same turn needs one more grip (a
    legitimate plan, judged by every other expectation). Each row reports its regrasps.
    """
    data = sc.model_dump(mode="json")
    data["obstacles"] = [*data.get("obstacles", []), obstacle]
    data["expect"]["regrasps"] = None
    data["name"] = f"{sc.name}__{obstacle['name']}"
    return Scenario.model_validate(data)


_SKILLS: dict[str, Any] = {}  # one prepared skill per scenario file, per worker process


def _run(task: tuple[str, int, float]) -> dict[str, Any]:
    from lab.pipeline import prepare_skill, run_scenario

    path, index, offset_m = task
    base = load_scenario(Path(path))
    obstacle = random_obstacle(base, index, offset_m)
    row: dict[str, Any] = {"scenario": base.name, "variant": index, "obstacle": obstacle}
    if obstacle is None:
        row.update(passed=False, failures=["no placement satisfies the campaign's rules"])
        return row
    sc = variant(base, obstacle)
    if path not in _SKILLS:
        _SKILLS[path] = prepare_skill(base)
    t0 = time.perf_counter()
    out = run_scenario(sc, out_dir=None, record=False, prepared=_SKILLS[path])
    rep = out.report
    clearance = rep["approach"].get("executed_min_clearance_m")
    margin = sc.checks.clearance_margin_m
    clear_ok = clearance is not None and clearance >= margin
    failures = list(rep["failures"])
    if rep["passed"] and not clear_ok:
        failures.append(f"executed clearance {clearance} m below the margin {margin} m")
    cands = rep["approach"].get("candidates") or []
    row.update(
        passed=bool(rep["passed"] and clear_ok),
        selected=rep["approach"].get("selected"),
        selected_detour=next(
            (c.get("planner", {}).get("detour") for c in cands if c.get("selected")), None
        ),
        executed_min_clearance_m=clearance,
        regrasps=(rep.get("twist") or {}).get("regrasps"),
        feasible=[c["method"] for c in cands if c.get("feasible")],
        candidate_reasons={
            c["method"]: c.get("reasons", []) for c in cands if not c.get("feasible")
        },
        failures=failures,
        wall_s=round(time.perf_counter() - t0, 2),
    )
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", action="append", help="a scenario file (default: every bolt)")
    ap.add_argument("--per-scenario", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--offset-mm", type=float, default=20.0)
    ap.add_argument("--details", action="store_true", help="print every variant, not only failures")
    args = ap.parse_args()
    paths = [Path(p) for p in args.scenario] if args.scenario else bolt_scenarios()
    tasks = [(str(p), i, args.offset_mm / 1e3) for p in paths for i in range(args.per_scenario)]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        rows = list(pool.map(_run, tasks))
    passed = [r for r in rows if r["passed"]]
    per: dict[str, dict[str, Any]] = {}
    for r in rows:
        s = per.setdefault(r["scenario"], {"runs": 0, "passed": 0, "selected": Counter()})
        s["runs"] += 1
        s["passed"] += int(r["passed"])
        s["selected"][str(r.get("selected"))] += 1
    summary = {
        "runs": len(rows),
        "passed": len(passed),
        "pass_rate": round(len(passed) / max(1, len(rows)), 3),
        "min_executed_clearance_m_of_passes": min(
            (r["executed_min_clearance_m"] for r in passed), default=None
        ),
        "selected": dict(Counter(str(r.get("selected")) for r in rows)),
        "selected_detour": dict(Counter(str(r.get("selected_detour")) for r in rows)),
        "passes_with_a_regrasp": sum(1 for r in passed if r.get("regrasps")),
        "per_scenario": {k: {**v, "selected": dict(v["selected"])} for k, v in per.items()},
        "wall_s": round(time.perf_counter() - t0, 1),
        "failures": [r for r in rows if not r["passed"]],
    }
    if args.details:
        summary["variants"] = rows
    json.dump(summary, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
