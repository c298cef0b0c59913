"""The seated joint in the physics: the advance stops at the seat and the resisting torque rises
with the angle by the stated rate (driven by torques on the object, no robot in contact)."""

from __future__ import annotations

import math
from collections.abc import Iterator

import pybullet as pb
import pytest

from lab.paths import SCENARIO_DIR
from lab.scenario import Scenario, Tightening, load_scenario
from lab.sim.world import World, build_world

SEAT_DEG = 20.0


def _seated(rate: float) -> Scenario:
    sc = load_scenario(SCENARIO_DIR / "bolt_m20_steel.yaml")
    t = Tightening(strategy="angle", seat_deg=SEAT_DEG, joint_rate_nm_per_deg=rate)
    return sc.model_copy(update={"tightening": t})


@pytest.fixture
def world(request: pytest.FixtureRequest) -> Iterator[World]:
    client = pb.connect(pb.DIRECT)
    w = build_world(_seated(request.param), client)
    try:
        yield w
    finally:
        w.remove()
        pb.disconnect(client)


def _push(w: World, tau_task: float, steps: int) -> None:
    """Raise the torque on the part to ``tau_task`` [N m] (task sense, cw tightens) over ``steps``
    steps and hold it a tenth as long: quasi-static, so the part stops where the joint resists it
    (a torque applied at once would carry the light part past that angle)."""
    z = w.scenario.T_base_object()[:3, 2] * w.scenario.turn_sign
    tau0 = w.thread.resisting_torque_nm()
    for i in range(steps + steps // 10):
        tau = tau0 + (tau_task - tau0) * min(1.0, (i + 1) / steps)
        pb.applyExternalTorque(
            w.object.body, w.part_link, (tau * z).tolist(), pb.WORLD_FRAME, physicsClientId=w.client
        )
        w.step()


@pytest.mark.parametrize("world", [0.12, 0.02], indirect=True, ids=["hard", "soft"])
def test_torque_angle_slope_is_the_stated_rate(world: World) -> None:
    """Pushed with a torque T past the seat, the part stops where the joint resists T: the
    angle past the seat is (T - T_running) / rate, for two torques (the slope within 10 %)."""
    rate = world.scenario.tightening.rate_nm_per_deg()
    running = world.scenario.thread.friction_torque_nm
    angles = []
    for tau in (running + 1.0, running + 2.0):
        _push(world, tau, 1200)
        angles.append(math.degrees(world.thread.past_seat_rad()))
    slope = 1.0 / (angles[1] - angles[0])
    assert slope == pytest.approx(rate, rel=0.1)
    assert angles[0] == pytest.approx(1.0 / rate, rel=0.1)
    assert world.thread.resisting_torque_nm() == pytest.approx(running + 2.0, rel=0.05)


@pytest.mark.parametrize("world", [0.12], indirect=True, ids=["hard"])
def test_advance_stops_at_the_seat_and_the_joint_clamps(world: World) -> None:
    sc = world.scenario
    _push(world, sc.thread.friction_torque_nm + 3.0, 1500)
    seat_adv = sc.pitch_m * SEAT_DEG / 360.0
    assert world.thread.past_seat_rad() > math.radians(10.0)
    assert abs(world.object_advance()) == pytest.approx(seat_adv, abs=2e-6)
    assert abs(world.thread_coupling_error()) < 2e-6
    # clamp force of the physics = (T - T_running) / (K d), within 5 %
    k, geo = sc.tightening.k_and_geometry(sc)
    assert world.thread.clamp_force_n() == pytest.approx(3.0 / (k * geo.diameter), rel=0.05)


@pytest.mark.parametrize("world", [0.12], indirect=True, ids=["hard"])
def test_a_tightened_part_does_not_spring_back(world: World) -> None:
    """Self-locking: released, the seated part keeps its angle (the joint resists, never pushes)."""
    _push(world, world.scenario.thread.friction_torque_nm + 2.0, 1200)
    before = world.object_angle()
    world.step(480)
    assert world.object_angle() == pytest.approx(before, abs=math.radians(0.05))
