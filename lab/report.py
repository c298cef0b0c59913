"""The JSON report of one run (docs/architecture.md §Report contract, schema ``screwlab.report/1``).

Why a fixed skeleton: CI, dashboards and the regression tests read these keys, so every key of the
contract is always present. A stage that did not run leaves its figures ``null`` and says so under
``stages`` instead of inventing a number. Provenance (resolved scenario, package version, URDF
hashes, python/pybullet versions) travels with every report (docs/architecture.md §Provenance).
The report holds no clock time and no absolute paths, so the same scenario and seed give the same
report, timings aside. Files are written atomically: a temporary file in the same directory, then
``os.replace``.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
import os
import platform
import tempfile
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import lab
from lab.paths import REPO_ROOT, URDF_DIR
from lab.scenario import Scenario
from lab.tightening_verdict import tightening_block

if TYPE_CHECKING:
    from lab.demo.data import DemoSet
    from lab.execution import Execution
    from lab.stage_results import Checked, Plan, PreparedSkill, Reachability

SCHEMA = "screwlab.report/1"
#: Stage names in pipeline order (``stages`` in the report says which ran and why not).
STAGES = ("demonstrate", "learn", "world", "check", "execute", "verdict", "record")
#: ``timings_s`` keys (docs/architecture.md §Report contract); the world build counts under
#: ``execute``, the start/pre-grasp IK reachability under ``check``.
TIMING_KEYS = ("total", "demonstrate", "learn", "check", "execute", "record")

CANDIDATE_KEYS = (
    "method",
    "error_m",
    "max_error_m",
    "end_error_pct",
    "min_clearance_m",
    "within_limits",
    "collision_free",
    "feasible",
    "selected",
    "reasons",
)


def skeleton(scenario: Scenario) -> dict[str, Any]:
    """Every key of the report contract, figures ``null`` until a stage fills them in."""
    return {
        "schema": SCHEMA,
        "scenario": scenario.name,
        "seed": scenario.seed,
        "passed": False,
        "failures": [],
        "stages": {s: {"ran": False, "reason": "not reached"} for s in STAGES},
        "demonstrations": {
            "source": None,
            "reused": False,
            "approach": {"count": None, "lengths": None},
            "twist": {"count": None, "lengths": None, "outliers_removed": None},
        },
        "approach": {
            "candidates": [],
            "selected": None,
            "tie": None,
            "planned_end_error_pct": None,
            "executed_end_error_pct": None,
            "executed_min_clearance_m": None,
            "plan_reused": False,
        },
        "twist": {
            "gmm_components": None,
            "bic": None,
            "target_angle_deg": scenario.task.turn_deg,
            "turned_angle_deg": None,
            "slip_deg": None,
            "axial_advance_mm": None,
            "expected_advance_mm": scenario.expected_advance_m * 1000.0,
            "regrasps": None,
            "peak_joint_torque_nm": None,
            "peak_to_peak": {"raw": None, "mean": None, "gmr": None},
            "variance": {"raw": None, "mean": None, "gmr": None},
        },
        "reachability": {},
        "execution": None,
        "tightening": None,
        "timings_s": {k: 0.0 for k in TIMING_KEYS},
        "recording": None,
        "provenance": {},
    }


#: Pose columns of a twist, for the per-channel smoothness figures.
CHANNELS = ("x", "y", "z", "alpha", "beta", "gamma")


# -- filling the report from the stages' results --------------------------------------------------


def fill_demonstrations(
    report: dict[str, Any], demos: DemoSet, source: str, *, reused: bool
) -> None:
    """Where the demonstrations came from, how many and how long."""
    d = report["demonstrations"]
    d.update(source=source, reused=reused)
    d["approach"] = {"count": len(demos.approach), "lengths": [len(x.t) for x in demos.approach]}
    d["twist"].update(count=len(demos.twist), lengths=[len(x.t) for x in demos.twist])


def fill_skill(report: dict[str, Any], skill: PreparedSkill) -> None:
    """What the learner made of the demonstrations: outliers removed, the twist's statistics."""
    tw = skill.twist
    report["demonstrations"]["approach"]["outliers_removed"] = skill.approach_outliers
    report["demonstrations"]["twist"]["outliers_removed"] = tw.outliers_removed
    ch = skill.twist_channel
    r = report["twist"]
    r["gmm_components"] = tw.n_components
    r["bic"] = {str(k): v for k, v in sorted(tw.bic.items())}
    r["smoothness_channel"] = CHANNELS[ch]
    for measure in ("peak_to_peak", "variance"):
        src = tw.stats[measure]
        r[measure] = {k: float(np.asarray(src[k])[ch]) for k in ("raw", "mean", "gmr")}
        r[f"{measure}_by_channel"] = {
            k: dict(zip(CHANNELS, np.asarray(src[k], dtype=float).tolist(), strict=True))
            for k in ("raw", "mean", "gmr")
        }
    r["learned_turn_deg"] = float(np.degrees(tw.mean[-1, ch] - tw.mean[0, ch]))
    r["gmr_length"] = len(tw.t)


