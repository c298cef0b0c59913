"""What each stage of a run hands to the next, as typed plain data.

Why typed results instead of one bag: every later stage, the report and the recording read these
fields by name, so a stage that did not run is a ``None`` the reader must handle, not a missing
key found at run time. :class:`PreparedSkill` is what the demonstrations teach independently of
the world (obstacles, frictions, grip force); it holds only plain arrays and dataclasses, so it
pickles to worker processes and can be reused by many runs of the same task.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from lab.demo.data import DemoSet
from lab.learn import DMP, Candidate, QuaternionDMP, TwistSkill
from lab.scenario import Scenario

if TYPE_CHECKING:  # heavy modules (physics, FCL); only their types are named here
    from lab.check import CandidateCheck, Selection
    from lab.check.twist import TwistPlan
    from lab.execution import Execution
    from lab.sim.objects import BodyGeometry
    from lab.verdict import Verdict

#: Scenario keys a prepared skill does not depend on: the world it is executed in (obstacles,
#: frictions, materials, grip, end stop), how plans are checked and judged, and the potential
#: fields (they shape the candidates, which are planned per run).
WORLD_KEYS: tuple[tuple[str, ...], ...] = (
    ("name",),
    ("description",),
    ("grasp",),
    ("obstacles",),
    ("checks",),
    ("expect",),
    ("object", "material"),
    ("object", "friction_torque_nm"),
    ("object", "end_stop_deg"),
    ("thread", "friction_torque_nm"),
    ("learner", "potentials"),
    ("learner", "obstacle_inflation_m"),
)


#: Scenario keys a prepared plan (the candidates, their checks, the twist's check) does not
#: read: the physics it is executed in. Runs that differ only here share one plan.
PHYSICS_KEYS: tuple[tuple[str, ...], ...] = (
    ("name",),
    ("description",),
    ("grasp", "force_n"),
    ("object", "friction_torque_nm"),
    ("thread", "friction_torque_nm"),
)


def skill_key(scenario: Scenario) -> str:
    """Fingerprint of what a skill is learned from: the scenario without :data:`WORLD_KEYS`."""
    return _digest(scenario, WORLD_KEYS)


def plan_key(scenario: Scenario) -> str:
    """Fingerprint of what a plan is made and checked from: the scenario without
    :data:`PHYSICS_KEYS` (obstacles, fixture pose, limits and checks all count)."""
    return _digest(scenario, PHYSICS_KEYS)


def _digest(scenario: Scenario, dropped: tuple[tuple[str, ...], ...]) -> str:
    data = scenario.model_dump(mode="json")
    for path in dropped:
        node: Any = data
        for k in path[:-1]:
            node = node.get(k) if isinstance(node, dict) else None
        if isinstance(node, dict):
            node.pop(path[-1], None)
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True, eq=False)
class PreparedSkill:
    """Demonstrations and what was learned from them, before any world is involved.

    key : :func:`skill_key` of the scenario it was prepared for (a run refuses another).
    dmp / qdmp : the approach DMP (positions) and quaternion DMP (orientation), fitted.
    twist : the GMR twist in the taught frame. twist_channel : 3 + index of the turning axis
    (alpha, beta or gamma) in the twist's pose columns. approach_outliers : glitch samples
    replaced in the approach demonstrations.
    """

    key: str
    demos: DemoSet
    demos_source: str
    dmp: DMP
    qdmp: QuaternionDMP
    twist: TwistSkill
    twist_channel: int
    approach_outliers: int
    plans: Mapping[str, PreparedPlan] = field(default_factory=dict)


@dataclass(frozen=True)
class PlanningObstacle:
    """An obstacle as the potential fields see it (grown by ``grown_by_m``), base frame."""

    name: str
    center_m: np.ndarray
    semi_axes_m: np.ndarray
    exponents: np.ndarray
    grown_by_m: float


@dataclass(frozen=True, eq=False)
class Plan:
    """The skill generalised to this world: one approach candidate per method and the twist.

    orientation_t (n,) s / orientation_xyzw (n, 4): the orientation DMP's rollout from the
    start orientation to the pre-grasp one (shared by every candidate: the fields act on
    position only). T_twist (L, 4, 4): the twist transferred to the real grasp pose.
    """

    obstacles: tuple[PlanningObstacle, ...]
    candidates: dict[str, Candidate]
    orientation_t: np.ndarray
    orientation_xyzw: np.ndarray
    T_twist: np.ndarray


@dataclass(frozen=True)
class PoseReach:
    """IK of one named pose: whether it is reachable, its residuals and the joint answer."""

    reachable: bool
    position_error_m: float
    orientation_error_rad: float
    within_limits: bool
    q_rad: np.ndarray


@dataclass(frozen=True)
class Reachability:
    """IK of the start, pre-grasp and grasp poses; ``failures`` names each unreachable one."""

    poses: dict[str, PoseReach]
    failures: tuple[str, ...] = ()

    @property
    def q_start(self) -> np.ndarray:
        return self.poses["start"].q_rad


@dataclass(frozen=True)
class Checked:
    """Every candidate's check and the selection among them."""

    checks: dict[str, CandidateCheck]
    selection: Selection


@dataclass(frozen=True, eq=False)
class PreparedPlan:
    """A skill's plan for one world geometry, checked: the candidates, the start, pre-grasp
    and grasp IK, every candidate's check with the selection, and the selected approach's twist
    check (``None`` when no candidate is feasible). All of it is a deterministic function of the
    skill and the scenario without :data:`PHYSICS_KEYS`, so runs that differ only in frictions
    or grip force take it instead of computing it again (the same figures, bit for bit)."""

    key: str
    plan: Plan
    reach: Reachability
    checked: Checked
    twist: TwistPlan | None


@dataclass
class RunResults:
    """Everything the stages of one run produced so far (``None``: that stage did not run).

    ``reused`` is True when the skill came from :func:`lab.pipeline.prepare_skill` instead of
    being prepared inside this run; ``prepared_plan`` is the skill's plan for this world when
    it carried one (the plan, check and twist check are then taken from it).
    """

    scenario: Scenario
    skill: PreparedSkill | None = None
    reused: bool = False
    prepared_plan: PreparedPlan | None = None
    plan: Plan | None = None
    world_geometry: tuple[BodyGeometry, ...] = ()
    reach: Reachability | None = None
    checked: Checked | None = None
    execution: Execution | None = None
    verdict: Verdict | None = None
    failures: list[str] = field(default_factory=list)
