"""Scenario schema and loader: the only place YAML is parsed.

A scenario file is validated once, here, into frozen typed objects; every later stage gets only
its own sub-config. Any problem raises :class:`ScenarioError`, which names the file, the key path,
the bad value and what was expected, so the CLI can print it on one line and exit 2.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from scipy.spatial.transform import Rotation

from lab.models.objects import object_model

#: Reach check: the wrist point (A6 axis) must lie within this distance of the A2 axis point.
A2_POINT_M = np.array([0.0, 0.0, 0.340])
REACH_M = 0.800
#: From the TCP back along the tool axis to the A6 axis [m] (TCP 0.133 + flange 0.045 + 0.081).
TCP_TO_A6_M = 0.259


class ScenarioError(ValueError):
    """Bad scenario input: ``file: key.path: problem (got value; expected ...)``."""

    def __init__(self, file: str | Path, path: str, problem: str) -> None:
        self.file = str(file)
        self.path = path
        self.problem = problem
        where = f"{self.file}: {path}" if path else self.file
        super().__init__(f"{where}: {problem}")


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


Vec3 = tuple[float, float, float]
PositiveFloat = Annotated[float, Field(gt=0)]
FloatRange = tuple[float, float]


def _ordered_range(v: FloatRange) -> FloatRange:
    if v[0] > v[1]:
        raise ValueError(f"range [{v[0]}, {v[1]}] must have low <= high")
    return v


class Pose(_Model):
    """A pose in the robot base frame: position in m, orientation as roll-pitch-yaw in degrees."""

    position_m: Vec3
    rpy_deg: Vec3 = (0.0, 0.0, 0.0)

    def matrix(self) -> np.ndarray:
        """``T_base_frame`` as a 4x4 homogeneous matrix."""
        T = np.eye(4)
        T[:3, :3] = Rotation.from_euler("xyz", self.rpy_deg, degrees=True).as_matrix()
        T[:3, 3] = self.position_m
        return T


class BoltObject(_Model):
    """An ISO 4017 hex head bolt screwed into a threaded fixture."""

    kind: Literal["bolt"]
    size: Literal["M20", "M24", "M30"]
    material: Literal["nylon", "steel"]
    pose: Pose


class BottleCapObject(_Model):
    """A screw cap on a bottle with a 28 mm PCO neck."""

    kind: Literal["bottle_cap"]
    material: Literal["pp", "nylon"] = "pp"
    pose: Pose


class FaucetObject(_Model):
    """A quarter-turn faucet handle (a flat tab on a stem) with a hard end stop."""

    kind: Literal["faucet"]
    material: Literal["brass", "steel"] = "brass"
    pose: Pose
    end_stop_deg: Annotated[float, Field(gt=0, le=180)] = 90.0
    friction_torque_nm: Annotated[float, Field(ge=0, le=20)] = 0.3


ObjectSpec = Annotated[BoltObject | BottleCapObject | FaucetObject, Field(discriminator="kind")]


class Thread(_Model):
    """The thread coupling rotation to axial advance."""

    pitch_mm: PositiveFloat
    friction_torque_nm: Annotated[float, Field(ge=0, le=20)]
    hand: Literal["right", "left"] = "right"


class Start(_Model):
    """Where the approach starts: TCP position (m), tool pointing down, yaw about base z (deg)."""

    position_m: Vec3
    yaw_deg: float = 0.0


class Task(_Model):
    """What to do: turn by ``turn_deg`` in ``direction`` (seen from the axis tip, +z)."""

    turn_deg: float
    direction: Literal["cw", "ccw"] = "cw"
    start: Start
    pregrasp_height_m: Annotated[float, Field(ge=0.02, le=0.3)] = 0.06
    grasp_yaw_deg: float = 0.0

    @field_validator("turn_deg")
    @classmethod
    def _turn(cls, v: float) -> float:
        if v == 0 or not math.isfinite(v) or abs(v) > 1080:
            raise ValueError("turn must be nonzero, finite and at most 1080 deg")
        if v < 0:
            raise ValueError("turn must be positive; give the sense in 'direction' (cw | ccw)")
        return v


class Grasp(_Model):
    """Grip by friction: force per pad (the gripper's 20-235 N range)."""

    force_n: Annotated[float, Field(ge=20, le=235)] = 100.0
    close_speed_m_s: Annotated[float, Field(ge=0.02, le=0.15)] = 0.05


class Obstacle(_Model):
    """An obstacle: an ellipsoid or a box-like superquadric, placed and rotated anywhere."""

    name: str
    shape: Literal["ellipsoid", "superquadric"]
    position_m: Vec3
    rpy_deg: Vec3 = (0.0, 0.0, 0.0)
    semi_axes_m: tuple[PositiveFloat, PositiveFloat, PositiveFloat]
    exponents: tuple[int, int, int] = (1, 1, 1)

    @model_validator(mode="after")
    def _exponents(self) -> Obstacle:
        if any(n < 1 for n in self.exponents):
            raise ValueError("exponents must be integers >= 1 (1 = ellipsoid)")
        if self.shape == "ellipsoid" and self.exponents != (1, 1, 1):
            raise ValueError("an ellipsoid has exponents [1, 1, 1]; use shape: superquadric")
        return self

    def matrix(self) -> np.ndarray:
        return Pose(position_m=self.position_m, rpy_deg=self.rpy_deg).matrix()


class Demonstrator(_Model):
    """The scripted teleop-like 'human': counts, timing and the noise it adds (all seeded)."""

    approach_count: Annotated[int, Field(ge=1, le=50)] = 1
    twist_count: Annotated[int, Field(ge=2, le=50)] = 10
    sample_period_s: Annotated[float, Field(gt=0, le=1)] = 0.1
    approach_duration_s: FloatRange = (4.0, 5.0)
    twist_duration_s: FloatRange = (7.5, 9.3)
    speed_variation: Annotated[float, Field(ge=0, le=0.9)] = 0.3
    hesitations: tuple[int, int] = (0, 2)
    route_deviation_m: Annotated[float, Field(ge=0, le=0.05)] = 0.008
    tremor_amplitude_mm: FloatRange = (0.2, 1.0)
    tremor_band_hz: FloatRange = (6.0, 12.0)
    drift_mm: Annotated[float, Field(ge=0, le=20)] = 1.0
    glitches: tuple[int, int] = (1, 3)
    glitch_size_mm: FloatRange = (5.0, 15.0)
    #: The demonstrations are taught on a copy of the task shifted by this offset (m, base
    #: frame), so the learned skill must really be generalised (paper Eq. 12, Table 1).
    teach_offset_m: Vec3 = (0.02, -0.03, 0.0)

    _ranges = field_validator(
        "approach_duration_s",
        "twist_duration_s",
        "tremor_amplitude_mm",
        "tremor_band_hz",
        "glitch_size_mm",
        "hesitations",
        "glitches",
    )(_ordered_range)

    @field_validator("approach_duration_s", "twist_duration_s", "tremor_band_hz")
    @classmethod
    def _positive(cls, v: FloatRange) -> FloatRange:
        if v[0] <= 0:
            raise ValueError("must be > 0")
        return v


class DMPSettings(_Model):
    n_basis: Annotated[int, Field(ge=2, le=500)] = 50
    K: PositiveFloat = 1050.0
    alpha_x: PositiveFloat = 4.0
    dt: Annotated[float, Field(gt=0, le=0.05)] = 0.001
    form: Literal["pastor", "ijspeert"] = "pastor"


class PointStaticParams(_Model):
    p0: PositiveFloat = 0.1
    eta: PositiveFloat = 1.0


class PointDynamicParams(_Model):
    lam: PositiveFloat = 0.2
    beta: PositiveFloat = 2.0


class SteeringParams(_Model):
    gamma: PositiveFloat = 20.0
    beta: PositiveFloat = 3.0


class VolumeStaticParams(_Model):
    A: PositiveFloat = 10.0
    eta: PositiveFloat = 1.0


class VolumeDynamicParams(_Model):
    lam: PositiveFloat = 10.0
    beta: PositiveFloat = 2.0
    eta: PositiveFloat = 0.5


class Potentials(_Model):
    """Hyperparameters of the five fields; the defaults are the paper's Table 2."""

    point_static: PointStaticParams = PointStaticParams()
    point_dynamic: PointDynamicParams = PointDynamicParams()
    steering: SteeringParams = SteeringParams()
    volume_static: VolumeStaticParams = VolumeStaticParams()
    volume_dynamic: VolumeDynamicParams = VolumeDynamicParams()

    def as_dicts(self) -> dict[str, dict[str, float]]:
        return {k: dict(getattr(self, k).model_dump()) for k in type(self).model_fields}


class TwistSettings(_Model):
    length: Annotated[int, Field(ge=10, le=2000)] | None = None
    k_max: Annotated[int, Field(ge=1, le=20)] = 8
    dtw_window: Annotated[int, Field(ge=1)] | None = None


class Learner(_Model):
    dmp: DMPSettings = DMPSettings()
    potentials: Potentials = Potentials()
    twist: TwistSettings = TwistSettings()
    #: The potential fields act on the TCP point only, while the tool sweeps around it (the
    #: gripper body's lower corners are 78 mm from the TCP, the open fingers 52 mm): the
    #: planner grows every obstacle's semi-axes by this much (tool envelope + the 10 mm
    #: clearance margin + 12 mm slack) so that keeping the TCP outside the grown shape keeps
    #: the whole tool clear. FCL then checks the real shapes.
    obstacle_inflation_m: Annotated[float, Field(ge=0, le=0.3)] = 0.10


class Checks(_Model):
    """Margins of the candidate checks."""

    clearance_margin_m: Annotated[float, Field(ge=0, le=0.2)] = 0.01
    joint_margin_deg: Annotated[float, Field(ge=0, le=30)] = 2.0
    ik_tolerance_m: Annotated[float, Field(gt=0, le=0.01)] = 1e-4
    waypoints: Annotated[int, Field(ge=10, le=5000)] = 200


class Expect(_Model):
    """Thresholds the verdict and the scenario's regression test use."""

    passed: bool = True
    turned_angle_tol_deg: Annotated[float, Field(gt=0)] = 3.0
    advance_tol_mm: Annotated[float, Field(gt=0)] = 0.1
    slip_max_deg: Annotated[float, Field(gt=0)] = 2.0
    end_error_max_pct: Annotated[float, Field(gt=0)] = 0.1
    min_clearance_m: Annotated[float, Field(ge=0)] | None = None
    selected_method: (
        Literal[
            "none", "point_static", "point_dynamic", "steering", "volume_static", "volume_dynamic"
        ]
        | None
    ) = None
    regrasps: Annotated[int, Field(ge=0)] | None = None
    plain_dmp_collides: bool | None = None


class Scenario(_Model):
    """One validated scenario file."""

    name: Annotated[str, Field(pattern=r"^[a-z0-9_]+$")]
    description: str = ""
    seed: Annotated[int, Field(ge=0)]
    object: ObjectSpec
    thread: Thread | None = None
    task: Task
    grasp: Grasp = Grasp()
    obstacles: tuple[Obstacle, ...] = ()
    demonstrator: Demonstrator = Demonstrator()
    learner: Learner = Learner()
    checks: Checks = Checks()
    expect: Expect = Expect()

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        kind = self.object.kind
        if kind in ("bolt", "bottle_cap") and self.thread is None:
            raise ValueError(f"a {kind} needs a 'thread' block (pitch_mm, friction_torque_nm)")
        if kind == "faucet":
            if self.thread is not None:
                raise ValueError("a faucet turns without a thread: remove the 'thread' block")
            stop = self.object.end_stop_deg  # type: ignore[union-attr]
            if self.task.turn_deg > stop:
                raise ValueError(f"task.turn_deg {self.task.turn_deg} passes the end stop {stop}")
        names = [o.name for o in self.obstacles]
        if len(set(names)) != len(names):
            raise ValueError(f"obstacle names must be unique, got {names}")
        return self

    # Derived quantities every stage needs (kept here so there is one definition).
    @property
    def pitch_m(self) -> float:
        if self.thread is None:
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

    def T_base_object(self) -> np.ndarray:
        return self.object.pose.matrix()

    def T_base_grasp(self) -> np.ndarray:
        """TCP pose at the grasp: on the axis at grip height, tool z along -axis, grasp yaw."""
        T_obj = self.T_base_object()
        T = np.eye(4)
        T[:3, :3] = (
            Rotation.from_euler("z", self.task.grasp_yaw_deg, degrees=True)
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
        T = np.eye(4)
        T[:3, :3] = (
            Rotation.from_euler("z", self.task.start.yaw_deg, degrees=True)
            * Rotation.from_quat([1.0, 0.0, 0.0, 0.0])
        ).as_matrix()
        T[:3, 3] = self.task.start.position_m
        return T


def _reach_problem(T_base_tcp: np.ndarray) -> str | None:
    wrist = T_base_tcp[:3, 3] - T_base_tcp[:3, 2] * TCP_TO_A6_M
    d = float(np.linalg.norm(wrist - A2_POINT_M))
    if d > REACH_M:
        return f"wrist point {d:.3f} m from the A2 axis (reach {REACH_M} m)"
    if T_base_tcp[2, 3] < 0.0:
        return "below the robot's mounting plane (z < 0)"
    return None


def _format_loc(loc: tuple[Any, ...]) -> str:
    parts: list[str] = []
    for item in loc:
        if isinstance(item, int):
            parts.append(f"[{item}]")
        elif item in ("bolt", "bottle_cap", "faucet") and parts and parts[-1] == "object":
            continue  # pydantic's discriminator tag, not a key the user wrote
        else:
            parts.append(("." if parts else "") + str(item))
    return "".join(parts)


def _lookup(data: Any, loc: tuple[Any, ...]) -> tuple[bool, Any]:
    cur = data
    for item in loc:
        if (isinstance(cur, dict) and item in cur) or (
            isinstance(cur, list) and isinstance(item, int) and item < len(cur)
        ):
            cur = cur[item]
        elif item in ("bolt", "bottle_cap", "faucet"):
            continue
        else:
            return False, None
    return True, cur


def _error_from_validation(file: str | Path, data: Any, exc: ValidationError) -> ScenarioError:
    err = exc.errors(include_url=False)[0]
    loc = tuple(err["loc"])
    path = _format_loc(loc)
    kind = err["type"]
    found, value = _lookup(data, loc)
    if kind == "missing":
        return ScenarioError(file, path, "required key is missing")
    if kind == "extra_forbidden":
        return ScenarioError(file, path, "unknown key (a typo?)")
    if kind == "union_tag_invalid":
        got = err.get("input", {}).get("kind") if isinstance(err.get("input"), dict) else None
        tags = err.get("ctx", {}).get("expected_tags", "")
        return ScenarioError(file, path + ".kind", f"unknown object kind {got!r}; expected {tags}")
    if kind == "union_tag_not_found":
        return ScenarioError(file, path + ".kind", "required key is missing")
    msg = err["msg"].removeprefix("Value error, ")
    shown = repr(value) if found else repr(err.get("input"))
    if msg.startswith("Input should be "):
        return ScenarioError(
            file, path, f"got {shown}; expected {msg.removeprefix('Input should be ')}"
        )
    return ScenarioError(file, path, f"got {shown}; {msg[0].lower() + msg[1:]}")


def parse_scenario(data: Any, file: str | Path = "<scenario>") -> Scenario:
    """Validate already-parsed YAML data; raises :class:`ScenarioError`."""
    if not isinstance(data, dict):
        raise ScenarioError(
            file, "", f"expected a mapping at the top level, got {type(data).__name__}"
        )
    try:
        sc = Scenario.model_validate(data)
    except ValidationError as exc:
        raise _error_from_validation(file, data, exc) from exc
    for key, T in (
        ("object.pose", sc.T_base_pregrasp()),
        ("task.start.position_m", sc.T_base_start()),
    ):
        problem = _reach_problem(T)
        if problem:
            raise ScenarioError(file, key, f"pose outside the robot's reach: {problem}")
    return sc


def load_scenario(path: str | Path, seed: int | None = None) -> Scenario:
    """Read, parse and validate a scenario YAML file (``seed`` overrides the file's seed)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ScenarioError(path, "", f"cannot read file ({exc.strerror})") from exc
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ScenarioError(path, "", f"malformed YAML: {where}{problem}") from exc
    if seed is not None and isinstance(data, dict):
        data = {**data, "seed": seed}
    return parse_scenario(data, path)
