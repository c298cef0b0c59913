"""The ``lab`` command line: run scenarios, list them, write demonstrations, replay recordings.

Exit codes: 0 every scenario passed; 1 any failed (its expectations, a stage that could not run,
a report that could not be written, or a bug: one ``bug:`` line, the traceback in a ``.log``
beside the report); 2 bad input (a scenario, demonstration or recording file, or an option),
reported as one ``error: ...`` line without a traceback; 130 / 143 interrupted by Ctrl-C /
SIGTERM. All input is checked before any scenario runs, so a typo in the fifth file does not
cost four runs.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lab.scenario import Scenario, ScenarioError, load_scenario


class InputError(ValueError):
    """Bad command-line input other than a scenario file (one line, exit 2)."""


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lab", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run scenarios end to end and print a verdict table")
    run.add_argument("scenarios", nargs="+", type=Path, metavar="SCENARIO.yaml")
    run.add_argument("--out", type=Path, default=Path("recordings"), metavar="DIR")
    run.add_argument("--seed", type=int, default=None, help="override every scenario's seed")
    run.add_argument("--jobs", type=int, default=1, metavar="N", help="parallel processes")
    run.add_argument("--no-record", action="store_true", help="skip the Rerun recording")
    run.add_argument(
        "--demos",
        type=Path,
        default=None,
        metavar="DIR",
        help="demonstration files instead of the scripted demonstrator "
        "(DIR/<scenario>/ when it exists, else DIR itself)",
    )
    run.add_argument("--gui", action="store_true", help="PyBullet's window (desktop only)")
    run.add_argument(
        "--trajectory",
        type=Path,
        default=None,
        metavar="FILE",
        help="play this exported trajectory file (no demonstration, learning or re-planning)",
    )

    sub.add_parser("list", help="list the scenarios with a one-line description")

    show = sub.add_parser(
        "show", help="print a scenario fully resolved, each value with its source (file|default)"
    )
    show.add_argument("file", type=Path, metavar="SCENARIO.yaml")
    show.add_argument("--seed", type=int, default=None, help="override the scenario's seed")

    demos = sub.add_parser("demos", help="write a scenario's demonstrations to files")
    demos.add_argument("scenarios", nargs="+", type=Path, metavar="SCENARIO.yaml")
    demos.add_argument("--out", type=Path, required=True, metavar="DIR")
    demos.add_argument("--seed", type=int, default=None)
    demos.add_argument("--format", choices=("csv", "npz"), default="csv")

    replay = sub.add_parser(
        "replay", help="open a recording (or two, side by side) in the Rerun viewer"
    )
    replay.add_argument("files", type=Path, nargs="+", metavar="FILE.rrd", help="one or two")
    replay.add_argument(
        "--web", action="store_true", help="serve the web viewer (print its address) instead"
    )
    replay.add_argument(
        "--bind", default="127.0.0.1", help="address the viewer's servers listen on [127.0.0.1]"
    )
    replay.add_argument(
        "--port", type=int, default=None, help="viewer port (web: its HTTP port) [9876; web 9090]"
    )
    _add_campaign_parser(sub)
    _add_export_parser(sub)
    return p


def _add_export_parser(sub: Any) -> None:
    """``lab export``: the verified skill as a timed joint trajectory (``lab.export``)."""
    e = sub.add_parser(
        "export", help="export a verified skill as a joint trajectory for a real controller"
    )
    e.add_argument("source", type=Path, metavar="REPORT.json|SCENARIO.yaml")
    e.add_argument("--format", choices=("ros2", "csv", "json"), required=True)
    e.add_argument("--rate", type=float, default=200.0, metavar="HZ", help="sample rate [200]")
    e.add_argument("--out", type=Path, required=True, metavar="DIR")
    e.add_argument(
        "--joints",
        choices=("lbr_fri", "iiwa_ros2"),
        default="lbr_fri",
        help="joint names: lbr_fri_ros2_stack's lbr_A1.. [default] or iiwa_ros2's joint_a1..",
    )


def _export_errors() -> tuple[type[BaseException], ...]:
    from lab.export.formats import TrajectoryFileError
    from lab.export.replan import ExportInputError

    return (ExportInputError, TrajectoryFileError)


def _cmd_export(args: argparse.Namespace) -> int:
    from lab.export.command import export_command

    try:
        return export_command(
            args.source, fmt=args.format, rate_hz=args.rate, out=args.out, joints=args.joints
        )
    except _export_errors() as exc:
        raise InputError(str(exc)) from None


def _cmd_run_trajectory(args: argparse.Namespace) -> int:
    """``lab run SCENARIO.yaml --trajectory FILE``: check and play the file, judge it."""
    if len(args.scenarios) != 1 or args.jobs != 1 or args.demos is not None or args.gui:
        raise InputError(
            "--trajectory plays one file: give one scenario, no --jobs, --demos, --gui"
        )
    scenario = load_scenario(args.scenarios[0], seed=args.seed)
    _ensure_writable(args.out)
    from lab.export.run import load_for, run_trajectory

    try:
        traj = load_for(scenario, args.trajectory)
    except _export_errors() as exc:
        raise InputError(str(exc)) from None
    run = run_trajectory(
        scenario, traj, file=args.trajectory, scenario_file=args.scenarios[0], out_dir=args.out
    )
    _table([scenario.name], [run.report])
    print(f"wrote {run.json_path}", file=sys.stderr)
    return 0 if run.passed else 1


def _add_campaign_parser(sub: Any) -> None:
    """``lab campaign``: seeds x perturbations on Ray (``lab.campaign.command`` owns it)."""
    c = sub.add_parser("campaign", help="run a robustness campaign (seeds x perturbations) on Ray")
    c.add_argument("file", type=Path, metavar="CAMPAIGN.yaml")
    c.add_argument("--address", default=None, metavar="ADDR", help="an existing Ray cluster")
    c.add_argument("--out", type=Path, default=None, metavar="DIR")
    c.add_argument("--resume", action="store_true", help="skip runs whose report is complete")
    c.add_argument("--workers", type=int, default=None, metavar="N", help="local Ray CPUs")


def _cmd_campaign(args: argparse.Namespace) -> int:
    from lab.campaign.command import campaign_command
    from lab.campaign.errors import CampaignError

    try:
        return campaign_command(
            args.file, out=args.out, address=args.address, resume=args.resume, workers=args.workers
        )
    except CampaignError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


# -- run ----------------------------------------------------------------------------------------


@dataclass
class _Job:
    """One scenario run, picklable for a worker process."""

    file: Path
    seed: int | None
    out: Path
    record: bool
    demos_dir: Path | None
    gui: bool


def _ensure_writable(out: Path) -> None:
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"--out {out}: cannot create the directory ({exc.strerror})") from exc
    if not os.access(out, os.W_OK):
        raise InputError(f"--out {out}: the directory is not writable")


def _demos_dir(base: Path, scenario: Scenario) -> Path:
    """``DIR/<scenario>/`` when it exists (several scenarios, one ``--demos``), else ``DIR``."""
    sub = base / scenario.name
    return sub if sub.is_dir() else base


def _load_demos(demos_dir: Path, scenario: Scenario) -> Any:
    from lab.demo.files import load_demos

    return load_demos(_demos_dir(demos_dir, scenario), scenario)


def _demo_errors() -> tuple[type[BaseException], ...]:
    from lab.demo.files import DemoFileError

    return (DemoFileError,)


@dataclass
class _JobResult:
    """What a run hands back to the parent: the report (None: no report was written) and the
    one-line messages to print (``bugs`` point to the log with the tracebacks)."""

    report: dict[str, Any] | None
    bugs: list[str] = field(default_factory=list)
    error: str | None = None


def _run_job(job: _Job) -> _JobResult:
    """Run one scenario (in this process or a worker); the report as written."""
    from lab.pipeline import run_scenario

    scenario = load_scenario(job.file, seed=job.seed)
    demos = _load_demos(job.demos_dir, scenario) if job.demos_dir is not None else None
    source = None
    if job.demos_dir is not None:
        d = _demos_dir(job.demos_dir, scenario)
        source = "files: " + (f"{job.demos_dir.name}/{d.name}" if d != job.demos_dir else d.name)

    def on_stage(name: str, stage: str, event: str) -> None:
        _emit_event((name, stage, event))

    outcome = run_scenario(
        scenario,
        scenario_file=job.file,
        out_dir=job.out,
        record=job.record,
        demos=demos,
        demos_source=source,
        gui=job.gui,
        on_stage=on_stage,
    )
    where = f"; traceback in {outcome.log_path}" if outcome.log_path is not None else ""
    return _JobResult(outcome.report, [f"bug: {b}{where}" for b in outcome.bugs])


def _guarded_job(job: _Job) -> _JobResult:
    """:func:`_run_job` that never raises: a failure outside the stages is one line, and an
    unexpected one a bug with its traceback in ``<out>/<file stem>.log``."""
    from lab.pipeline import OutputError

    try:
        return _run_job(job)
    except (OutputError, ScenarioError, InputError, *_demo_errors()) as exc:
        return _JobResult(None, error=f"error: {exc}")
    except Exception as exc:
        log = job.out / f"{job.file.stem}.log"
        where = f"traceback in {log}"
        try:
            from lab.report import write_text_atomic

            write_text_atomic(log, traceback.format_exc())
        except OSError as write_exc:
            where = f"the traceback could not be written to {log} ({write_exc.strerror})"
        return _JobResult(
            None,
            error=f"bug: {job.file.name}: internal error: {type(exc).__name__}: {exc}; {where}",
        )


def _crashed(job: _Job, exitcode: int | None) -> _JobResult:
    """The result of a job whose worker process died (a crash in native code: a bug)."""
    return _JobResult(
        None, error=f"bug: {job.file.name}: the worker process died (exit code {exitcode})"
    )


#: Where progress events go in this process (the display, or None in a worker: the queue).
_DISPLAY: Any = None


def _emit_event(event: tuple[str, str, str]) -> None:
    """A stage event to the parent's display (over the queue from a worker, else directly)."""
    from lab.jobs import emit

    if not emit(event) and _DISPLAY is not None:
        _DISPLAY(*event)


