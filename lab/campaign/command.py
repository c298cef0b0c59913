"""``lab campaign``: load and check everything, run on Ray, write and print the summary.

Exit codes: 0 every planned run has its report; 1 a run crashed or the wall budget stopped
the campaign early; 2 bad input (one ``error:`` line, nothing run); 130 interrupted (every
finished run is kept; ``--resume`` continues).
"""

from __future__ import annotations

import os
from pathlib import Path

from lab import report as rep
from lab.campaign.engine import ClusterError, run_campaign
from lab.campaign.errors import CampaignError
from lab.campaign.perturb import AXES, perturb
from lab.campaign.plan import RunSpec, plan_runs
from lab.campaign.spec import Campaign, load_campaign
from lab.campaign.store import RunStore
from lab.scenario import Scenario, ScenarioError


def build_scenarios(campaign: Campaign, runs: list[RunSpec]) -> list[Scenario]:
    """Each run's perturbed scenario, validated like a user's file (bad ones name the run)."""
    by_name = {sc.name: sc for _, sc in campaign.scenarios}
    out = []
    for run in runs:
        base = by_name[run.scenario].model_copy(update={"seed": run.seed})
        try:
            out.append(perturb(base, run.values, f"{run.scenario} (run {run.run_id})"))
        except ScenarioError as exc:
            active = {k: v for k, v in run.values.items() if v != AXES[k].nominal}
            raise CampaignError(
                campaign.file,
                "perturbations",
                f"run {run.run_id} with {active} makes {run.scenario} invalid: "
                f"{exc.path}: {exc.problem}",
            ) from exc
    return out


def _writable(out: Path) -> None:
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CampaignError(
            out, "", f"--out: cannot create the directory ({exc.strerror})"
        ) from exc
    if not os.access(out, os.W_OK):
        raise CampaignError(out, "", "--out: the directory is not writable")


def campaign_command(
    file: Path,
    *,
    out: Path | None = None,
    address: str | None = None,
    resume: bool = False,
    workers: int | None = None,
    reuse: bool = True,
) -> int:
    """Everything ``lab campaign`` does; raises :class:`CampaignError` on bad input."""
    from lab.campaign.plots import write_plots
    from lab.campaign.progress import CampaignProgress
    from lab.campaign.rerun_log import write_campaign_recording
    from lab.campaign.summary import build_summary, print_summary

    if workers is not None and workers < 1:
        raise CampaignError(file, "", f"--workers {workers}: expected at least 1")
    if workers is not None and address:
        raise CampaignError(
            file, "", "--workers sizes a local Ray; a cluster (--address) has its own"
        )
    campaign = load_campaign(file)
    runs = plan_runs(campaign)
    scenarios = build_scenarios(campaign, runs)
    out = out if out is not None else Path("recordings") / campaign.spec.name
    _writable(out)
    store = RunStore(out)
    with CampaignProgress(len(runs)) as progress:
        try:
            cr = run_campaign(
                runs,
                scenarios,
                store,
                record=campaign.spec.record,
                address=address,
                workers=workers,
                resume=resume,
                reuse=reuse,
                max_wall_s=campaign.spec.budget.max_wall_s,
                on_result=progress,
            )
        except ClusterError as exc:
            raise CampaignError(file, "", f"--address {address}: {exc}") from exc
    summary = build_summary(campaign, runs, cr)
    plots = write_plots(summary, out / "plots")
    summary["plots"] = (
        [str(p.relative_to(out)) for p in plots] if isinstance(plots, list) else plots
    )
    summary["recording"] = write_campaign_recording(summary, out / "campaign.rrd").name
    rep.write_json_atomic(out / "campaign.json", summary)
    print_summary(summary)
    print(f"summary: {out / 'campaign.json'}")
    if cr.interrupted:
        print(f"interrupted: {summary['runs_done']} finished runs kept; run again with --resume")
        return 130
    if summary["runs_crashed"] or summary["runs_not_run"]:
        return 1
    return 0