def fill_plan(report: dict[str, Any], plan: Plan) -> None:
    """The planning obstacles and one unchecked row per approach candidate."""
    a = report["approach"]
    a["planning_obstacles"] = [
        {
            "name": o.name,
            "center_m": o.center_m,
            "semi_axes_m": o.semi_axes_m,
            "exponents": o.exponents,
            "grown_by_m": o.grown_by_m,
        }
        for o in plan.obstacles
    ]
    a["candidates"] = [
        {
            "method": c.method,
            "error_m": c.error_m,
            "max_error_m": c.max_error_m,
            "end_error_pct": c.end_error_pct,
            "min_clearance_m": None,
            "within_limits": None,
            "collision_free": None,
            "feasible": None,
            "selected": False,
            "reasons": [],
            "planned_min_C": c.min_C,
            "planned_collides": c.collided,
            "duration_s": float(c.t[-1]),
        }
        for c in plan.candidates.values()
    ]


def fill_reachability(report: dict[str, Any], reach: Reachability) -> None:
    """IK of the start, pre-grasp and grasp poses."""
    report["reachability"] = {name: dataclasses.asdict(p) for name, p in reach.poses.items()}


def fill_check(report: dict[str, Any], checked: Checked) -> None:
    """Each candidate's check figures, the selection and why."""
    a, sel = report["approach"], checked.selection
    for c in a["candidates"]:
        c.update(checked.checks[c["method"]].summary())
        c["selected"] = c["method"] == sel.method
    a["selected"] = sel.method
    a["tie"] = list(sel.ties) or None
    a["selection_reasons"] = list(sel.reasons)
    if sel.method is not None:
        a["planned_end_error_pct"] = checked.checks[sel.method].end_error_pct


def fill_execution(report: dict[str, Any], execution: Execution) -> None:
    """The executed figures (approach, twist and the ``execution`` block)."""
    f, tr = execution.figures, execution.trace
    a, tw = report["approach"], report["twist"]
    a["executed_end_error_pct"] = f.executed_end_error_pct
    a["executed_min_clearance_m"] = f.executed_min_clearance_m
    tw.update(
        turned_angle_deg=f.turned_angle_deg,
        slip_deg=f.slip_deg,
        axial_advance_mm=f.axial_advance_mm,
        expected_advance_mm=f.expected_advance_mm,
        regrasps=f.regrasps,
        peak_joint_torque_nm=list(f.peak_joint_torque_nm),
    )
    ex = f.as_dict()
    ex["trace_samples"] = len(tr.sim_time)
    ex["sim_time_s"] = float(tr.sim_time[-1]) if len(tr.sim_time) else 0.0
    ex["steps"] = dict(execution.steps)
    ex["solver_iterations"] = dict(execution.solver_iterations)
    report["execution"] = ex
    report["tightening"] = tightening_block(f.tightening)


def finish(report: dict[str, Any], failures: list[str]) -> None:
    """``failures`` and ``passed``: a pass needs a verdict and no failure at all.

    A run whose verdict stage did not run is not judged, so it is not a pass either; the
    stages that did not run are named after ``failures``. Calling it again after a later
    stage failed (the recording) gives the same list plus that failure, nothing twice.
    """
    stages = report["stages"]
    out = list(failures)
    if not stages["verdict"]["ran"]:
        missing = [k for k in STAGES if k != "record" and not stages[k]["ran"]]
        out.append("not judged: stage(s) " + ", ".join(missing) + " did not run, so no verdict")
    report["failures"] = out
    report["passed"] = bool(stages["verdict"]["ran"] and not out)


def fill_timings(report: dict[str, Any], timings: Mapping[str, Any]) -> None:
    """``timings_s``: every key of :data:`TIMING_KEYS` (0 when it did not run) and the phases."""
    report["timings_s"] = {k: timings.get(k, 0.0) for k in TIMING_KEYS}
    if "execute_phases" in timings:
        report["timings_s"]["execute_phases"] = timings["execute_phases"]


def sha256_file(path: str | Path) -> str:
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 16), b""):
            h.update(block)
    return h.hexdigest()


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def provenance(scenario: Scenario, scenario_file: str | Path | None) -> dict[str, Any]:
    """Where this run came from: resolved scenario, versions, URDF and scenario file hashes."""
    urdf = {
        str(p.relative_to(URDF_DIR)): sha256_file(p)
        for p in sorted(URDF_DIR.rglob("*"))
        if p.is_file() and (p.suffix in (".urdf", ".in") or p.name.endswith(".urdf.in"))
    }
    src: dict[str, Any] | None = None
    if scenario_file is not None:
        f = Path(scenario_file).resolve()
        try:
            shown = str(f.relative_to(REPO_ROOT))
        except ValueError:
            shown = f.name
        src = {"file": shown, "sha256": sha256_file(f)}
    return {
        "package": "screwlab",
        "package_version": lab.__version__,
        "python": platform.python_version(),
        "versions": {
            d: _version(d)
            for d in ("pybullet", "numpy", "scipy", "python-fcl", "rerun-sdk", "pydantic")
        },
        "urdf_sha256": urdf,
        "scenario_source": src,
        "scenario_resolved": scenario.model_dump(mode="json"),
    }


