"""The campaign logged to Rerun: one ``DIR/campaign.rrd`` with the summary.

Why rerun is imported here and not only in ``lab/record.py``: ``record.py`` writes the
recording of one run (robot, world, series on ``sim_time``); a campaign has none of that, only
tables and rate curves, so its few lines live with the campaign instead of widening the run
recorder's data model. Layout:

- ``/summary``: Markdown (per-scenario rates with intervals, nominal floor, causes, reuse).
- ``/runs``: Markdown table, one row per run: verdict, causes and its own files (report and,
  for kept recordings, the ``.rrd`` and its recording id ``<scenario>-seed<seed>``).
- ``/success/<axis>/<scenario>/{rate,ci_low,ci_high}``: success rate (%) against the axis
  value as 2-D strips (bins are not times, so they are not put on a timeline).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import rerun as rr

APPLICATION_ID = "screwlab_campaign"


def _summary_md(s: dict[str, Any]) -> str:
    lines = [f"# campaign {s['campaign']}", "", s.get("description", ""), ""]
    lines += [
        "| scenario | passes/runs | rate | 95 % CI | nominal failures |",
        "|---|---|---|---|---|",
    ]
    for name, b in s["scenarios"].items():
        ci = b["ci95"]
        fl = b["nominal_failure_floor"]
        rate = "-" if b["rate"] is None else f"{100 * b['rate']:.0f} %"
        cis = "-" if not ci else f"[{100 * ci[0]:.0f}, {100 * ci[1]:.0f}] %"
        lines.append(
            f"| {name} | {b['passes']}/{b['runs']} | {rate} | {cis} | "
            f"{fl['failures']}/{fl['runs']} |"
        )
    causes = s["scenarios"]["all"]["causes"]
    if causes:
        lines += ["", "## failure causes (runs)", ""]
        lines += [f"- {c}: {n}" for c, n in causes.items()]
    sr = s["skill_reuse"]
    lines += [
        "",
        f"skill reuse: {sr['skills_prepared']} prepared, "
        f"{sr['runs_on_shared_skill']} runs on a shared skill; "
        f"{sr['plans_prepared']} plans prepared, {sr['runs_on_shared_plan']} runs on a shared plan",
    ]
    return "\n".join(lines)


def _runs_md(s: dict[str, Any]) -> str:
    lines = ["| run | result | causes | report | recording (id) |", "|---|---|---|---|---|"]
    for r in s["runs"]:
        rec = r["recording"]
        rid = f"{r['scenario']}-seed{r['seed']}"
        lines.append(
            f"| {r['run_id']} | {'PASS' if r['passed'] else 'FAIL'} | {', '.join(r['causes'])} |"
            f" {r['report'] or '-'} | {f'{rec} ({rid})' if rec else '-'} |"
        )
    return "\n".join(lines)


def write_campaign_recording(summary: dict[str, Any], path: Path) -> Path:
    """Write the campaign recording atomically (temp file, then rename)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with rr.RecordingStream(
            APPLICATION_ID, recording_id=f"campaign-{summary['campaign']}"
        ) as rec:
            rec.save(tmp)
            rec.send_recording_name(f"campaign {summary['campaign']}")
            rec.log(
                "summary",
                rr.TextDocument(_summary_md(summary), media_type="text/markdown"),
                static=True,
            )
            rec.log(
                "runs", rr.TextDocument(_runs_md(summary), media_type="text/markdown"), static=True
            )
            for name, block in summary["scenarios"].items():
                for axis, bins in block["axes"].items():
                    x = [(b["low"] + b["high"]) / 2 for b in bins]
                    base = f"success/{axis}/{name}"
                    for key, ys in (
                        ("rate", [100 * b["rate"] for b in bins]),
                        ("ci_low", [100 * b["ci95"][0] for b in bins]),
                        ("ci_high", [100 * b["ci95"][1] for b in bins]),
                    ):
                        rec.log(
                            f"{base}/{key}",
                            rr.LineStrips2D([list(zip(x, ys, strict=True))]),
                            static=True,
                        )
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
