"""Perturbation axes and how each one changes a scenario.

Every axis is a scalar with a nominal value (0 for an offset, 1 for a scale). A perturbed
scenario is built from the validated one's plain data and validated again by
``lab.scenario.parse_scenario``, so it is checked exactly like a user's file (a pose pushed out
of reach, a grip force outside 20-235 N, ... is an error, not a silent clamp).

``world_only`` marks the axes that change neither the demonstrations nor the fit of the
learner (the demonstrator teaches without obstacles and never reads a friction or the grip
force): runs that differ only in those share one prepared skill.

The schema has no pad-friction key (the pads' friction comes from the object's material in
``lab.catalog``), so there is no pad-friction axis.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from lab.scenario import Scenario, ScenarioError, parse_scenario

Data = dict[str, Any]


@dataclass(frozen=True)
class Axis:
    """One perturbation axis: ``apply(data, value)`` edits a scenario's plain data in place."""

    name: str
    unit: str
    nominal: float
    world_only: bool
    what: str
    apply: Callable[[Data, float], None]
    applies_to: Callable[[Scenario], bool] = lambda sc: True


def _add(vec: list[float], i: int, dv: float) -> None:
    vec[i] = float(vec[i]) + dv


def _object_offset(i: int) -> Callable[[Data, float], None]:
    def f(d: Data, mm: float) -> None:
        _add(d["object"]["pose"]["position_m"], i, mm / 1000.0)

    return f


def _object_rpy(i: int) -> Callable[[Data, float], None]:
    def f(d: Data, deg: float) -> None:
        _add(d["object"]["pose"]["rpy_deg"], i, deg)

    return f


def _obstacle_offset(i: int) -> Callable[[Data, float], None]:
    def f(d: Data, mm: float) -> None:
        for o in d["obstacles"]:
            _add(o["position_m"], i, mm / 1000.0)

    return f


def _obstacle_scale(d: Data, k: float) -> None:
    for o in d["obstacles"]:
        o["semi_axes_m"] = [float(a) * k for a in o["semi_axes_m"]]


def _friction_scale(d: Data, k: float) -> None:
    block = d["thread"] if d.get("thread") is not None else d["object"]
    block["friction_torque_nm"] = float(block["friction_torque_nm"]) * k


def _grip_scale(d: Data, k: float) -> None:
    d["grasp"]["force_n"] = float(d["grasp"]["force_n"]) * k


def _noise_scale(d: Data, k: float) -> None:
    dm = d["demonstrator"]
    dm["tremor_amplitude_mm"] = [float(a) * k for a in dm["tremor_amplitude_mm"]]
    dm["drift_mm"] = float(dm["drift_mm"]) * k
    dm["route_deviation_m"] = float(dm["route_deviation_m"]) * k
    dm["glitch_size_mm"] = [float(a) * k for a in dm["glitch_size_mm"]]


def _start_offset(i: int) -> Callable[[Data, float], None]:
    def f(d: Data, mm: float) -> None:
        _add(d["task"]["start"]["position_m"], i, mm / 1000.0)

    return f


def _has_obstacles(sc: Scenario) -> bool:
    return bool(sc.obstacles)


AXES: dict[str, Axis] = {
    a.name: a
    for a in (
        Axis("object_dx_mm", "mm", 0.0, False, "object position offset along x", _object_offset(0)),
        Axis("object_dy_mm", "mm", 0.0, False, "object position offset along y", _object_offset(1)),
        Axis("object_dz_mm", "mm", 0.0, False, "object position offset along z", _object_offset(2)),
        Axis("object_yaw_deg", "deg", 0.0, False, "object yaw about its axis", _object_rpy(2)),
        Axis("object_tilt_deg", "deg", 0.0, False, "object tilt (roll about x)", _object_rpy(0)),
        Axis(
            "obstacle_dx_mm",
            "mm",
            0.0,
            True,
            "every obstacle moved along x",
            _obstacle_offset(0),
            _has_obstacles,
        ),
        Axis(
            "obstacle_dy_mm",
            "mm",
            0.0,
            True,
            "every obstacle moved along y",
            _obstacle_offset(1),
            _has_obstacles,
        ),
        Axis(
            "obstacle_dz_mm",
            "mm",
            0.0,
            True,
            "every obstacle moved along z",
            _obstacle_offset(2),
            _has_obstacles,
        ),
        Axis(
            "obstacle_scale",
            "x",
            1.0,
            True,
            "every obstacle's semi-axes scaled",
            _obstacle_scale,
            _has_obstacles,
        ),
        Axis(
            "friction_scale",
            "x",
            1.0,
            True,
            "thread (or faucet valve) friction torque scaled",
            _friction_scale,
        ),
        Axis("grip_force_scale", "x", 1.0, True, "grip force per pad scaled", _grip_scale),
        Axis(
            "demo_noise_scale",
            "x",
            1.0,
            False,
            "demonstration tremor, drift, route deviation and glitch size scaled",
            _noise_scale,
        ),
        Axis("start_dx_mm", "mm", 0.0, False, "approach start offset along x", _start_offset(0)),
        Axis("start_dy_mm", "mm", 0.0, False, "approach start offset along y", _start_offset(1)),
        Axis("start_dz_mm", "mm", 0.0, False, "approach start offset along z", _start_offset(2)),
    )
}


#: Axes that move the object or an obstacle. How many grips a turn needs follows from the wrist
#: posture at the grasp (a hex yawed 30 deg, or a detour ending in another posture, can need
#: one more), so a file's ``expect.regrasps``, stated for its own placement, is not carried
#: over to such a run; its report still counts the regrasps (``twist.regrasps``).
PLACEMENT_AXES = frozenset(n for n in AXES if n.startswith(("object_", "obstacle_")))


def is_nominal(values: Mapping[str, float]) -> bool:
    """No axis away from its nominal value."""
    return all(float(v) == AXES[k].nominal for k, v in values.items())


def world_only(values: Mapping[str, float]) -> bool:
    """Every axis away from nominal changes only the world (the skill can be shared)."""
    return all(AXES[k].world_only for k, v in values.items() if float(v) != AXES[k].nominal)


def perturb(scenario: Scenario, values: Mapping[str, float], label: str) -> Scenario:
    """``scenario`` with ``values`` applied, validated again; raises ``ScenarioError``.

    Axes at their nominal value are not applied, so a nominal run's scenario is the original
    (the same report ``lab run`` writes for that seed).
    """
    active = {k: float(v) for k, v in values.items() if float(v) != AXES[k].nominal}
    if not active:
        return scenario
    data = scenario.model_dump(mode="json")
    for name, value in active.items():
        AXES[name].apply(data, value)
    if active.keys() & PLACEMENT_AXES:
        data["expect"]["regrasps"] = None
    return parse_scenario(data, label)


__all__ = [
    "AXES",
    "PLACEMENT_AXES",
    "Axis",
    "ScenarioError",
    "is_nominal",
    "perturb",
    "world_only",
]
