"""The campaign's summary: ``DIR/campaign.json`` and the printed tables.

Per scenario (and pooled over all, ``"all"``): passes/runs with the 95 % Wilson interval, the
nominal failure floor (runs with no perturbation), and per perturbation axis and bin the same
figures. A ``sweep: each`` grid varies one axis at a time, so an axis's bins take only the runs
whose other axes are nominal; otherwise a bin pools every run whose value falls in it.
Failure causes are grouped from the reports' failure texts (``lab.campaign.stats``).
"""

from __future__ import annotations

import itertools
from typing import Any

from lab.campaign.engine import CampaignRun, RunResult
from lab.campaign.perturb import AXES
from lab.campaign.plan import RunSpec, campaign_seeds
from lab.campaign.spec import Campaign
from lab.campaign.stats import causes_of, rate

SCHEMA = "screwlab.campaign/1"
ALL = "all"


def _bins(campaign: Campaign, axis: str) -> list[tuple[str, float, float]]:
    """(label, low, high) per bin; a list's or a grid's values are bins of zero width."""
    ax = campaign.spec.perturbations[axis]
    if ax.values is not None or campaign.spec.plan.kind == "grid":
        vals = sorted(set(ax.grid_values()) | {AXES[axis].nominal})
        return [(f"{v:g}", v, v) for v in vals]
    lo, hi = ax.range  # type: ignore[misc]
    n = ax.bins
    edges = [lo + (hi - lo) * i / n for i in range(n + 1)]
    out = [
        (f"[{a:g}, {b:g}{']' if j == n - 1 else ')'}", a, b)
        for j, (a, b) in enumerate(itertools.pairwise(edges))
    ]
    return out


def _in_bin(v: float, lo: float, hi: float, last: bool) -> bool:
    if lo == hi:
        return v == lo
    return lo <= v < hi or (last and v == hi)


def _others_nominal(run: RunSpec, axis: str) -> bool:
    return all(v == AXES[a].nominal for a, v in run.values.items() if a != axis)


def _run_row(res: RunResult) -> dict[str, Any]:
    r = res.report or {}
    if res.report is not None:
        fails = list(r.get("failures", []))
        causes = causes_of(fails)
    elif res.infeasible:
        fails, causes = [f"demonstration infeasible: {res.error}"], ["demonstration infeasible"]
    else:
        fails, causes = [f"crashed: {res.error}"], ["crash"]
    return {
        "run_id": res.run.run_id,
        "scenario": res.run.scenario,
        "seed": res.run.seed,
        "values": res.run.values,
        "nominal": res.run.nominal,
        "passed": res.passed,
        "causes": causes,
        "failures": fails,
        "skill": res.skill,
        "skill_key": res.skill_key,
        "plan_reused": bool((r.get("approach") or {}).get("plan_reused")),
        "resumed": res.resumed,
        "report": f"runs/{res.run.run_id}.json" if res.report is not None else None,
        "recording": r.get("recording") and f"runs/{r['recording']}",
        "total_s": (r.get("timings_s") or {}).get("total"),
    }


def _block(campaign: Campaign, rows: list[dict[str, Any]], runs: list[RunSpec]) -> dict[str, Any]:
    passes = sum(1 for x in rows if x["passed"])
    nominal = [x for x in rows if x["nominal"]]
    nom_fail = sum(1 for x in nominal if not x["passed"])
    floor = rate(nom_fail, len(nominal)).as_dict()
    floor["failures"] = floor.pop("passes")
    floor["failure_rate"] = floor.pop("rate")
    causes: dict[str, int] = {}
    for x in rows:
        if not x["passed"]:
            for c in x["causes"]:
                causes[c] = causes.get(c, 0) + 1
    axes: dict[str, list[dict[str, Any]]] = {}
    by_id = {r.run_id: r for r in runs}
    each = campaign.spec.plan.kind == "grid" and campaign.spec.plan.sweep == "each"
    for axis in campaign.spec.perturbations:
        pool = [x for x in rows if axis in x["values"]]
        if each:
            pool = [x for x in pool if _others_nominal(by_id[x["run_id"]], axis)]
        if not pool:
            continue
        bins = _bins(campaign, axis)
        out = []
        for j, (label, lo, hi) in enumerate(bins):
            inside = [x for x in pool if _in_bin(x["values"][axis], lo, hi, j == len(bins) - 1)]
            if not inside:
                continue
            d = rate(sum(1 for x in inside if x["passed"]), len(inside)).as_dict()
            out.append({"bin": label, "low": lo, "high": hi, **d})
        axes[axis] = out
    return {
        **rate(passes, len(rows)).as_dict(),
        "nominal_failure_floor": floor,
        "causes": dict(sorted(causes.items(), key=lambda kv: (-kv[1], kv[0]))),
        "axes": axes,
    }


