"""Scenario schema and loader: every key of a scenario file, its unit, range, default and meaning.

A scenario file states only what makes it that scenario; everything else comes from the defaults
here (``lab show FILE`` prints the fully resolved scenario with each value's source). The file is
read by :mod:`lab.scenario_yaml` and validated once, here, into frozen typed objects. Every number
is finite and has a range the physics and the learner can handle (each field's description says
why); cross-field rules (a faucet's end stop, ISO pitches, demonstration lengths) are checked here
too. Any problem raises :class:`ScenarioError`, which names the file, the key path, the bad value
(shortened) and what was expected, so the CLI prints one line and exits 2.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from lab import catalog
from lab.learner_needs import METHODS
from lab.models.objects import object_model
from lab.scenario_yaml import DocumentError, read_document, shorten
from lab.tightening import (
    A7_MAX_TORQUE_NM,
    DEFAULT_ANGLE_WINDOW_DEG,
    DEFAULT_TORQUE_WINDOW_SHARE,
    STOP_MARGIN_DEG,
    JointGeometry,
    joint_geometry,
    nut_factor,
    rate_nm_per_deg,
)

#: Reach check: the wrist point (A6 axis) must lie within this distance of the A2 axis point.
A2_POINT_M = np.array([0.0, 0.0, 0.340])
REACH_M = 0.800
#: From the TCP back along the tool axis to the A6 axis [m] (TCP 0.133 + flange 0.045 + 0.081).
TCP_TO_A6_M = 0.259
#: The scripted demonstrator records at most this many samples per demonstration (DTW and the
#: GMM work on all of them) and the twist learner needs at least ``MIN_TWIST_SAMPLES``.
MAX_DEMO_SAMPLES = 1000
MIN_TWIST_SAMPLES = 20
MIN_APPROACH_SAMPLES = 10
#: A DMP rollout integrates until its phase has decayed to 1e-8 (``DMP.settle_time``:
#: tau ln(1e8) / alpha_x), one Python step per dt, six candidates per run; the defaults take
#: 23 000 steps, this bound about 9x that (seconds, not the hours 1e-4 s steps of a 30 s
#: approach with a slow phase would take).
MAX_ROLLOUT_STEPS = 200_000
#: A sensor glitch keeps 2 samples off both ends and needs a slot of 6 samples (lab.demo.noise).
GLITCH_EDGE_SAMPLES = 6


class ScenarioError(ValueError):
    """Bad scenario input: ``file: key.path: problem (got value; expected ...)``."""

    def __init__(self, file: str | Path, path: str, problem: str) -> None:
        self.file = str(file)
        self.path = path
        self.problem = problem
        where = f"{self.file}: {path}" if path else self.file
        super().__init__(f"{where}: {problem}")

    def __reduce__(self) -> tuple:
        # An exception is unpickled as ``cls(*args)``; these take three (process pools).
        return type(self), (self.file, self.path, self.problem)


class _Problem(ValueError):
    """A cross-field error raised inside a validator, with the key path it concerns (relative
    to the model that raised it) and the ``got ...; expected ...`` text."""

    def __init__(self, path: str, problem: str) -> None:
        self.path = path
        self.problem = problem
        super().__init__(problem)

    def __reduce__(self) -> tuple:
        return type(self), (self.path, self.problem)


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def Real(lo: float, hi: float, *, open_lo: bool = False) -> Any:
    """A finite number in ``[lo, hi]`` (``(lo, hi]`` with ``open_lo``); booleans and text are
    refused, integers accepted."""
    low = {"gt": lo} if open_lo else {"ge": lo}
    return Annotated[float, Field(strict=True, le=hi, **low)]


def Whole(lo: int, hi: int) -> Any:
    """An integer in ``[lo, hi]`` (``2.0`` and ``true`` are refused)."""
    return Annotated[int, Field(strict=True, ge=lo, le=hi)]


Text = Annotated[str, Field(strict=True)]
Flag = Annotated[bool, Field(strict=True)]
#: Positions in the base frame: the arm reaches 0.8 m around A2, so 1.5 m bounds every place.
Coord = Real(-1.5, 1.5)
Position = tuple[Coord, Coord, Coord]
Angle = Real(-360.0, 360.0)
Rpy = tuple[Angle, Angle, Angle]


def _ordered(v: tuple[Any, Any]) -> tuple[Any, Any]:
    if v[0] > v[1]:
        raise ValueError(f"range [{v[0]}, {v[1]}] must have low <= high")
    return v


class Pose(_Model):
    """A pose in the robot base frame: position in m, orientation as roll-pitch-yaw in degrees."""

    position_m: Position = Field(
        description="Origin of the frame in the base frame, m, each in [-1.5, 1.5] (the arm "
        "reaches 0.8 m around A2; the reach check refuses what it cannot reach)."
    )
    rpy_deg: Rpy = Field(
        (0.0, 0.0, 0.0),
        description="Roll, pitch, yaw about the base x, y, z axes (extrinsic xyz), deg, each in "
        "[-360, 360].",
    )

    def matrix(self) -> np.ndarray:
        """``T_base_frame`` as a 4x4 homogeneous matrix."""
        from scipy.spatial.transform import Rotation  # not at import: a refusal stays quick

        T = np.eye(4)
        T[:3, :3] = Rotation.from_euler("xyz", self.rpy_deg, degrees=True).as_matrix()
        T[:3, 3] = self.position_m
        return T


_OBJECT_POSE = (
    "Object frame: origin on the rotation axis at the fixture's top face (where the thread enters "
    "it), z along the axis out of the fixture."
)


class BoltObject(_Model):
    """An ISO 4017 hex head bolt screwed into a threaded fixture."""

    kind: Literal["bolt"] = Field(description="Object kind: bolt | bottle_cap | faucet.")
    size: Literal["M20", "M24", "M30"] = Field(
        description="ISO 4017 size: sets the head (across flats, height) and the ISO 261 pitches."
    )
    material: Literal["nylon", "steel"] = Field(
        description="Sets the mass (density) and the pads' friction coefficient (lab.catalog)."
    )
    pose: Pose = Field(description=_OBJECT_POSE)


class BottleCapObject(_Model):
    """A screw cap on a bottle with a 28 mm PCO neck."""

    kind: Literal["bottle_cap"] = Field(description="Object kind: bolt | bottle_cap | faucet.")
    material: Literal["pp", "nylon"] = Field(
        "pp", description="Cap material: sets its mass and the pads' friction (lab.catalog)."
    )
    pose: Pose = Field(description=_OBJECT_POSE)


class FaucetObject(_Model):
    """A quarter-turn faucet handle (a flat tab on a stem) with a hard end stop."""

    kind: Literal["faucet"] = Field(description="Object kind: bolt | bottle_cap | faucet.")
    material: Literal["brass", "steel"] = Field(
        "brass", description="Handle material: sets its mass and the pads' friction."
    )
    pose: Pose = Field(description=_OBJECT_POSE)
    end_stop_deg: Real(0.0, 180.0, open_lo=True) = Field(
        90.0,
        description="Hard end stop from the closed position, deg, in (0, 180]; checked by the "
        "lab (PyBullet joint limits are soft). task.turn_deg may not pass it.",
    )
    friction_torque_nm: Real(0.0, 20.0) = Field(
        0.3,
        description="Valve friction resisting the turn, N m, in [0, 20] (the iiwa's A7 gives "
        "40 N m; the pads hold far less).",
    )


ObjectSpec = Annotated[BoltObject | BottleCapObject | FaucetObject, Field(discriminator="kind")]


class Thread(_Model):
    """The thread coupling rotation to axial advance (bolts and caps; a faucet has none)."""

    pitch_mm: Real(0.5, 6.0) | None = Field(
        None,
        description="Axial advance per turn, mm (advance = pitch x turn / 360). Default: the "
        "catalogue's pitch, the ISO 261 coarse pitch for a bolt (M20 2.5, M24 3, M30 3.5), "
        "2.7 mm for the 28 mm PCO cap. A bolt takes only its coarse pitch or one of its ISO 261 "
        "fine pitches; a cap any pitch in [0.5, 6].",
    )
    friction_torque_nm: Real(0.0, 20.0) = Field(
        description="Resisting torque of the thread, N m, in [0, 20] (a velocity motor's "
        "force in PyBullet); the pads must hold it by friction or slip."
    )
    hand: Literal["right", "left"] = Field(
        "right", description="right | left: which sense of turning drives the thread in."
    )


class Start(_Model):
    """Where the approach starts: TCP position (m), tool pointing down, yaw about base z (deg)."""

    position_m: Position = Field(
        description="TCP position at the start of the approach, m, base frame, each in "
        "[-1.5, 1.5] and within reach."
    )
    yaw_deg: Real(-180.0, 180.0) = Field(
        0.0, description="Tool yaw about the base z axis at the start, deg, in [-180, 180]."
    )


class Task(_Model):
    """What to do: turn by ``turn_deg`` in ``direction`` (seen from the axis tip, +z)."""

    turn_deg: Real(0.0, 1080.0, open_lo=True) = Field(
        description="How far to turn the object, deg, in (0, 1080]. Up to one full turn the "
        "demonstrator teaches it in one hand-guided motion (A7's 350 deg range wound up in "
        "the null space allows one turn); a longer turn is taught as one of several equal "
        "strokes of at most 240 deg, and the executor repeats the stroke with a regrasp "
        "between strokes. The sense is 'direction'.",
    )
    direction: Literal["cw", "ccw"] = Field(
        "cw",
        description="cw | ccw seen from the axis tip (+z); cw tightens a right-hand thread.",
    )
    start: Start = Field(description="Where the approach starts.")
    pregrasp_height_m: Real(0.02, 0.3) = Field(
        0.06,
        description="The approach ends this far above the grasp along the object axis, m, in "
        "[0.02, 0.3]; the descent covers the rest.",
    )
    grasp_yaw_deg: Real(-180.0, 180.0) | None = Field(
        None,
        description="Tool yaw about the object axis at the grasp, deg, in [-180, 180], or "
        "absent: the lab then chooses among the part's symmetric grips (hex flats every 60 "
        "deg, the faucet tab every 180 deg, the round cap any yaw) the one that leaves A7 the "
        "most room for the twist. A stated yaw must put the pads on a valid grip (0 puts them "
        "on two hex flats); the lab grips at its symmetric equivalent that fits best, and the "
        "report says which yaw was used and why.",
    )


class Grasp(_Model):
    """Grip by friction: force per pad (the gripper's 20-235 N range)."""

    force_n: Real(20.0, 235.0) = Field(
        100.0,
        description="Grip force per pad, N, in [20, 235] (the 2F-85's range). The pads hold "
        "the turn by Coulomb friction: too little for the thread's torque and they slip.",
    )
    close_speed_m_s: Real(0.02, 0.15) = Field(
        0.05, description="Finger closing speed, m/s, in [0.02, 0.15] (the 2F-85's range)."
    )


class Obstacle(_Model):
    """An obstacle: an ellipsoid or a box-like superquadric, placed and rotated anywhere."""

    name: Annotated[str, Field(strict=True, pattern=r"^[A-Za-z0-9_-]+$", max_length=32)] = Field(
        description="Unique name, 1-32 of A-Z a-z 0-9 _ - (names its body and recording entity)."
    )
    shape: Literal["ellipsoid", "superquadric"] = Field(
        description="ellipsoid | superquadric (box-like with exponents > 1)."
    )
    position_m: Position = Field(description="Centre in the base frame, m, each in [-1.5, 1.5].")
    rpy_deg: Rpy = Field(
        (0.0, 0.0, 0.0), description="Orientation (extrinsic xyz), deg, each in [-360, 360]."
    )
    semi_axes_m: tuple[Real(0.005, 1.0), Real(0.005, 1.0), Real(0.005, 1.0)] = Field(
        description="Semi-axes along the obstacle's own x, y, z, m, each in [0.005, 1]."
    )
    exponents: tuple[Whole(1, 10), Whole(1, 10), Whole(1, 10)] = Field(
        (1, 1, 1),
        description="Superquadric exponents n (|x/a|^(2n) + ... = 1), integers in [1, 10]; 1 is "
        "an ellipsoid, 10 already a box with rounded edges, and (x/a)^(2n) stays finite for "
        "every point of the workspace.",
    )

    @model_validator(mode="after")
    def _exponents(self) -> Obstacle:
        if self.shape == "ellipsoid" and self.exponents != (1, 1, 1):
            raise _Problem(
                "exponents",
                f"got {list(self.exponents)}; expected [1, 1, 1] for an ellipsoid "
                "(or shape: superquadric)",
            )
        return self

    def matrix(self) -> np.ndarray:
        return Pose(position_m=self.position_m, rpy_deg=self.rpy_deg).matrix()


def _samples(duration_s: float, period_s: float) -> int:
    """Samples of a demonstration of this duration (as ``lab.demo.demonstrator`` counts them)."""
    return max(3, round(duration_s / period_s))


class Demonstrator(_Model):
    """The scripted teleop-like 'human': counts, timing and the noise it adds (all seeded)."""

    approach_count: Whole(1, 50) = Field(1, description="Approach demonstrations, in [1, 50].")
    twist_count: Whole(2, 50) = Field(
        10, description="Twist demonstrations, in [2, 50] (the GMM needs at least two)."
    )
    sample_period_s: Real(0.02, 0.5) = Field(
        0.1,
        description="The robot's pose is logged every this many s, in [0.02, 0.5] (0.1 s in "
        f"the paper); each demonstration must give {MIN_APPROACH_SAMPLES} (approach) or "
        f"{MIN_TWIST_SAMPLES} (twist) to {MAX_DEMO_SAMPLES} samples.",
    )
    approach_duration_s: tuple[Real(1.0, 30.0), Real(1.0, 30.0)] = Field(
        (4.0, 5.0),
        description="[low, high] of an approach's duration, s, each in [1, 30] (simulated at "
        "120 Hz, so the bound keeps a run's demonstrations to minutes).",
    )
    twist_duration_s: tuple[Real(1.0, 30.0), Real(1.0, 30.0)] = Field(
        (7.5, 9.3),
        description="[low, high] of a twist's duration, s, each in [1, 30] (75..93 samples at "
        "10 Hz).",
    )
    speed_variation: Real(0.0, 0.9) = Field(
        0.3,
        description="Relative RMS of the uneven speed profile, in [0, 0.9] (the hand never "
        "reverses).",
    )
    hesitations: tuple[Whole(0, 5), Whole(0, 5)] = Field(
        (0, 2), description="[low, high] short pauses per demonstration, integers in [0, 5]."
    )
    route_deviation_m: Real(0.0, 0.05) = Field(
        0.008,
        description="Largest smooth route difference between demonstrations, m, in [0, 0.05].",
    )
    tremor_amplitude_mm: tuple[Real(0.0, 5.0), Real(0.0, 5.0)] = Field(
        (0.2, 1.0),
        description="[low, high] physiological tremor amplitude, mm, each in [0, 5].",
    )
    tremor_band_hz: tuple[Real(0.5, 30.0), Real(0.5, 30.0)] = Field(
        (6.0, 12.0),
        description="[low, high] tremor frequency band, Hz, each in [0.5, 30] (the physics grid, "
        "100 to 120 Hz, resolves up to 50 Hz).",
    )
    drift_mm: Real(0.0, 20.0) = Field(
        1.0, description="Largest slow drift over one demonstration, mm, in [0, 20]."
    )
    glitches: tuple[Whole(0, 10), Whole(0, 10)] = Field(
        (1, 3),
        description="[low, high] sensor glitches (singular points) per demonstration, integers "
        f"in [0, 10]; each needs {GLITCH_EDGE_SAMPLES} samples of its own.",
    )
    glitch_size_mm: tuple[Real(0.0, 50.0), Real(0.0, 50.0)] = Field(
        (5.0, 15.0), description="[low, high] size of a glitch, mm, each in [0, 50]."
    )
    teach_offset_m: tuple[Real(-0.1, 0.1), Real(-0.1, 0.1), Real(-0.1, 0.1)] = Field(
        (0.02, -0.03, 0.0),
        description="The demonstrations are taught on a copy of the task shifted by this, m, "
        "base frame, each in [-0.1, 0.1], so the learned skill must be generalised (paper "
        "Eq. 12, Table 1).",
    )

    _ranges = field_validator(
        "approach_duration_s",
        "twist_duration_s",
        "tremor_amplitude_mm",
        "tremor_band_hz",
        "glitch_size_mm",
        "hesitations",
        "glitches",
    )(_ordered)

    @model_validator(mode="after")
    def _lengths(self) -> Demonstrator:
        period = self.sample_period_s
        for key, (lo, hi), least in (
            ("approach_duration_s", self.approach_duration_s, MIN_APPROACH_SAMPLES),
            ("twist_duration_s", self.twist_duration_s, MIN_TWIST_SAMPLES),
        ):
            if _samples(lo, period) < least:
                raise _Problem(
                    f"{key}[0]",
                    f"got {lo} s, {_samples(lo, period)} samples at {period} s; expected at "
                    f"least {least} samples (>= {least * period:g} s or a shorter period)",
                )
            if _samples(hi, period) > MAX_DEMO_SAMPLES:
                raise _Problem(
                    f"{key}[1]",
                    f"got {hi} s, {_samples(hi, period)} samples at {period} s; expected at "
                    f"most {MAX_DEMO_SAMPLES} samples (<= {MAX_DEMO_SAMPLES * period:g} s)",
                )
        fewest = min(
            _samples(self.approach_duration_s[0], period),
            _samples(self.twist_duration_s[0], period),
        )
        fit = (fewest - GLITCH_EDGE_SAMPLES) // GLITCH_EDGE_SAMPLES
        if self.glitches[1] > fit:
            raise _Problem(
                "glitches[1]",
                f"got {self.glitches[1]}; expected at most {fit} isolated glitches in the "
                f"shortest demonstration ({fewest} samples)",
            )
        return self


class DMPSettings(_Model):
    """The approach DMP (paper Eq. 5): basis, stiffness, phase decay, integration step, form."""

    n_basis: Whole(2, 500) = Field(
        50, description="Gaussian basis functions of the forcing term, in [2, 500]."
    )
    K: Real(1.0, 1e4) = Field(
        1050.0,
        description="Spring stiffness (1/s^2 before the time scaling; D = 2 sqrt(K)), in "
        "[1, 1e4]: the spring is integrated exactly, but the potential fields' coupling is "
        "explicit, and a stiffer spring needs a smaller dt to follow it.",
    )
    alpha_x: Real(0.5, 20.0) = Field(
        4.0,
        description="Decay of the canonical phase x (x' = -alpha_x x / tau), in [0.5, 20]; "
        "larger squeezes the basis centres towards x = 0.",
    )
    dt: Real(5e-4, 0.005) = Field(
        0.001,
        description="Integration step of the DMP rollouts, s, in [0.0005, 0.005]. A rollout "
        "runs until the phase decays to 1e-8, tau ln(1e8) / alpha_x, with tau the approach's "
        f"duration: at most {MAX_ROLLOUT_STEPS} steps of dt.",
    )
    form: Literal["pastor", "ijspeert"] = Field(
        "pastor", description="pastor (paper Eq. 5) | ijspeert (the original forcing term)."
    )


_GAIN = "in (0, 1000]"


class PointStaticParams(_Model):
    """Field 1: static point potential U = eta/2 (1/p - 1/p0)^2 inside p0 (Table 2)."""

    p0: Real(0.005, 1.0) = Field(0.1, description="Influence radius, m, in [0.005, 1].")
    eta: Real(0.0, 1000.0, open_lo=True) = Field(1.0, description=f"Gain, m^3/s^2, {_GAIN}.")


class PointDynamicParams(_Model):
    """Field 2: dynamic point potential U = lam (-cos theta)^beta |v| / p (Table 2)."""

    lam: Real(0.0, 1000.0, open_lo=True) = Field(0.2, description=f"Gain, {_GAIN}.")
    beta: Real(1.0, 10.0) = Field(
        2.0, description="Exponent of -cos(theta), in [1, 10] (below 1 its gradient is infinite)."
    )


class SteeringParams(_Model):
    """Field 3: steering angle phi = gamma R v varphi exp(-beta varphi) (Table 2)."""

    gamma: Real(0.0, 1000.0, open_lo=True) = Field(20.0, description=f"Gain, {_GAIN}.")
    beta: Real(0.0, 20.0, open_lo=True) = Field(
        3.0, description="Decay with the angle to the obstacle, 1/rad, in (0, 20]."
    )


class VolumeStaticParams(_Model):
    """Field 4: static volume potential U = A exp(-eta C) / C (Table 2)."""

    A: Real(0.0, 1000.0, open_lo=True) = Field(10.0, description=f"Gain, {_GAIN}.")
    eta: Real(0.0, 100.0, open_lo=True) = Field(
        1.0, description="Decay with the isopotential C, in (0, 100]."
    )


class VolumeDynamicParams(_Model):
    """Field 5: dynamic volume potential U = lam (-cos)^beta |v| / C^eta (Table 2)."""

    lam: Real(0.0, 1000.0, open_lo=True) = Field(10.0, description=f"Gain, {_GAIN}.")
    beta: Real(1.0, 10.0) = Field(
        2.0, description="Exponent of -cos, in [1, 10] (below 1 its gradient is infinite)."
    )
    eta: Real(0.0, 5.0, open_lo=True) = Field(
        0.5, description="Exponent of the isopotential C, in (0, 5] (C^-eta near the surface)."
    )


class Potentials(_Model):
    """Hyperparameters of the five fields; the defaults are the paper's Table 2."""

    point_static: PointStaticParams = Field(
        PointStaticParams(), description="Field 1, the static point potential."
    )
    point_dynamic: PointDynamicParams = Field(
        PointDynamicParams(), description="Field 2, the dynamic point potential."
    )
    steering: SteeringParams = Field(SteeringParams(), description="Field 3, the steering angle.")
    volume_static: VolumeStaticParams = Field(
        VolumeStaticParams(), description="Field 4, the static volume potential."
    )
    volume_dynamic: VolumeDynamicParams = Field(
        VolumeDynamicParams(), description="Field 5, the dynamic volume potential."
    )

    def as_dicts(self) -> dict[str, dict[str, float]]:
        return {k: dict(getattr(self, k).model_dump()) for k in type(self).model_fields}


class TwistSettings(_Model):
    """The twist learner: common length, BIC scan, DTW window."""

    length: Whole(10, MAX_DEMO_SAMPLES) | None = Field(
        None,
        description="Common length L the demonstrations are cut to, samples, in [10, "
        f"{MAX_DEMO_SAMPLES}] and at most the shortest twist demonstration; null: the shortest "
        "demonstration.",
    )
    k_max: Whole(1, 20) = Field(
        8, description="Largest number of GMM components of the BIC scan, in [1, 20]."
    )
    dtw_window: Whole(1, MAX_DEMO_SAMPLES) | None = Field(
        None,
        description=f"Sakoe-Chiba window of the DTW alignment, samples, in [1, "
        f"{MAX_DEMO_SAMPLES}]; null: no window.",
    )


class Learner(_Model):
    """How the skills are learned: the approach DMP, its potential fields, the twist GMM/GMR."""

    dmp: DMPSettings = Field(DMPSettings(), description="The approach DMP.")
    potentials: Potentials = Field(Potentials(), description="The paper's Table 2.")
    twist: TwistSettings = Field(TwistSettings(), description="The twist learner.")
    obstacle_inflation_m: Real(0.0, 0.3) = Field(
        0.10,
        description="Radius of the tool column about the tool axis, m, in [0, 0.3]: the "
        "potential fields steer the TCP point, so the planner grows every obstacle sideways by "
        "this much and down by the column's height to the wrist (docs/method.md, obstacle "
        "inflation; the gripper body's corners are 78 mm off the axis, links 6 and 7 60 mm, "
        "plus the 10 mm clearance margin and 12 mm slack). FCL then checks the real shapes.",
    )


class Checks(_Model):
    """Margins of the candidate checks."""

    clearance_margin_m: Real(0.0, 0.2) = Field(
        0.01,
        description="Least distance of the robot and the held object to every obstacle, m, in "
        "[0, 0.2].",
    )
    joint_margin_deg: Real(0.0, 30.0) = Field(
        2.0, description="Kept inside every joint limit, deg, in [0, 30]."
    )
    ik_tolerance_m: Real(1e-6, 0.01) = Field(
        1e-4,
        description="IK position tolerance, m, in [1e-6, 0.01] (below 1e-6 the solver's float "
        "noise decides).",
    )
    waypoints: Whole(10, 5000) = Field(
        200, description="Waypoints at which a candidate path is checked, in [10, 5000]."
    )
    speed_fraction: Real(0.1, 1.0) = Field(
        0.8,
        description="Share of each joint's data-sheet speed, and of its acceleration limit "
        "(docs/export.md), that an exported trajectory may reach, in [0.1, 1]: the margin for "
        "a real controller's tracking overshoot (the planner and the executor time their own "
        "moves to the same default share, lab.check.limits.SPEED_FRACTION).",
    )


class Expect(_Model):
    """Thresholds the verdict and the scenario's regression test use."""

    passed: Flag = Field(
        True,
        description="Whether the run must pass; false for a scenario that must fail (its "
        "regression test then asserts the reason).",
    )
    turned_angle_tol_deg: Real(0.0, 90.0, open_lo=True) = Field(
        3.0, description="Turned angle within this of task.turn_deg, deg, in (0, 90]."
    )
    advance_tol_mm: Real(0.0, 10.0, open_lo=True) = Field(
        0.1, description="Axial advance within this of pitch x turn / 360, mm, in (0, 10]."
    )
    slip_max_deg: Real(0.0, 360.0, open_lo=True) = Field(
        2.0, description="Largest slip between the pads and the object, deg, in (0, 360]."
    )
    end_error_max_pct: Real(0.0, 100.0, open_lo=True) = Field(
        0.1,
        description="Largest executed approach end error, % of the approach length, in (0, 100].",
    )
    min_clearance_m: Real(0.0, 0.5) | None = Field(
        None,
        description="Least executed clearance to the obstacles, m, in [0, 0.5]; null: "
        "checks.clearance_margin_m.",
    )
    selected_method: (
        Literal[METHODS]  # type: ignore[valid-type]
        | None
    ) = Field(None, description="Pin the selected approach method; null: any feasible one.")
    regrasps: Whole(0, 20) | None = Field(
        None, description="Exact number of regrasps, in [0, 20]; null: not checked."
    )
    plain_dmp_collides: Flag | None = Field(
        None,
        description="true: the unobstructed DMP path must be flagged as colliding; null: not "
        "checked.",
    )


_TIGHTEN = "tightening strategies (torque, torque_angle)"


class Tightening(_Model):
    """How the joint is tightened and judged: the stop rule, the seat, the joint's stiffness.

    ``angle`` turns by ``task.turn_deg`` as the learned twist does; ``torque`` stops when A7's
    torque sensor reads the target torque; ``torque_angle`` turns to the snug torque, then by
    ``final_angle_deg``. The learned twist is the motion; the stop is decided every control
    step from the measured torque. Model and limits: docs/tightening.md.
    """

    strategy: Literal["angle", "torque", "torque_angle"] = Field(
        "angle",
        description="angle | torque | torque_angle: stop at task.turn_deg (the learned turn), "
        "at target_torque_nm, or at final_angle_deg past the snug torque.",
    )
    target_torque_nm: Real(0.0, 100.0, open_lo=True) | None = Field(
        None,
        description="Target torque, N m, in (0, 100] and at most A7's 40 N m (the wrist turns "
        "the part). The stop torque of 'torque'; the nominal final torque of 'torque_angle', "
        "which a joint class is scaled by. Required for both, and for a joint class.",
    )
    torque_window_nm: tuple[Real(0.0, 100.0), Real(0.0, 100.0)] | None = Field(
        None,
        description="[low, high] the final torque must lie in, N m, each in [0, 100]; null: "
        "target +-10 % for 'torque'. Required for 'torque_angle'.",
    )
    snug_torque_nm: Real(0.0, 100.0, open_lo=True) | None = Field(
        None,
        description="Snug torque, N m, in (0, 100]: the angle where the measured torque first "
        "reaches it is the snug point. Above thread.friction_torque_nm (the running torque) "
        "and below the target. Required for 'torque_angle'; for 'torque' it only marks the "
        "snug point (null: 25 % of the target, at least 1.5 x the running torque).",
    )
    final_angle_deg: Real(0.0, 1080.0, open_lo=True) | None = Field(
        None,
        description="Angle past the snug point to stop at, deg, in (0, 1080]. Required for "
        "'torque_angle'.",
    )
    angle_window_deg: tuple[Real(0.0, 1080.0), Real(0.0, 1080.0)] | None = Field(
        None,
        description="[low, high] the final angle past the snug point must lie in, deg; null: "
        "final_angle_deg +-3 for 'torque_angle', not checked for 'torque'.",
    )
    joint: Literal["hard", "soft"] | None = Field(
        None,
        description="ISO 5393 joint class: hard (10 % to 100 % of the target within 30 deg) "
        "or soft (over 324 deg); or state joint_rate_nm_per_deg instead. One of the two is "
        "required once the joint seats.",
    )
    joint_rate_nm_per_deg: Real(0.0, 10.0, open_lo=True) | None = Field(
        None,
        description="Torque rise past the seat, N m per deg, in (0, 10]; instead of 'joint'.",
    )
    seat_deg: Real(0.0, 1080.0, open_lo=True) | None = Field(
        None,
        description="Turn from the start (task sense) at which the head or the cap meets the "
        "fixture face, deg, in (0, 1080]; or state seat_advance_mm instead. Required for the "
        "tightening strategies; with 'angle' the joint seats only when one is stated.",
    )
    seat_advance_mm: Real(0.0, 100.0, open_lo=True) | None = Field(
        None,
        description="Axial travel from the start until the head meets the face, mm, in "
        "(0, 100]; instead of seat_deg (seat_deg = 360 x advance / pitch).",
    )
    nut_factor: Real(0.05, 0.5) | None = Field(
        None,
        description="K of T = K F d, in [0.05, 0.5] (about 0.2 dry steel); null: from "
        "thread_friction and head_friction (ISO 16047).",
    )
    thread_friction: Real(0.02, 0.6) = Field(
        0.14,
        description="Friction coefficient in the thread flanks, in [0.02, 0.6] (0.14: "
        "phosphated steel, lightly oiled).",
    )
    head_friction: Real(0.02, 0.6) = Field(
        0.14,
        description="Friction coefficient under the head (or the cap on its lip), in [0.02, 0.6].",
    )

    @model_validator(mode="after")
    def _own(self) -> Tightening:
        for key in ("torque_window_nm", "angle_window_deg"):
            v = getattr(self, key)
            if v is not None and not v[0] < v[1]:
                raise _Problem(key, f"got {list(v)}; expected low < high")
        if self.joint is not None and self.joint_rate_nm_per_deg is not None:
            raise _Problem(
                "joint_rate_nm_per_deg",
                f"got {self.joint_rate_nm_per_deg:g} and joint {self.joint}; expected one of "
                "the two (a class or a rate)",
            )
        if self.seat_deg is not None and self.seat_advance_mm is not None:
            raise _Problem(
                "seat_advance_mm",
                f"got {self.seat_advance_mm:g} and seat_deg {self.seat_deg:g}; expected one of "
                "the two",
            )
        t = self.target_torque_nm
        if t is not None and t > A7_MAX_TORQUE_NM:
            raise _Problem(
                "target_torque_nm",
                f"got {t:g}; expected at most {A7_MAX_TORQUE_NM:g} N m, A7's data-sheet torque "
                "(the wrist turns the part, so a larger target is never reached)",
            )
        tight = self.strategy != "angle"
        needed = {
            "target_torque_nm": tight or self.joint is not None,
            "torque_window_nm": self.strategy == "torque_angle",
            "snug_torque_nm": self.strategy == "torque_angle",
            "final_angle_deg": self.strategy == "torque_angle",
        }
        for key, need in needed.items():
            if need and getattr(self, key) is None:
                why = f"strategy {self.strategy}" if tight else "a joint class"
                raise _Problem(key, f"got none; expected a value for {why}")
        if tight and self.seat_deg is None and self.seat_advance_mm is None:
            raise _Problem(
                "seat_deg",
                f"got none; expected seat_deg or seat_advance_mm for strategy {self.strategy} "
                "(where the head meets the face)",
            )
        seats = self.seat_deg is not None or self.seat_advance_mm is not None
        if seats and self.joint is None and self.joint_rate_nm_per_deg is None:
            raise _Problem(
                "joint",
                "got none; expected a class (hard | soft) or joint_rate_nm_per_deg for a joint "
                "that seats",
            )
        if t is not None and self.snug_torque_nm is not None and not self.snug_torque_nm < t:
            raise _Problem(
                "snug_torque_nm",
                f"got {self.snug_torque_nm:g}; expected less than target_torque_nm {t:g}",
            )
        return self

    # Derived figures (one definition, used by the physics, the stop and the verdict).
    def seat_angle_deg(self, pitch_m: float) -> float | None:
        """Where the joint seats, deg from the start in the task's sense (None: never)."""
        if self.seat_deg is not None:
            return float(self.seat_deg)
        if self.seat_advance_mm is None or pitch_m <= 0.0:
            return None
        return 360.0 * self.seat_advance_mm / (pitch_m * 1000.0)

    def rate_nm_per_deg(self) -> float:
        """Torque rise past the seat [N m/deg] (the stated rate or the class's)."""
        return rate_nm_per_deg(self.joint, self.joint_rate_nm_per_deg, self.target_torque_nm)

    def snug_nm(self, prevailing_nm: float) -> float:
        """The snug torque: stated, else 25 % of the target, at least 1.5 x the running torque
        (A7's sensor reads the running torque plus the wrist's own friction and inertia)."""
        if self.snug_torque_nm is not None:
            return float(self.snug_torque_nm)
        return max(0.25 * (self.target_torque_nm or 0.0), 1.5 * prevailing_nm)

    def torque_window(self) -> tuple[float, float] | None:
        if self.torque_window_nm is not None:
            return (float(self.torque_window_nm[0]), float(self.torque_window_nm[1]))
        if self.strategy == "torque" and self.target_torque_nm is not None:
            share = DEFAULT_TORQUE_WINDOW_SHARE
            return (self.target_torque_nm * (1 - share), self.target_torque_nm * (1 + share))
        return None

    def angle_window(self) -> tuple[float, float] | None:
        if self.angle_window_deg is not None:
            return (float(self.angle_window_deg[0]), float(self.angle_window_deg[1]))
        if self.strategy == "torque_angle" and self.final_angle_deg is not None:
            half = DEFAULT_ANGLE_WINDOW_DEG
            return (self.final_angle_deg - half, self.final_angle_deg + half)
        return None

    def k_and_geometry(self, scenario: Scenario) -> tuple[float, JointGeometry]:
        """The nut factor K (stated or from the frictions) and the joint's geometry."""
        obj = scenario.object
        geo = joint_geometry(obj.kind, getattr(obj, "size", None), scenario.pitch_m)
        k = self.nut_factor
        if k is None:
            k = nut_factor(geo, self.thread_friction, self.head_friction)
        return float(k), geo


class Scenario(_Model):
    """One validated scenario file."""

    name: Annotated[str, Field(strict=True, pattern=r"^[a-z0-9_]+$", max_length=64)] = Field(
        description="1-64 of a-z 0-9 _: names the report (NAME.json) and the recording "
        "(NAME.rrd), so it must be a file name everywhere."
    )
    description: Annotated[str, Field(strict=True, max_length=200)] = Field(
        "", description="One line for `lab list` and the report, at most 200 characters."
    )
    seed: Whole(0, 2**32 - 1) = Field(
        description="Seeds the run's only random generator, an integer in [0, 2^32 - 1]."
    )
    object: ObjectSpec = Field(description="The object to turn; 'kind' selects its keys.")
    thread: Thread | None = Field(
        None,
        description="The thread: required for a bolt or a cap (at least friction_torque_nm), "
        "absent for a faucet.",
    )
    task: Task = Field(description="What to do.")
    grasp: Grasp = Field(Grasp(), description="How hard and how fast to grip.")
    obstacles: tuple[Obstacle, ...] = Field(
        (), max_length=20, description="Obstacles in the workspace, at most 20."
    )
    demonstrator: Demonstrator = Field(
        Demonstrator(), description="The scripted demonstrator (all noise from the seed)."
    )
    learner: Learner = Field(Learner(), description="How the skills are learned.")
    checks: Checks = Field(Checks(), description="Margins of the candidate checks.")
    expect: Expect = Field(
        Expect(), description="What the verdict and the regression test require."
    )
    tightening: Tightening | None = Field(
        None,
        description="How the joint is tightened and judged (strategy, seat, stiffness, "
        "torque and angle windows); null: turn by task.turn_deg, nothing seats.",
    )

    @model_validator(mode="before")
    @classmethod
    def _catalogue_pitch(cls, data: Any) -> Any:
        """An unstated ``thread.pitch_mm`` is the catalogue's (the bolt size's coarse pitch)."""
        if not isinstance(data, dict):
            return data
        thread, obj = data.get("thread"), data.get("object")
        if not (isinstance(thread, dict) and isinstance(obj, dict)):
            return data
        if thread.get("pitch_mm") is not None:
            return data
        pitch = catalogue_pitch_mm(obj.get("kind"), obj.get("size"))
        if pitch is None:
            return data
        return {**data, "thread": {**thread, "pitch_mm": pitch}}

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        kind = self.object.kind
        if kind in ("bolt", "bottle_cap") and self.thread is None:
            raise _Problem(
                "thread",
                f"got none; expected a 'thread' block for a {kind} (at least "
                "friction_torque_nm; pitch_mm defaults to the catalogue's)",
            )
        if isinstance(self.object, FaucetObject):
            if self.thread is not None:
                raise _Problem(
                    "thread",
                    "got a 'thread' block; expected none (a faucet turns without a thread)",
                )
            stop = self.object.end_stop_deg
            if self.task.turn_deg > stop:
                raise _Problem(
                    "task.turn_deg",
                    f"got {self.task.turn_deg:g}; expected at most object.end_stop_deg "
                    f"{stop:g} (the turn passes the end stop)",
                )
        if isinstance(self.object, BoltObject) and self.thread is not None:
            allowed = iso_pitches_mm(self.object.size)
            if round(self.thread.pitch_mm or 0.0, 6) not in allowed:
                listed = ", ".join(f"{p:g}" for p in allowed)
                raise _Problem(
                    "thread.pitch_mm",
                    f"got {self.thread.pitch_mm:g}; expected an ISO 261 pitch of {self.object.size}"
                    f": {listed} (coarse first)",
                )
        self._check_grasp_yaw()
        self._check_obstacle_names()
        self._check_twist_length()
        self._check_rollout_steps()
        self._check_tightening()
        return self

    def _check_tightening(self) -> None:
        """A tightening needs a thread driven in, and room in the learned turn for its stop."""
        t = self.tightening
        if t is None:
            return
        if self.thread is None:
            raise _Problem(
                "tightening",
                f"got a 'tightening' block; expected none for a {self.object.kind} (no thread "
                "to seat)",
            )
        seat = t.seat_angle_deg(self.pitch_m)
        if seat is None:
            return
        if self.expected_advance_m >= 0.0:
            raise _Problem(
                "task.direction",
                f"got {self.task.direction} with a {self.thread.hand}-hand thread; expected the "
                "sense that drives the thread in, for a joint that seats",
            )
        prevailing = self.thread.friction_torque_nm
        where = "seat_deg" if t.seat_deg is not None else "seat_advance_mm"
        if t.strategy == "angle":
            return
        if not seat < self.task.turn_deg:
            raise _Problem(
                f"tightening.{where}",
                f"got a seat at {seat:g} deg; expected less than task.turn_deg "
                f"{self.task.turn_deg:g} (the head meets the face within the learned turn)",
            )
        rate = t.rate_nm_per_deg()
        snug = t.snug_nm(prevailing)
        if not snug > prevailing:
            raise _Problem(
                "tightening.snug_torque_nm",
                f"got {snug:g}; expected more than thread.friction_torque_nm {prevailing:g} "
                "(the running torque would read as snug before the head seats)",
            )
        target = float(t.target_torque_nm or 0.0)
        if t.strategy == "torque":
            stop = seat + max(target - prevailing, 0.0) / rate
        else:
            hi = t.angle_window()
            stop = seat + (snug - prevailing) / rate + max(t.final_angle_deg or 0.0, hi[1])
        if stop + STOP_MARGIN_DEG > self.task.turn_deg:
            raise _Problem(
                "task.turn_deg",
                f"got {self.task.turn_deg:g}; expected at least {stop + STOP_MARGIN_DEG:.0f} "
                f"deg: the {t.strategy} stop is planned at {stop:.0f} deg (seat {seat:g} deg, "
                f"{rate:.4g} N m/deg), and the learned turn must outlast it by "
                f"{STOP_MARGIN_DEG:g} deg",
            )

    def _check_rollout_steps(self) -> None:
        dmp, tau = self.learner.dmp, self.demonstrator.approach_duration_s[1]
        steps = round(tau * math.log(1e8) / dmp.alpha_x / dmp.dt)
        if steps > MAX_ROLLOUT_STEPS:
            raise _Problem(
                "learner.dmp.dt",
                f"got {dmp.dt:g}; expected a rollout of at most {MAX_ROLLOUT_STEPS} steps "
                f"(demonstrator.approach_duration_s[1] {tau:g} s x ln(1e8) / alpha_x "
                f"{dmp.alpha_x:g} / dt = {steps}): a larger dt or alpha_x, or a shorter approach",
            )

    def _check_grasp_yaw(self) -> None:
        yaw = self.task.grasp_yaw_deg
        problem = None if yaw is None else object_model(self).grip_yaw_problem(yaw)
        if problem is not None:
            raise _Problem("task.grasp_yaw_deg", f"got {yaw:g}; expected {problem}")

    def _check_obstacle_names(self) -> None:
        first: dict[str, int] = {}
        for i, o in enumerate(self.obstacles):
            if o.name in first:
                raise _Problem(
                    f"obstacles[{i}].name",
                    f"got {shorten(o.name)} again; expected a name not used by "
                    f"obstacles[{first[o.name]}]",
                )
            first[o.name] = i

    def _check_twist_length(self) -> None:
        length = self.learner.twist.length
        d = self.demonstrator
        shortest = _samples(d.twist_duration_s[0], d.sample_period_s)
        if length is not None and length > shortest:
            raise _Problem(
                "learner.twist.length",
                f"got {length}; expected at most {shortest}, the samples of the shortest twist "
                "demonstration (demonstrator.twist_duration_s[0] / sample_period_s)",
            )

    # Derived quantities every stage needs (kept here so there is one definition).
    @property
    def pitch_m(self) -> float:
        if self.thread is None or self.thread.pitch_mm is None:
            return 0.0
        return self.thread.pitch_mm / 1000.0

    @property
    def turn_sign(self) -> float:
        """+1 for a rotation about +z (ccw seen from +z), -1 for cw."""
        return 1.0 if self.task.direction == "ccw" else -1.0

    @property
    def expected_advance_m(self) -> float:
        """Signed advance along the object's +z for the full turn (tightening is negative)."""
        if self.thread is None:
            return 0.0
        hand = 1.0 if self.thread.hand == "right" else -1.0
        return hand * self.turn_sign * self.pitch_m * self.task.turn_deg / 360.0

    @property
    def grip_height_m(self) -> float:
        return object_model(self).grip_height_m(self.expected_advance_m)

    @property
    def nominal_grasp_yaw_deg(self) -> float:
        """The grasp yaw the poses use: the stated one, else 0 (a valid grip of every kind).

        The executor grips at its symmetric equivalent that leaves A7 the most room
        (``lab.check.twist.plan_twist``); the demonstrator teaches from that same grip.
        """
        yaw = self.task.grasp_yaw_deg
        return 0.0 if yaw is None else float(yaw)

    def T_base_object(self) -> np.ndarray:
        return self.object.pose.matrix()

    def T_base_grasp(self) -> np.ndarray:
        """TCP pose at the grasp: on the axis at grip height, tool z along -axis, grasp yaw."""
        from scipy.spatial.transform import Rotation

        T_obj = self.T_base_object()
        T = np.eye(4)
        T[:3, :3] = (
            Rotation.from_euler("z", self.nominal_grasp_yaw_deg, degrees=True)
            * Rotation.from_quat([1.0, 0.0, 0.0, 0.0])
        ).as_matrix()
        T[2, 3] = self.grip_height_m
        return T_obj @ T

    def T_base_pregrasp(self) -> np.ndarray:
        """Approach goal: above the grasp along the object's axis by ``pregrasp_height_m``."""
        T = self.T_base_grasp().copy()
        T[:3, 3] += self.T_base_object()[:3, 2] * self.task.pregrasp_height_m
        return T

    def T_base_start(self) -> np.ndarray:
        from scipy.spatial.transform import Rotation

        T = np.eye(4)
        T[:3, :3] = (
            Rotation.from_euler("z", self.task.start.yaw_deg, degrees=True)
            * Rotation.from_quat([1.0, 0.0, 0.0, 0.0])
        ).as_matrix()
        T[:3, 3] = self.task.start.position_m
        return T


def iso_pitches_mm(size: str) -> tuple[float, ...]:
    """The pitches a bolt of ``size`` may have, mm: the ISO 261 coarse pitch, then the fine."""
    spec = catalog.BOLTS[size]
    return tuple(round(p * 1000.0, 6) for p in (spec.pitch, *spec.fine_pitches))


def catalogue_pitch_mm(kind: Any, size: Any) -> float | None:
    """The default pitch of an object, mm (None when the kind or size is unknown or has none)."""
    if kind == "bolt" and isinstance(size, str) and size in catalog.BOLTS:
        return round(catalog.BOLTS[size].pitch * 1000.0, 6)
    if kind == "bottle_cap":
        return round(catalog.CAP_PITCH_M * 1000.0, 6)
    return None


def _object_axis(rpy_deg: tuple[float, float, float]) -> np.ndarray:
    """The object's z axis in the base frame: column 3 of Rz(yaw) Ry(pitch) Rx(roll)."""
    a, b, c = np.radians(rpy_deg)
    x, y, z = math.sin(b) * math.cos(a), -math.sin(a), math.cos(b) * math.cos(a)
    return np.array([math.cos(c) * x - math.sin(c) * y, math.sin(c) * x + math.cos(c) * y, z])


def _reach_problem(tcp_m: np.ndarray, tool_z: np.ndarray) -> str | None:
    wrist = tcp_m - tool_z * TCP_TO_A6_M
    d = float(np.linalg.norm(wrist - A2_POINT_M))
    if d > REACH_M:
        return f"wrist point {d:.3f} m from the A2 axis (reach {REACH_M} m)"
    if tcp_m[2] < 0.0:
        return "below the robot's mounting plane (z < 0)"
    return None


def _reach_checks(sc: Scenario) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(key, TCP position, tool z axis) of the pre-grasp and the start, without SciPy: the
    pre-grasp is on the object axis at grip height plus ``pregrasp_height_m``, tool z along
    -axis; at the start the tool points down. (Same poses as ``T_base_pregrasp`` and
    ``T_base_start``; SciPy's import alone takes longer than a refusal may.)"""
    axis = _object_axis(sc.object.pose.rpy_deg)
    pregrasp = np.asarray(sc.object.pose.position_m) + axis * (
        sc.grip_height_m + sc.task.pregrasp_height_m
    )
    return [
        ("object.pose", pregrasp, -axis),
        ("task.start.position_m", np.asarray(sc.task.start.position_m), np.array([0, 0, -1.0])),
    ]


_TAGS = ("bolt", "bottle_cap", "faucet")


def _format_loc(loc: tuple[Any, ...]) -> str:
    parts: list[str] = []
    for item in loc:
        if isinstance(item, int):
            parts.append(f"[{item}]")
        elif item in _TAGS and parts and parts[-1] == "object":
            continue  # pydantic's discriminator tag, not a key the user wrote
        else:
            parts.append(("." if parts else "") + str(item))
    return "".join(parts)


def _join(path: str, sub: str) -> str:
    if not sub:
        return path
    if not path:
        return sub
    return path + sub if sub.startswith("[") else f"{path}.{sub}"


def _lookup(data: Any, loc: tuple[Any, ...]) -> tuple[bool, Any]:
    cur = data
    for item in loc:
        if (isinstance(cur, dict) and item in cur) or (
            isinstance(cur, list) and isinstance(item, int) and item < len(cur)
        ):
            cur = cur[item]
        elif item in _TAGS:
            continue
        else:
            return False, None
    return True, cur


def _expected(msg: str) -> str:
    """Pydantic's 'Input should be ...' as the 'expected ...' half of a message."""
    msg = msg.removeprefix("Value error, ").removeprefix("Input should be ")
    msg = msg.replace("String should have at most", "at most").replace(
        "Tuple should have at most", "at most"
    )
    msg = re.sub(r"a valid dictionary or instance of \w+", "a mapping of keys", msg)
    msg = msg.replace("a valid tuple", "a list").replace("a valid list", "a list")
    return msg[0].lower() + msg[1:] if msg else msg


def _error_from_validation(file: str | Path, data: Any, exc: ValidationError) -> ScenarioError:
    err = exc.errors(include_url=False)[0]
    loc = tuple(err["loc"])
    path = _format_loc(loc)
    kind = err["type"]
    cause = (err.get("ctx") or {}).get("error")
    if isinstance(cause, _Problem):
        return ScenarioError(file, _join(path, cause.path), cause.problem)
    found, value = _lookup(data, loc)
    if kind == "missing":
        return ScenarioError(file, path, "required key is missing")
    if kind == "extra_forbidden":
        return ScenarioError(file, path, "unknown key (a typo?)")
    if kind == "union_tag_invalid":
        inp = err.get("input")
        got = inp.get("kind") if isinstance(inp, dict) else None
        tags = (err.get("ctx") or {}).get("expected_tags", "")
        return ScenarioError(
            file, path + ".kind", f"got unknown object kind {shorten(got)}; expected {tags}"
        )
    if kind == "union_tag_not_found":
        return ScenarioError(file, path + ".kind", "required key is missing")
    if kind in ("float_type", "int_type", "bool_type") and isinstance(
        value if found else err.get("input"), bool | str
    ):
        what = {"float_type": "a number", "int_type": "an integer", "bool_type": "true or false"}
        shown = shorten(value if found else err.get("input"))
        return ScenarioError(file, path, f"got {shown}; expected {what[kind]}")
    shown = shorten(value if found else err.get("input"))
    return ScenarioError(file, path, f"got {shown}; expected {_expected(err['msg'])}")


def parse_scenario(data: Any, file: str | Path = "<scenario>") -> Scenario:
    """Validate already-parsed YAML data; raises :class:`ScenarioError`."""
    if not isinstance(data, dict):
        raise ScenarioError(
            file, "", f"got {type(data).__name__}; expected a mapping at the top level"
        )
    try:
        sc = Scenario.model_validate(data)
    except ValidationError as exc:
        raise _error_from_validation(file, data, exc) from None
    for key, tcp, tool_z in _reach_checks(sc):
        problem = _reach_problem(tcp, tool_z)
        if problem:
            raise ScenarioError(file, key, f"pose outside the robot's reach: {problem}")
    return sc


def read_scenario_data(path: str | Path, seed: int | None = None) -> Any:
    """The file's data as written (``seed`` replacing the file's), before validation."""
    try:
        data = read_document(path)
    except DocumentError as exc:
        raise ScenarioError(path, exc.key_path, exc.problem) from None
    if seed is not None and isinstance(data, dict):
        data = {**data, "seed": seed}
    return data


def load_scenario(path: str | Path, seed: int | None = None) -> Scenario:
    """Read, parse and validate a scenario YAML file (``seed`` overrides the file's seed)."""
    path = Path(path)
    return parse_scenario(read_scenario_data(path, seed), path)
