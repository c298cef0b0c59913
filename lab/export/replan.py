"""Re-plan the run an export is made from, and refuse a report the re-plan does not reproduce.

Why re-plan instead of reading the report: a report holds figures, not the joint paths. It does
hold the resolved scenario and the seed (its provenance, docs/architecture.md §Provenance), and
the same scenario and seed give the same plan, so the plan is made again
(:func:`lab.pipeline.checked_plan`) and compared with what the report says: every candidate's
check figures, the selection, the regrasps, the robot's URDF hashes. Any difference means the
report came from other code or another robot, and exporting it would export something that was
never verified.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lab import report as rep
from lab.check.checker import CandidateCheck
from lab.check.twist import TwistPlan
from lab.report import sha256_file
from lab.scenario import Scenario, ScenarioError, load_scenario, parse_scenario
from lab.sim.objects import BodyGeometry


class ExportInputError(ValueError):
    """Bad input to ``lab export`` or a report the re-plan does not reproduce (exit 2)."""


def scenario_sha256(scenario: Scenario) -> str:
    """SHA-256 of the resolved scenario (canonical JSON): what every export file names."""
    text = json.dumps(scenario.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True, eq=False)
class Source:
    """What the export is made from: the scenario, and the report when one was given."""

    scenario: Scenario
    file: Path
    report: dict[str, Any] | None
    report_sha256: str | None


def _report_scenario(path: Path, data: Any) -> Scenario:
    if not isinstance(data, dict) or data.get("schema") != rep.SCHEMA:
        got = data.get("schema") if isinstance(data, dict) else type(data).__name__
        raise ExportInputError(f"{path.name}: schema: got {got!r}; expected {rep.SCHEMA}")
    resolved = (data.get("provenance") or {}).get("scenario_resolved")
    if not isinstance(resolved, dict):
        raise ExportInputError(
            f"{path.name}: provenance.scenario_resolved: missing; expected the resolved scenario"
        )
    try:
        return parse_scenario(resolved, f"{path.name}: provenance.scenario_resolved")
    except ScenarioError as exc:
        raise ExportInputError(str(exc)) from None


def load_source(path: str | Path, seed: int | None = None) -> Source:
    """A REPORT.json (a passed run) or a SCENARIO.yaml (``seed`` replacing its seed); bad
    input raises one line."""
    path = Path(path)
    if not path.is_file():
        raise ExportInputError(f"{path}: no such file")
    if path.suffix == ".json":
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ExportInputError(
                f"{path.name}: got unreadable JSON ({exc}); expected a report"
            ) from None
        sc = _report_scenario(path, data)
        here = rep.provenance(sc, None)["urdf_sha256"]
        if (data.get("provenance") or {}).get("urdf_sha256") != here:
            raise ExportInputError(
                f"{path.name}: provenance.urdf_sha256: differs from this lab's URDFs; expected "
                "a report made with the same robot and object models"
            )
        if data.get("passed") is not True:
            fails = data.get("failures") or ["no verdict"]
            more = f" and {len(fails) - 1} more" if len(fails) > 1 else ""
            raise ExportInputError(
                f"{path.name}: passed: got {data.get('passed')!r}; expected a run that passed "
                f"(only a verified skill is exported; it failed: {str(fails[0])[:100]}{more})"
            )
        return Source(sc, path, data, sha256_file(path))
    if path.suffix in (".yaml", ".yml"):
        return Source(load_scenario(path, seed=seed), path, None, None)
    raise ExportInputError(
        f"{path}: got a {path.suffix or 'nameless'} file; expected REPORT.json or SCENARIO.yaml"
    )


@dataclass(frozen=True, eq=False)
class Replanned:
    """The checked approach, the twist plan and the world's collision shapes of a re-plan."""

    scenario: Scenario
    approach: CandidateCheck
    twist: TwistPlan
    geometry: tuple[BodyGeometry, ...]
    object_angle: float
    #: The re-plan's candidate rows as a report has them (what a report is compared with).
    candidates: tuple[dict[str, Any], ...] = ()


def mismatch(
    source: Source, candidates: list[Any], selected: str | None, regrasps: int
) -> str | None:
    """What differs between the re-plan and the report (None: nothing)."""
    r = source.report
    assert r is not None
    a = r.get("approach") or {}
    if a.get("selected") != selected:
        return f"approach.selected: got {a.get('selected')!r}; the re-plan selects {selected!r}"
    mine = {c["method"]: c for c in candidates}
    for c in a.get("candidates") or []:
        m = mine.get(c.get("method"))
        if m is None:
            return f"approach.candidates: the re-plan has no {c.get('method')!r}"
        for k, v in m.items():
            if c.get(k) != v:
                return (
                    f"approach.candidates[{c['method']}].{k}: got {c.get(k)!r}; the re-plan "
                    f"gives {v!r}"
                )
    tw = (r.get("twist") or {}).get("regrasps")
    if tw != regrasps:
        return f"twist.regrasps: got {tw!r}; the re-plan gives {regrasps}"
    return None


def replan(source: Source) -> Replanned:
    """Re-plan ``source`` (candidates, selection, twist check) and check it against its report."""
    from lab.pipeline import StageFailed, checked_plan, checked_twist

    sc = source.scenario
    try:
        with checked_plan(sc) as (results, world, ik):
            assert results.checked is not None and results.plan is not None
            assert results.skill is not None
            method = results.checked.selection.method
            if method is None:
                raise ExportInputError(
                    f"{source.file.name}: no feasible approach to export: "
                    + "; ".join(results.checked.selection.reasons[1:3])
                )
            ck = results.checked.checks[method]
            angle = world.object_angle()
            twist = checked_twist(results, world, ik)
            report = rep.skeleton(sc)
            rep.fill_plan(report, results.plan)
            rep.fill_check(report, results.checked)
            geometry = tuple(results.world_geometry)
    except StageFailed as exc:
        raise ExportInputError(f"{source.file.name}: cannot re-plan: {exc}") from None
    cands = rep.to_jsonable(report["approach"]["candidates"])
    if source.report is not None:
        why = mismatch(source, cands, method, twist.regrasps)
        if why is not None:
            raise ExportInputError(
                f"{source.file.name}: the re-plan does not reproduce the report: {why}"
            )
    if not twist.executable:
        raise ExportInputError(
            f"{source.file.name}: the twist plan is not executable: {'; '.join(twist.failures)}"
        )
    return Replanned(sc, ck, twist, geometry, angle, tuple(cands))
