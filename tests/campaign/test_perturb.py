"""Perturbations act on the validated scenario and re-validate it; world-only ones keep the
skill key (demonstrations and fit can be shared), the others change it."""

from __future__ import annotations

import pytest

from lab.campaign.perturb import AXES, PLACEMENT_AXES, is_nominal, perturb, world_only
from lab.paths import SCENARIO_DIR
from lab.scenario import ScenarioError, load_scenario, parse_scenario
from lab.stage_results import skill_key

FAUCET = load_scenario(SCENARIO_DIR / "faucet_obstacle.yaml")
BOLT = load_scenario(SCENARIO_DIR / "bolt_m24_steel.yaml")


def test_dump_round_trip_is_the_same_scenario() -> None:
    for sc in (FAUCET, BOLT):
        assert parse_scenario(sc.model_dump(mode="json")) == sc


def test_nominal_values_return_the_scenario_itself() -> None:
    vals = {a: ax.nominal for a, ax in AXES.items()}
    assert is_nominal(vals)
    assert perturb(FAUCET, vals, "x") is FAUCET


def test_each_axis_moves_what_it_names() -> None:
    s = perturb(BOLT, {"object_dx_mm": 10.0, "object_yaw_deg": 5.0}, "x")
    assert s.object.pose.position_m[0] == pytest.approx(BOLT.object.pose.position_m[0] + 0.01)
    assert s.object.pose.rpy_deg[2] == pytest.approx(5.0)
    s = perturb(FAUCET, {"obstacle_dz_mm": -20.0, "obstacle_scale": 1.5}, "x")
    assert s.obstacles[0].position_m[2] == pytest.approx(FAUCET.obstacles[0].position_m[2] - 0.02)
    assert s.obstacles[0].semi_axes_m[0] == pytest.approx(1.5 * FAUCET.obstacles[0].semi_axes_m[0])
    assert perturb(BOLT, {"friction_scale": 2.0}, "x").thread.friction_torque_nm == pytest.approx(
        2 * BOLT.thread.friction_torque_nm
    )
    assert perturb(FAUCET, {"friction_scale": 2.0}, "x").object.friction_torque_nm == 0.6
    assert perturb(FAUCET, {"grip_force_scale": 1.5}, "x").grasp.force_n == 90.0
    s = perturb(BOLT, {"demo_noise_scale": 2.0, "start_dz_mm": -30.0}, "x")
    assert s.demonstrator.drift_mm == 2 * BOLT.demonstrator.drift_mm
    assert s.task.start.position_m[2] == pytest.approx(BOLT.task.start.position_m[2] - 0.03)


def test_perturbed_scenarios_are_validated() -> None:
    with pytest.raises(ScenarioError, match=r"grasp\.force_n"):
        perturb(BOLT, {"grip_force_scale": 0.1}, "x")


def test_world_only_perturbations_keep_the_skill_key() -> None:
    k = skill_key(FAUCET)
    world = {
        "obstacle_dy_mm": 15.0,
        "obstacle_scale": 0.8,
        "friction_scale": 1.3,
        "grip_force_scale": 1.2,
    }
    assert world_only(world)
    assert skill_key(perturb(FAUCET, world, "x")) == k
    for axis, v in (("object_dx_mm", 5.0), ("demo_noise_scale", 1.5), ("start_dy_mm", 10.0)):
        assert not world_only({axis: v})
        assert skill_key(perturb(FAUCET, {axis: v}, "x")) != k
    assert skill_key(FAUCET.model_copy(update={"seed": 1})) != k


def test_a_moved_object_or_obstacle_drops_the_files_regrasp_count_only() -> None:
    """The file's ``expect.regrasps`` is stated for its own placement; a run that moves the
    object or an obstacle is judged on everything else (its report still counts regrasps)."""
    assert BOLT.expect.regrasps == 0
    assert perturb(BOLT, {"object_yaw_deg": 30.0}, "x").expect.regrasps is None
    moved = perturb(FAUCET, {"obstacle_dy_mm": 15.0}, "x")
    assert moved.expect.regrasps is None and moved.expect.passed is FAUCET.expect.passed
    assert skill_key(moved) == skill_key(FAUCET)  # the skill is still shared
    for axis, v in (("friction_scale", 2.0), ("grip_force_scale", 1.5), ("start_dy_mm", 10.0)):
        assert axis not in PLACEMENT_AXES
        assert perturb(BOLT, {axis: v}, "x").expect == BOLT.expect
