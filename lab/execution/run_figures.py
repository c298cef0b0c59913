"""What a physics run measured, as the report's figures: shared by the executor (a checked
plan) and the playback of a trajectory file, so both are judged by the same verdict."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lab.check.twist import GraspYawChoice
from lab.measurements import ExecutionFigures, TighteningFigures
from lab.scenario import Scenario
from lab.sim.runner import Runner
from lab.tightening import seated_advance_m


@dataclass(frozen=True)
class Measured:
    """What the phases measured outside the runner's own accounts."""

    turned: float
    advance: float
    grip_force: float
    end_error_pct: float
    end_error_m: float
    release_disturbance: float
    retimed: dict[str, float]
    grips: tuple[dict[str, float], ...] = ()
    tightening: TighteningFigures | None = None


@dataclass(frozen=True)
class GripSpan:
    """Object (angle rad, advance m) at a grip's start and end, and its peak |slip| [rad]."""

    start: tuple[float, float]
    end: tuple[float, float]
    slip: float


def grip_figures(
    grips: list[GripSpan], theta_end: float, sign: float
) -> tuple[dict[str, float], ...]:
    """Each grip's turned angle, advance and slip, and the disturbance until the next grip."""
    out = []
    for i, g in enumerate(grips):
        after = grips[i + 1].start[0] if i + 1 < len(grips) else theta_end
        out.append(
            {
                "turned_deg": math.degrees(g.end[0] - g.start[0]) * sign,
                "advance_mm": (g.end[1] - g.start[1]) * 1000.0,
                "slip_deg": math.degrees(g.slip),
                "regrasp_disturbance_deg": math.degrees(abs(after - g.end[0])),
            }
        )
    return tuple(out)


def execution_figures(
    scenario: Scenario,
    run: Runner,
    m: Measured,
    *,
    executed: bool,
    regrasps: int,
    plan_failures: tuple[str, ...] = (),
    grasp_yaw: GraspYawChoice | None = None,
) -> ExecutionFigures:
    """The runner's accounts and the phases' measurements as the report's figures.

    ``plan_failures`` are the twist check's reasons (a plan not executed), ``grasp_yaw`` its
    choice of grip; a played file has neither."""
    r = run.r
    return ExecutionFigures(
        executed=executed,
        plan_failures=plan_failures,
        target_angle_deg=float(scenario.task.turn_deg),
        turned_angle_deg=math.degrees(m.turned) * scenario.turn_sign,
        axial_advance_mm=m.advance * 1000.0,
        expected_advance_mm=seated_advance_m(scenario) * 1000.0,
        slip_deg=math.degrees(run.slip_worst),
        regrasps=regrasps,
        grip_force_commanded_n=float(scenario.grasp.force_n),
        grip_force_reached_n=m.grip_force,
        thread_coupling_error_mm=run.coupling_error * 1000.0,
        executed_end_error_pct=m.end_error_pct,
        executed_end_error_m=m.end_error_m,
        executed_min_clearance_m=min(run.clearance.values(), default=math.inf),
        clearance_by_obstacle_m=dict(run.clearance),
        obstacle_contact=bool(run.contacts),
        obstacle_contacts=tuple(sorted(run.contacts)),
        end_stop_passed=run.end_stop,
        max_object_angle_deg=math.degrees(run.max_abs_angle),
        release_disturbance_deg=math.degrees(m.release_disturbance),
        peak_joint_torque_nm=tuple(float(x) for x in run.peak_torque),
        max_joint_torque_nm=tuple(float(x) for x in r.max_torque),
        peak_joint_speed_deg_s=tuple(float(x) for x in np.degrees(run.peak_speed)),
        max_joint_speed_deg_s=tuple(float(x) for x in np.degrees(r.max_speed)),
        joint_min_deg=tuple(float(x) for x in np.degrees(run.q_min)),
        joint_max_deg=tuple(float(x) for x in np.degrees(run.q_max)),
        joint_lower_deg=tuple(float(x) for x in np.degrees(r.lower)),
        joint_upper_deg=tuple(float(x) for x in np.degrees(r.upper)),
        phase_sim_time_s=dict(run.phase_time),
        retimed=dict(m.retimed),
        grasp_yaw=None if grasp_yaw is None else grasp_yaw.as_dict(),
        grips=m.grips,
        tightening=m.tightening,
    )