def build_summary(campaign: Campaign, runs: list[RunSpec], cr: CampaignRun) -> dict[str, Any]:
    """Everything ``campaign.json`` holds (runs in plan order, unrun ones listed apart)."""
    done = [r for r in cr.results if r is not None]
    rows = [_run_row(r) for r in done]
    names = [sc.name for _, sc in campaign.scenarios]
    per = {n: _block(campaign, [x for x in rows if x["scenario"] == n], runs) for n in names}
    per[ALL] = _block(campaign, rows, runs)
    shared = [r for r in done if r.skill == "shared" and not r.resumed]
    fresh = [r for r in done if not r.resumed]
    spec = campaign.spec
    return {
        "schema": SCHEMA,
        "campaign": spec.name,
        "description": spec.description,
        "file": str(campaign.file),
        "seed": spec.seed,
        "seeds": campaign_seeds(spec),
        "plan": spec.plan.model_dump(),
        "perturbations": {k: v.model_dump() for k, v in spec.perturbations.items()},
        "record": spec.record,
        "runs_planned": len(runs),
        "runs_done": len(done),
        "runs_resumed": sum(1 for r in done if r.resumed),
        "runs_crashed": sum(1 for r in done if r.report is None and not r.infeasible),
        "runs_infeasible": sum(1 for r in done if r.infeasible),
        "runs_not_run": [r.run_id for r, x in zip(runs, cr.results, strict=True) if x is None],
        "interrupted": cr.interrupted,
        "budget_stopped": cr.budget_stopped,
        "workers": cr.workers,
        "wall_s": cr.wall_s,
        "runs_per_s": (len(fresh) / cr.wall_s) if fresh and cr.wall_s > 0 else None,
        "skill_reuse": {
            "skills_prepared": cr.skills_prepared,
            "runs_on_shared_skill": len(shared),
            "runs_with_own_skill": len(fresh) - len(shared),
            "plans_prepared": cr.plans_prepared,
            "runs_on_shared_plan": sum(1 for x in rows if x["plan_reused"] and not x["resumed"]),
            "note": "runs whose scenarios differ only in the world (obstacles, frictions, "
            "materials, grip, checks, expectations, potential fields; lab.stage_results."
            "WORLD_KEYS) share the demonstrations and the learned skill of their seed, across "
            "scenario files too; those that differ only in friction or grip force share the "
            "checked plan as well",
        },
        "scenarios": per,
        "runs": rows,
    }


def _ci(d: dict[str, Any]) -> str:
    ci = d.get("ci95")
    return "-" if not ci else f"[{100 * ci[0]:.0f}, {100 * ci[1]:.0f}] %"


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.0f} %"


def print_summary(summary: dict[str, Any]) -> None:
    """The tables on stdout: per scenario, per axis bin, failure causes."""
    from rich import box
    from rich.console import Console
    from rich.table import Table

    console = Console()
    if not console.is_terminal:
        console = Console(width=140)
    t = Table(title=f"campaign {summary['campaign']}", box=box.SIMPLE_HEAD, pad_edge=False)
    for col in ("scenario", "passes/runs", "rate", "95 % CI", "nominal fail", "floor 95 % CI"):
        t.add_column(col, justify="left" if col == "scenario" else "right", no_wrap=True)
    for name, b in summary["scenarios"].items():
        fl = b["nominal_failure_floor"]
        t.add_row(
            name,
            f"{b['passes']}/{b['runs']}",
            _pct(b["rate"]),
            _ci(b),
            f"{fl['failures']}/{fl['runs']}",
            _ci(fl),
        )
    console.print(t)
    rows = [
        (n, a, x)
        for n, b in summary["scenarios"].items()
        for a, bins in b["axes"].items()
        for x in bins
    ]
    if rows:
        t = Table(title="per perturbation bin", box=box.SIMPLE_HEAD, pad_edge=False)
        for col in ("scenario", "axis", "bin", "passes/runs", "rate", "95 % CI"):
            t.add_column(
                col,
                justify="right" if col in ("passes/runs", "rate", "95 % CI") else "left",
                no_wrap=True,
            )
        for n, a, x in rows:
            t.add_row(n, a, x["bin"], f"{x['passes']}/{x['runs']}", _pct(x["rate"]), _ci(x))
        console.print(t)
    causes = summary["scenarios"][ALL]["causes"]
    if causes:
        t = Table(title="failure causes (runs)", box=box.SIMPLE_HEAD, pad_edge=False)
        t.add_column("cause", no_wrap=True)
        for n in summary["scenarios"]:
            t.add_column(n, justify="right")
        for c in causes:
            t.add_row(c, *(str(b["causes"].get(c, 0)) for b in summary["scenarios"].values()))
        console.print(t)
    sr = summary["skill_reuse"]
    rps = summary["runs_per_s"]
    console.print(
        f"{summary['runs_done']}/{summary['runs_planned']} runs "
        f"({summary['runs_resumed']} resumed, {summary['runs_crashed']} crashed) in "
        f"{summary['wall_s']:.1f} s on {summary['workers']} workers"
        + (f", {rps:.2f} runs/s" if rps else "")
        + f"; skill reuse: {sr['skills_prepared']} skills prepared, "
        f"{sr['runs_on_shared_skill']} runs on a shared skill, "
        f"{sr['runs_with_own_skill']} with their own; {sr['plans_prepared']} plans prepared, "
        f"{sr['runs_on_shared_plan']} runs on a shared plan"
    )