def _run_all(jobs: list[_Job], names: list[str], n_jobs: int) -> list[_JobResult]:
    """Every job, in this process (``n_jobs`` 1) or in workers; interrupts propagate."""
    global _DISPLAY
    from lab.jobs import run_jobs
    from lab.progress import RunProgress

    with RunProgress(names) as progress:
        if n_jobs > 1:
            return run_jobs(_guarded_job, jobs, n_jobs, on_event=progress, on_crash=_crashed)
        _DISPLAY = progress
        try:
            return [_guarded_job(job) for job in jobs]
        finally:
            _DISPLAY = None


def _fmt(x: Any, scale: float = 1.0, spec: str = ".2f") -> str:
    return "-" if x is None else f"{x * scale:{spec}}"


def _table(names: list[str], reports: list[dict[str, Any] | None]) -> None:
    from rich import box
    from rich.console import Console
    from rich.table import Table

    t = Table(title="screwlab verdict", box=box.SIMPLE_HEAD, pad_edge=False)
    t.add_column("scenario", no_wrap=True, min_width=max(len(n) for n in names))
    t.add_column("selected", no_wrap=True, min_width=8)
    for col in ("clear mm", "end err %", "turned deg", "adv mm", "slip deg", "result", "time s"):
        t.add_column(col, justify="right", no_wrap=True, min_width=max(len(w) for w in col.split()))
    for name, r in zip(names, reports, strict=True):
        if r is None:
            t.add_row(name, "-", "-", "-", "-", "-", "-", "[bold red]ERROR[/]", "-")
            continue
        a, tw = r["approach"], r["twist"]
        t.add_row(
            name,
            a["selected"] or "-",
            _fmt(a["executed_min_clearance_m"], 1000.0, ".1f"),
            _fmt(a["executed_end_error_pct"], 1.0, ".4f"),
            _fmt(tw["turned_angle_deg"]),
            _fmt(tw["axial_advance_mm"], 1.0, ".3f"),
            _fmt(tw["slip_deg"]),
            "[bold green]PASS[/]" if r["passed"] else "[bold red]FAIL[/]",
            _fmt(r["timings_s"]["total"], 1.0, ".1f"),
        )
    console = Console()
    if not console.is_terminal:
        console = Console(width=160)
    console.print(t)
    for name, r in zip(names, reports, strict=True):
        for f in (r or {}).get("failures", []):
            print(f"{name}: {f}")


