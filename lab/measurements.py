"""What an execution measured: the figures the verdict judges and the trace the recorder draws.

Plain data (dataclasses of floats, tuples and NumPy arrays; no PyBullet, no execution code), so
the verdict, the report and the recorder import it without starting a simulator. It lives
outside ``lab/execution/`` because importing a module of a package runs the package's
``__init__``. SI units inside; the few figures that the report shows in other units say so in
their name (``_deg``, ``_mm``, ``_pct``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

#: Phase labels in execution order; ``Trace.phase`` holds indices into this tuple.
PHASES: tuple[str, ...] = (
    "approach",
    "settle",
    "descend",
    "close",
    "twist",
    "release",
    "turn_back",
    "regrip",
    "retract",
)


@dataclass(frozen=True)
class TighteningFigures:
    """How the joint was tightened (``scenario.tightening``), measured, with what it is judged by.

    Angles are in the task's sense from the start of the run [deg]; ``snug_angle_deg`` is the
    tool's (A7's) angle where the measured torque first reached ``snug_torque_nm`` and
    ``final_angle_deg`` how far the tool turned past it until the stop. Torques [N m] are A7's
    joint torque sensor (``*_torque_nm``) and the thread's own reaction (``thread_*``, the
    simulation's reference). ``clamp_force_n`` is the physics' (the seated joint's elongation),
    ``clamp_force_from_torque_n`` what the nut factor makes of the final measured torque.
    ``trace_*`` is the torque-angle curve of the tightening grip(s), one sample per control step.
    """

    strategy: str
    target_torque_nm: float | None
    torque_window_nm: tuple[float, float] | None
    angle_window_deg: tuple[float, float] | None
    snug_torque_nm: float
    seat_deg: float | None
    rate_nm_per_deg: float | None
    nut_factor: float
    diameter_mm: float
    prevailing_torque_nm: float
    seated: bool
    snug_angle_deg: float | None
    final_angle_deg: float | None
    final_torque_nm: float
    final_thread_torque_nm: float
    peak_torque_nm: float
    measured_rate_nm_per_deg: float | None
    clamp_force_n: float
    clamp_force_from_torque_n: float
    stopped_by: str
    coulomb_bound_nm: float
    #: Friction plus form, ``F (mu w + 2 c)`` (lab.models.grip_hold): what the pads hold.
    grip_hold_nm: float
    grip_slip_deg: float
    slip_max_deg: float
    trace_angle_deg: np.ndarray = field(default_factory=lambda: np.zeros(0))
    trace_torque_nm: np.ndarray = field(default_factory=lambda: np.zeros(0))
    trace_thread_torque_nm: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def tightens(self) -> bool:
        """True for the strategies that stop on the measured torque."""
        return self.strategy != "angle"


@dataclass(frozen=True)
class ExecutionFigures:
    """Everything measured in the physics run, in the report's units.

    ``turned_angle_deg`` is the object joint's rotation counted positive in the task's sense
    (``task.direction``); ``axial_advance_mm`` and ``expected_advance_mm`` are signed along the
    object's +z (tightening a right-hand thread is negative). Joint arrays are over A1..A7.
    ``slip_deg`` is the worst grip's peak |slip| (each grip is judged on its own, ``grips``
    lists them all).
    """

    executed: bool
    plan_failures: tuple[str, ...]
    target_angle_deg: float
    turned_angle_deg: float
    axial_advance_mm: float
    expected_advance_mm: float
    slip_deg: float
    regrasps: int
    grip_force_commanded_n: float
    grip_force_reached_n: float
    thread_coupling_error_mm: float
    executed_end_error_pct: float
    executed_end_error_m: float
    executed_min_clearance_m: float
    clearance_by_obstacle_m: dict[str, float]
    obstacle_contact: bool
    obstacle_contacts: tuple[str, ...]
    end_stop_passed: bool
    max_object_angle_deg: float
    release_disturbance_deg: float
    peak_joint_torque_nm: tuple[float, ...]
    max_joint_torque_nm: tuple[float, ...]
    peak_joint_speed_deg_s: tuple[float, ...]
    max_joint_speed_deg_s: tuple[float, ...]
    joint_min_deg: tuple[float, ...]
    joint_max_deg: tuple[float, ...]
    joint_lower_deg: tuple[float, ...]
    joint_upper_deg: tuple[float, ...]
    phase_sim_time_s: dict[str, float] = field(default_factory=dict)
    #: Every commanded move, checked against the data sheet's joint speeds (with the
    #: executor's speed fraction) before it is executed: executed / planned duration, in
    #: execution order (``approach``, ``descend``, ``twist``, ``turn_back`` the largest over
    #: the regrasps, ``retract``). The approach is always scaled (its peak set to the
    #: fraction, faster or slower than planned); the others are only slowed, 1.0 where they
    #: fitted as planned (> 1: that phase was retimed by this factor).
    retimed: dict[str, float] = field(default_factory=dict)
    #: The first grip's yaw and why it was chosen (``lab.check.twist.GraspYawChoice.as_dict``).
    grasp_yaw: dict[str, object] | None = None
    #: One entry per grip, in order: ``turned_deg`` (task sense) and ``advance_mm`` (signed
    #: along +z) of the object while gripped, ``slip_deg`` (peak |slip| of the grip) and
    #: ``regrasp_disturbance_deg`` (|object turn| from the grip's end to the next grip's
    #: start, or to the end of the run after the last).
    grips: tuple[dict[str, float], ...] = ()
    #: The tightening's figures (``scenario.tightening``), or None; reported as its own block.
    tightening: TighteningFigures | None = None

    def as_dict(self) -> dict[str, object]:
        """JSON-ready dict: infinities (no obstacle) become ``None``; without ``tightening``
        (the report's own ``tightening`` block)."""
        out = asdict(self)
        out.pop("tightening")

        def clean(v: object) -> object:
            if isinstance(v, float) and not math.isfinite(v):
                return None
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            if isinstance(v, tuple | list):
                return [clean(x) for x in v]
            return v

        return {k: clean(v) for k, v in out.items()}


@dataclass(frozen=True)
class Trace:
    """States sampled every ``sample_every`` physics steps of the execution, for the recorder.

    Shapes (k = number of samples): ``sim_time (k,)`` s from the start of the execution;
    ``q (k,7)`` rad arm joints; ``fingers (k,2)`` m finger joints (0 = closed);
    ``tcp_pos (k,3)`` m and ``tcp_xyzw (k,4)`` TCP pose in the base frame;
    ``object_angle (k,)`` rad and ``object_advance (k,)`` m of the object's joints (from the
    start of the execution); ``slip (k,)`` rad, gripper rotation about the object axis minus
    object rotation accumulated over the current gripped phase (0 when not gripping);
    ``joint_torque (k,7)`` Nm applied motor torques; ``grip_force (k,)`` N mean normal force
    per pad on the object; ``clearance (k,)`` m to the nearest obstacle (``inf`` without
    obstacles); ``phase (k,)`` int indices into ``phases``.
    """

    sim_time: np.ndarray
    q: np.ndarray
    fingers: np.ndarray
    tcp_pos: np.ndarray
    tcp_xyzw: np.ndarray
    object_angle: np.ndarray
    object_advance: np.ndarray
    slip: np.ndarray
    joint_torque: np.ndarray
    grip_force: np.ndarray
    clearance: np.ndarray
    phase: np.ndarray
    phases: tuple[str, ...] = PHASES