def to_jsonable(obj: Any) -> Any:
    """Plain JSON types: numpy to Python, tuples to lists, non-finite floats to ``null``."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        obj = dataclasses.asdict(obj)
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.bool_ | bool):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating | float):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def dumps(data: Mapping[str, Any]) -> str:
    """Canonical JSON text of a report (sorted keys are not used: the contract order reads best)."""
    return json.dumps(to_jsonable(data), indent=2, allow_nan=False) + "\n"


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path``: temp file in the same dir, fsync, then rename.

    Whatever interrupts it (a full disk, a signal) leaves either the old file or the new one
    under ``path``, never half of one, and no temp file.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; a report is for everyone
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_json_atomic(path: str | Path, data: Mapping[str, Any]) -> Path:
    """Write ``data`` as JSON to ``path`` atomically (see :func:`write_text_atomic`)."""
    return write_text_atomic(path, dumps(data))


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def without_timings(report: Mapping[str, Any]) -> dict[str, Any]:
    """The report minus what may differ between identical runs (timings), for comparisons."""
    out = copy.deepcopy(dict(report))
    out.pop("timings_s", None)
    return out


def _fmt(x: Any, spec: str, unit: str = "") -> str:
    if x is None:
        return "n/a"
    return f"{x:{spec}}{unit}"


def verdict_markdown(report: Mapping[str, Any]) -> str:
    """The verdict as a short Markdown document (shown in the recording)."""
    a, tw = report["approach"], report["twist"]
    lines = [
        f"# {report['scenario']}: {'PASS' if report['passed'] else 'FAIL'}",
        "",
        f"seed {report['seed']}, selected approach: **{a['selected'] or 'none selected'}**",
        "",
        "| figure | value |",
        "|---|---|",
        f"| executed min clearance | {_fmt(a['executed_min_clearance_m'], '.4f', ' m')} |",
        f"| planned end error | {_fmt(a['planned_end_error_pct'], '.4f', ' %')} |",
        f"| executed end error | {_fmt(a['executed_end_error_pct'], '.4f', ' %')} |",
        f"| turned angle | {_fmt(tw['turned_angle_deg'], '.2f', ' deg')} "
        f"(target {_fmt(tw['target_angle_deg'], '.1f', ' deg')}) |",
        f"| axial advance | {_fmt(tw['axial_advance_mm'], '.3f', ' mm')} "
        f"(expected {_fmt(tw['expected_advance_mm'], '.3f', ' mm')}) |",
        f"| slip | {_fmt(tw['slip_deg'], '.2f', ' deg')} |",
        f"| regrasps | {_fmt(tw['regrasps'], 'd')} |",
        "",
    ]
    if report["failures"]:
        lines += ["## Failures", ""] + [f"- {f}" for f in report["failures"]] + [""]
    skipped = [
        f"- {k}: {v.get('reason')}"
        for k, v in report["stages"].items()
        if not v["ran"] and k != "record"  # the recording is where this text is shown
    ]
    if skipped:
        lines += ["## Stages that did not run", "", *skipped, ""]
    if a["candidates"]:
        lines += ["## Candidates", "", "| method | error m | clearance m | feasible | reasons |"]
        lines += ["|---|---|---|---|---|"]
        for c in a["candidates"]:
            lines.append(
                f"| {c['method']}{' (selected)' if c['selected'] else ''} "
                f"| {_fmt(c['error_m'], '.4f')} | {_fmt(c['min_clearance_m'], '.4f')} "
                f"| {'yes' if c['feasible'] else 'no'} | {'; '.join(c['reasons'])} |"
            )
    return "\n".join(lines) + "\n"


def provenance_markdown(report: Mapping[str, Any]) -> str:
    """Provenance as Markdown (versions, hashes, the resolved scenario as JSON)."""
    p = report["provenance"]
    lines = [f"# Provenance: {report['scenario']} (seed {report['seed']})", ""]
    lines.append(f"- package: {p.get('package')} {p.get('package_version')}")
    lines.append(f"- python {p.get('python')}")
    for k, v in (p.get("versions") or {}).items():
        lines.append(f"- {k} {v}")
    src = p.get("scenario_source")
    if src:
        lines.append(f"- scenario file {src['file']} sha256 {src['sha256']}")
    for k, v in (p.get("urdf_sha256") or {}).items():
        lines.append(f"- urdf {k} sha256 {v}")
    lines += ["", "```json", json.dumps(p.get("scenario_resolved"), indent=2), "```", ""]
    return "\n".join(lines)
