"""Play a trajectory file in physics: exactly its joint positions at its times, and its
gripper commands; nothing demonstrated, learned or re-planned.

Why its own module: the executor (``lab.execution.executor``) closes loops a file cannot (it
settles until at rest, corrects the stroke for the measured slip); a file is open-loop, so
what must be shown is that the open-loop file, as written, does the job. The arm follows the
file's positions (cubic Hermite between its samples, ``Trajectory.at``) with its velocities as
feed-forward, through the runner's position motors at the data-sheet torques. The fingers do
what the gripper commands say, the way a force-limited gripper does: ``close`` runs them in at
the commanded speed capped at the commanded force until both pads touch the part and stall,
then squeezes (the executor's close); ``open`` drives them to the commanded width. Everything
is measured by the same runner and put into the same figures
(``lab.measurements.ExecutionFigures``), so the verdict (:func:`lab.verdict.judge`) judges the
file like a run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from lab.execution import phases
from lab.execution.executor import Execution
from lab.execution.run_figures import GripSpan, Measured, execution_figures, grip_figures
from lab.measurements import PHASES
from lab.scenario import Scenario
from lab.sim.runner import Runner, place_robot
from lab.sim.world import World

if TYPE_CHECKING:
    from lab.export.trajectory import Trajectory

#: Phases that run with the contact solver's iterations (as the executor's do).
CONTACT_PHASES = frozenset({"close", "twist", "release", "turn_back", "regrip", "retract"})


@dataclass(frozen=True)
class _FilePlan:
    """The execution's plan for a file: none was checked here, so no plan failures, and the
    regrasps the file commands."""

    regrasps: int
    failures: tuple[str, ...] = ()


class _Gripper:
    """The gripper's own controller: force-limited close with a stall check, then squeeze."""

    def __init__(self, run: Runner) -> None:
        self.run = run
        self.closing = False
        self.squeezing = False
        self.stalled = 0
        self.forces: list[float] = []

    def command(self, event: Any) -> None:
        run = self.run
        if event.action == "close":
            run.command_fingers_velocity(-event.speed_m_s, event.force_n)
            self.closing, self.squeezing, self.stalled = True, False, 0
            self.force_n = event.force_n
            self.forces = []
        else:
            run.refresh_pad_contacts()
            run.command_fingers_position(0.5 * event.width_m, event.force_n, event.speed_m_s)
            self.closing = self.squeezing = False

    def after_step(self) -> None:
        if not self.closing:
            return
        run = self.run
        if self.squeezing:
            self.forces.append(0.5 * sum(run.pad_forces()))
            return
        if run.world.steps % phases.CLOSE_CHECK_EVERY:
            return
        left, right = run.pad_forces()
        v = run.finger_speeds()
        still = left > 0 and right > 0 and max(abs(x) for x in v) < 1e-3
        self.stalled = self.stalled + 1 if still else 0
        if self.stalled >= 3:
            run.command_fingers_velocity(phases.SQUEEZE_VELOCITY_M_S, self.force_n)
            self.squeezing = True

    def reached_force(self) -> float:
        """Mean pad force over the second half of the squeeze so far (0: never squeezed)."""
        f = self.forces
        return float(np.mean(f[len(f) // 2 :])) if f else 0.0


def _indices(marks: np.ndarray, times: np.ndarray) -> np.ndarray:
    return np.searchsorted(marks, times + 1e-9, side="right") - 1


def play(scenario: Scenario, world: World, traj: Trajectory, *, sample_every: int = 8) -> Execution:
    """Play ``traj`` in ``world`` (freshly built for ``scenario``) and measure what happened."""
    r = world.robot
    opens = [e for e in traj.gripper if e.action == "open"]
    opening = 0.5 * opens[0].width_m if opens else r.finger_stroke
    place_robot(world, traj.q[0], opening)
    world.set_solver_iterations(phases.FREE_SOLVER_ITERATIONS)
    run = Runner(world, sample_every=sample_every)
    grip = _Gripper(run)
    y0, _ = r.tcp_pose()
    n = math.ceil(traj.duration / run.dt)
    times = run.dt * np.arange(1, n + 1)
    Q, V = traj.at(times)
    Q, V = Q.tolist(), V.tolist()
    phase_of = _indices(np.array([p.time_s for p in traj.phases]), times - run.dt)
    event_of = _indices(np.array([e.time_s for e in traj.gripper]), times - run.dt)
    names = [p.phase for p in traj.phases]
    goal = scenario.T_base_pregrasp()[:3, 3]
    end_error_m = math.nan
    forces: list[float] = []
    grips: list[GripSpan] = []
    start: tuple[float, float] | None = None
    theta_release = world.object_angle()
    current, event = -2, -1
    for i in range(n):
        k = max(int(phase_of[i]), 0)
        if k != current:
            prev = names[current] if current >= 0 else None
            name = names[k]
            if prev in ("close", "regrip"):
                forces.append(grip.reached_force())
            if prev == "settle" or (prev == "approach" and name != "settle"):
                end_error_m = float(np.linalg.norm(goal - r.tcp_pose()[0]))
            if prev == "twist" and run.grip is not None:
                slip = run.end_grip()
                assert start is not None
                grips.append(GripSpan(start, (world.object_angle(), world.object_advance()), slip))
            if name == "retract" and prev != "retract":
                theta_release = world.object_angle()
            iters = (
                phases.CONTACT_SOLVER_ITERATIONS
                if name in CONTACT_PHASES
                else phases.FREE_SOLVER_ITERATIONS
            )
            run.begin(name if name in PHASES else "approach", iters)
            if name == "twist":
                run.start_grip()
                start = (world.object_angle(), world.object_advance())
            current = k
        if event_of[i] != event:
            event = int(event_of[i])
            if event >= 0:
                grip.command(traj.gripper[event])
        run.command_arm(Q[i], V[i])
        run.step()
        grip.after_step()
    if run.grip is not None:
        slip = run.end_grip()
        assert start is not None
        grips.append(GripSpan(start, (world.object_angle(), world.object_advance()), slip))
    run.finish()
    theta_end = world.object_angle()
    length = float(np.linalg.norm(goal - y0))
    measured = Measured(
        turned=theta_end - run.theta_start,
        advance=world.object_advance() - run.adv_start,
        grip_force=min(forces) if forces else 0.0,
        end_error_pct=100.0 * end_error_m / length if length > 0 else math.nan,
        end_error_m=end_error_m,
        release_disturbance=abs(theta_end - theta_release),
        retimed={},
        grips=grip_figures(grips, theta_end, scenario.turn_sign),
    )
    plan = _FilePlan(regrasps=max(len(forces) - 1, 0))
    figures = execution_figures(scenario, run, measured, executed=True, regrasps=plan.regrasps)
    return Execution(
        figures=figures,
        trace=run.trace(),
        twist_plan=plan,  # type: ignore[arg-type]
        wall_s=dict(run.phase_wall),
        steps=dict(run.phase_steps),
        solver_iterations=dict(run.solver_iterations),
        physics_wall_s=dict(run.physics_wall),
    )
