"""``lab run SCENARIO.yaml --trajectory FILE``: check the file, play it in physics, judge it.

Nothing is demonstrated, learned or planned: the file is read (:mod:`lab.export.formats`),
checked against the scenario it names (its hash must match), against the joint limits and the
FCL scene (:func:`lab.export.verify.check_trajectory`: a file past a limit or into an obstacle
is refused before anything moves, with the reasons), then played
(:func:`lab.execution.playback.play`) and judged by the verdict every run gets
(:func:`lab.verdict.judge`). The report has the run report's keys, the stages that did not run
say why, and a ``trajectory`` block names the file and what its check found.
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lab import report as rep
from lab.export.formats import read_trajectory
from lab.export.limits import export_limits
from lab.export.replan import ExportInputError, scenario_sha256
from lab.export.trajectory import Trajectory
from lab.export.verify import TrajectoryCheck, check_trajectory
from lab.scenario import Scenario
from lab.verdict import judge

#: Why the skill stages did not run in a trajectory run.
NOT_PLANNED = (
    "--trajectory: the file is executed as given (nothing demonstrated, learned or planned)"
)


@dataclass
class TrajectoryRun:
    """The report (as written), where it was written, the file's check and the execution."""

    report: dict[str, Any]
    json_path: Path | None
    check: TrajectoryCheck
    execution: Any

    @property
    def passed(self) -> bool:
        return bool(self.report["passed"])


def load_for(scenario: Scenario, file: str | Path) -> Trajectory:
    """Read ``file`` and make sure it was made for ``scenario`` (else one line, exit 2)."""
    traj = read_trajectory(file)
    name = Path(file).name
    if traj.scenario != scenario.name:
        raise ExportInputError(
            f"{name}: scenario: got {traj.scenario!r}; expected {scenario.name!r} (the file was "
            f"exported for another scenario)"
        )
    if traj.scenario_sha256 != scenario_sha256(scenario):
        raise ExportInputError(
            f"{name}: scenario_sha256: got {traj.scenario_sha256[:12]}…; expected "
            f"{scenario_sha256(scenario)[:12]}… (the scenario changed since the export)"
        )
    return traj


def _summary(check: TrajectoryCheck) -> dict[str, Any]:
    return {
        "peak_velocity_ratio": check.velocity_ratio.tolist(),
        "peak_acceleration_ratio": check.acceleration_ratio.tolist(),
        "min_clearance_m": check.obstacles.min_m,
        "approach_clearance_to_setup_m": check.approach_static.min_m,
        "refused": not check.accepted,
        "reasons": list(check.reasons),
    }


def run_trajectory(
    scenario: Scenario,
    traj: Trajectory,
    *,
    file: str | Path,
    scenario_file: str | Path | None = None,
    out_dir: str | Path | None = None,
) -> TrajectoryRun:
    """Check and play ``traj`` for ``scenario``; write ``out_dir/<name>.playback.json``."""
    from lab.execution.playback import play
    from lab.sim.client import physics_client
    from lab.sim.world import build_world

    t0 = time.perf_counter()
    report = rep.skeleton(scenario)
    report["provenance"] = rep.provenance(scenario, scenario_file)
    st = report["stages"]
    for name in ("demonstrate", "learn"):
        st[name] = {"ran": False, "reason": NOT_PLANNED}
    st["record"] = {"ran": False, "reason": "--trajectory runs are not recorded"}
    failures: list[str] = []
    execution = None
    path = Path(file)
    with contextlib.ExitStack() as held:
        client = held.enter_context(physics_client(False))
        world = held.enter_context(build_world(scenario, client))
        st["world"] = {"ran": True}
        check = check_trajectory(scenario, traj, export_limits(scenario), tuple(world.geometry))
        st["check"] = {"ran": True}
        if not check.accepted:
            failures += [f"trajectory refused: {r}" for r in check.reasons]
            st["execute"] = {"ran": False, "reason": "the trajectory file was refused"}
            st["verdict"] = {"ran": True}
        else:
            execution = play(scenario, world, traj)
            rep.fill_execution(report, execution)
            st["execute"] = {"ran": True}
            failures += judge(scenario, execution.figures).failures
            st["verdict"] = {"ran": True}
    report["trajectory"] = {
        "file": path.name,
        "sha256": rep.sha256_file(path) if path.is_file() else None,
        "duration_s": traj.duration,
        "samples": len(traj.t),
        "gripper_commands": len(traj.gripper),
        **_summary(check),
    }
    rep.finish(report, failures)
    rep.fill_timings(report, {"total": time.perf_counter() - t0})
    report = rep.to_jsonable(report)
    json_path = None
    if out_dir is not None:
        json_path = rep.write_json_atomic(Path(out_dir) / f"{scenario.name}.playback.json", report)
    return TrajectoryRun(report, json_path, check, execution)