def _cmd_run(args: argparse.Namespace) -> int:
    if args.trajectory is not None:
        return _cmd_run_trajectory(args)
    if args.jobs < 1:
        raise InputError(f"--jobs {args.jobs}: expected at least 1")
    if args.gui and (args.jobs > 1 or len(args.scenarios) > 1):
        raise InputError("--gui opens one PyBullet window: give one scenario and --jobs 1")
    scenarios = [load_scenario(f, seed=args.seed) for f in args.scenarios]
    names = [s.name for s in scenarios]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"scenario {', '.join(dup)} given twice (its outputs would collide)")
    if args.demos is not None:
        if not args.demos.is_dir():
            raise InputError(f"--demos {args.demos}: no such directory")
        for sc in scenarios:  # check every file before running anything
            _load_demos(args.demos, sc)
    _ensure_writable(args.out)
    jobs = [
        _Job(f, args.seed, args.out, not args.no_record, args.demos, args.gui)
        for f in args.scenarios
    ]
    results = _run_all(jobs, names, min(args.jobs, len(jobs)))
    reports = [r.report for r in results]
    _table(names, reports)
    for r in results:
        for line in [*r.bugs, *([r.error] if r.error else [])]:
            print(line, file=sys.stderr)
    return 0 if all(r is not None and r["passed"] for r in reports) else 1


