"""The JSON report of one run (DESIGN.md section 8, schema ``screwlab.report/1``).

Why a fixed skeleton: CI, dashboards and the regression tests read these keys, so every key of the
contract is always present. A stage that did not run leaves its figures ``null`` and says so under
``stages`` instead of inventing a number. Provenance (resolved scenario, package version, URDF
hashes, python/pybullet versions) travels with every report (STYLE.md item 13). The report holds
no clock time and no absolute paths, so the same scenario and seed give the same report, timings
aside. Files are written atomically: a temporary file in the same directory, then ``os.replace``.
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
from typing import Any

import numpy as np

import lab
from lab.paths import REPO_ROOT, URDF_DIR
from lab.scenario import Scenario

SCHEMA = "screwlab.report/1"
#: Stage names in pipeline order (``stages`` in the report says which ran and why not).
STAGES = ("demonstrate", "learn", "world", "check", "execute", "verdict", "record")
#: ``timings_s`` keys (DESIGN.md section 8); the world build counts under ``execute``, the
#: start/pre-grasp IK reachability under ``check``.
TIMING_KEYS = ("total", "demonstrate", "learn", "check", "execute", "record")
METHODS = ("none", "point_static", "point_dynamic", "steering", "volume_static", "volume_dynamic")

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
        "timings_s": {k: 0.0 for k in TIMING_KEYS},
        "recording": None,
        "provenance": {},
    }


def merge(base: dict[str, Any], update: Mapping[str, Any]) -> dict[str, Any]:
    """Recursive dict update (``update`` wins); returns a new dict."""
    out = copy.deepcopy(base)
    for k, v in update.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), dict):
            out[k] = merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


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


def write_json_atomic(path: str | Path, data: Mapping[str, Any]) -> Path:
    """Write ``data`` as JSON to ``path``: temp file in the same dir, fsync, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = dumps(data)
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