def _cmd_list() -> int:
    from lab.paths import SCENARIO_DIR

    for f in sorted(SCENARIO_DIR.glob("*.yaml")):
        sc = load_scenario(f)
        print(f"{sc.name:18s} {sc.description}")
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    from lab.scenario_show import resolved_yaml

    text = resolved_yaml(args.file, seed=args.seed)
    try:
        sys.stdout.write(text)
        sys.stdout.flush()
    except BrokenPipeError:  # `lab show FILE | head`: the reader has seen enough
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return 0


def _cmd_demos(args: argparse.Namespace) -> int:
    """Write each scenario's scripted demonstrations (``lab.demo.cli`` owns the command).

    Several scenarios go to ``DIR/<scenario>/``, the layout ``lab run --demos DIR`` reads.
    """
    from lab.demo.cli import OutDirError, check_out_dir, write_demos_command

    scenarios = [load_scenario(f, seed=args.seed) for f in args.scenarios]  # all checked first
    outs = [args.out / sc.name if len(scenarios) > 1 else args.out for sc in scenarios]
    for out in outs:  # every --out is checked before any demonstrator runs
        try:
            check_out_dir(out)
        except OutDirError as exc:
            raise InputError(str(exc)) from None
    code = 0
    for f, out in zip(args.scenarios, outs, strict=True):
        code = max(code, write_demos_command(f, out, fmt=args.format, seed=args.seed))
    return code


def _cmd_replay(args: argparse.Namespace) -> int:
    """Replace this process by the Rerun viewer on the recordings (``lab.replay``)."""
    from lab import replay
    from lab.record import RecordingError

    try:
        return replay.replay(args.files, web=args.web, bind=args.bind, port=args.port)
    except (RecordingError, replay.ReplayError) as exc:
        raise InputError(str(exc)) from exc


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``lab`` console script; returns the exit code.

    0 all passed, 1 a run failed, 2 bad input, 130 / 143 interrupted by Ctrl-C / SIGTERM (what
    had finished is kept; nothing that was still running leaves a file behind).
    """
    from lab.jobs import Interrupted, sigterm_interrupts

    args = _parser().parse_args(argv)
    try:
        with sigterm_interrupts():
            return _command(args)
    except (ScenarioError, InputError) as exc:  # first: a refusal imports nothing more
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except _demo_errors() as exc:  # lab.demo imports SciPy: only looked up when needed
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted (Ctrl-C): stopped; finished results are kept", file=sys.stderr)
        return 130
    except Interrupted as exc:
        print(f"interrupted ({exc}): stopped; finished results are kept", file=sys.stderr)
        return exc.exit_code


def _command(args: argparse.Namespace) -> int:
    if args.command == "list":
        return _cmd_list()
    if args.command == "run":
        return _cmd_run(args)
    if args.command == "demos":
        return _cmd_demos(args)
    if args.command == "show":
        return _cmd_show(args)
    if args.command == "campaign":
        return _cmd_campaign(args)
    if args.command == "export":
        return _cmd_export(args)
    return _cmd_replay(args)
