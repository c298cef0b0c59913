"""The thread and the end stop, driven by torques on the object (no robot in contact)."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pybullet as pb
import pytest

from lab.paths import SCENARIO_DIR
from lab.scenario import Scenario, load_scenario, parse_scenario
from lab.sim.world import World, build_world

BOLTS = ["bolt_m20_nylon", "bolt_m24_steel", "bolt_m30_nylon"]


def _world(sc: Scenario, iterations: int = 50) -> Iterator[World]:
    client = pb.connect(pb.DIRECT)
    w = build_world(sc, client, solver_iterations=iterations)
    try:
        yield w
    finally:
        w.remove()
        pb.disconnect(client)


def _torque(w: World, tau: float) -> None:
    """External torque ``tau`` [Nm] about the object's +z on the gripped part, for one step."""
    z = w.scenario.T_base_object()[:3, 2]
    pb.applyExternalTorque(
        w.object.body, w.part_link, (tau * z).tolist(), pb.WORLD_FRAME, physicsClientId=w.client
    )


def turn_by_torque(
    w: World, target_rad: float, speed: float = 3.0, max_steps: int = 20000
) -> float:
    """Turn by a wrench: friction torque plus a speed loop, braking to stop at the target.

    Returns the largest |coupling error| seen [m].
    """
    tf = w.object.friction_torque_nm
    sign = math.copysign(1.0, target_rad)
    worst = 0.0
    for _ in range(max_steps):
        rem = sign * (target_rad - w.object_angle())
        om = w.thread.angular_velocity()
        if rem > 0:
            w_ref = sign * min(speed, math.sqrt(2.0 * 20.0 * rem))
            _torque(w, sign * tf + 0.005 * (w_ref - om))
        elif abs(om) < 1e-4:
            break
        w.step()
        worst = max(worst, abs(w.thread_coupling_error()))
    w.step(10)  # settle: the prismatic target trails the turn by one step
    return worst


@pytest.mark.parametrize("iterations", [50, 200], ids=["iter50", "iter200"])
@pytest.mark.parametrize("name", BOLTS, ids=BOLTS)
def test_bolt_turned_300_deg_advances_by_the_pitch(name: str, iterations: int) -> None:
    sc = load_scenario(SCENARIO_DIR / f"{name}.yaml")
    for w in _world(sc, iterations):
        target = sc.turn_sign * math.radians(300.0)
        worst = turn_by_torque(w, target)
        assert w.object_angle() == pytest.approx(target, abs=math.radians(0.5))
        expected = sc.expected_advance_m * 300.0 / sc.task.turn_deg  # cw tightens: along -z
        assert expected < 0
        assert abs(w.object_advance() - expected) < 0.05e-3
        # µm-level coupling while turning, and at rest
        assert worst < 5e-6
        assert abs(w.thread_coupling_error()) < 1e-6


@pytest.mark.parametrize("name", BOLTS, ids=BOLTS)
@pytest.mark.parametrize("fraction", [0.0, 0.5, 0.9], ids=["none", "half", "90pct"])
def test_below_the_friction_torque_the_bolt_does_not_turn(name: str, fraction: float) -> None:
    sc = load_scenario(SCENARIO_DIR / f"{name}.yaml")
    for w in _world(sc):
        tau = fraction * w.object.friction_torque_nm
        for _ in range(480):
            _torque(w, -tau)
            w.step()
        assert abs(w.object_angle()) < math.radians(0.05)
        assert abs(w.object_advance()) < 1e-6


@pytest.mark.parametrize("name", BOLTS, ids=BOLTS)
def test_above_the_friction_torque_the_bolt_turns(name: str) -> None:
    sc = load_scenario(SCENARIO_DIR / f"{name}.yaml")
    for w in _world(sc):
        for _ in range(24):
            _torque(w, -1.1 * w.object.friction_torque_nm)
            w.step()
        w.step(30)  # friction brakes it; the advance catches up with the turn
        assert abs(w.thread.angular_velocity()) < 1e-6
        assert w.object_angle() < -math.radians(1.0)
        assert w.object_advance() == pytest.approx(
            w.object.lead_m_per_rad * w.object_angle(), abs=1e-6
        )


def _bolt_with(hand: str, direction: str) -> Scenario:
    import yaml

    data = yaml.safe_load((SCENARIO_DIR / "bolt_m20_nylon.yaml").read_text())
    data["thread"]["hand"] = hand
    data["task"]["direction"] = direction
    return parse_scenario(data, "bolt_m20_nylon.yaml")


@pytest.mark.parametrize(
    ("hand", "direction", "advance_sign"),
    [("right", "cw", -1), ("right", "ccw", 1), ("left", "cw", 1), ("left", "ccw", -1)],
    ids=["right-cw-in", "right-ccw-out", "left-cw-out", "left-ccw-in"],
)
def test_hand_and_direction_set_the_advance_sign(
    hand: str, direction: str, advance_sign: int
) -> None:
    sc = _bolt_with(hand, direction)
    for w in _world(sc):
        turn_by_torque(w, sc.turn_sign * math.radians(90.0))
        assert np.sign(w.object_advance()) == advance_sign
        assert w.object_advance() == pytest.approx(sc.expected_advance_m * 90 / 300, abs=2e-5)


def test_cap_turn_is_unwrapped_past_a_full_turn() -> None:
    sc = load_scenario(SCENARIO_DIR / "bottle_cap.yaml")
    for w in _world(sc):
        target = sc.turn_sign * math.radians(400.0)
        turn_by_torque(w, target, speed=6.0)
        assert w.object_angle() == pytest.approx(target, abs=math.radians(0.5))
        assert w.object_advance() == pytest.approx(-sc.pitch_m * 400 / 360, abs=0.05e-3)


def _faucet() -> Scenario:
    return load_scenario(SCENARIO_DIR / "faucet_obstacle.yaml")


def _drive_slowly_to(w: World, deg: float) -> None:
    while w.object_angle() < math.radians(deg):
        _torque(w, w.object.friction_torque_nm + 0.005 * (1.0 - w.thread.angular_velocity()))
        w.step()


@pytest.mark.parametrize("push_nm", [0.5, 1.0], ids=["0.5Nm", "1Nm"])
def test_faucet_end_stop_holds_a_handle_pushed_against_it(push_nm: float) -> None:
    sc = _faucet()
    assert sc.turn_sign > 0  # opening is ccw: the stop is at +90 deg
    for w in _world(sc):
        for _ in range(480):  # into the stop at ~1 rad/s, as a gripper would turn it
            _torque(w, w.object.friction_torque_nm + 0.005 * (1.0 - w.thread.angular_velocity()))
            w.step()
        for _ in range(480):
            _torque(w, push_nm)
            w.step()
        assert w.object_angle() == pytest.approx(math.radians(90.0), abs=math.radians(0.5))
        assert not w.end_stop_exceeded()
        # released when pulled back: the stop is one-sided
        for _ in range(60):
            _torque(w, -(w.object.friction_torque_nm + 0.3))
            w.step()
        assert w.object_angle() < math.radians(85.0)


@pytest.mark.parametrize("push_nm", [5.0, 20.0], ids=["5Nm", "20Nm"])
def test_faucet_forced_past_the_end_stop_is_detected(push_nm: float) -> None:
    sc = _faucet()
    for w in _world(sc):
        _drive_slowly_to(w, 85.0)
        assert not w.end_stop_exceeded()
        seen_past = False
        for _ in range(120):
            _torque(w, push_nm)
            w.step()
            seen_past |= w.object_angle() > math.radians(90.5)
        assert seen_past
        assert w.end_stop_exceeded()
        assert w.thread.peak_overshoot() > math.radians(0.5)


def test_faucet_does_not_advance() -> None:
    sc = _faucet()
    for w in _world(sc):
        _drive_slowly_to(w, 45.0)
        assert abs(w.object_advance()) < 1e-6
        assert w.object.lead_m_per_rad == 0.0


def test_geometry_now_follows_the_turned_head() -> None:
    sc = load_scenario(SCENARIO_DIR / "bolt_m30_nylon.yaml")
    for w in _world(sc):
        turn_by_torque(w, sc.turn_sign * math.radians(300.0))
        before = {g.name: g for g in w.geometry}
        now = {g.name: g for g in w.geometry_now()}
        head0, head = before["bolt_head"].T_base, now["bolt_head"].T_base
        np.testing.assert_allclose(
            head[:3, 3] - head0[:3, 3], (0, 0, w.object_advance()), atol=1e-6
        )
        np.testing.assert_allclose(head[:3, 3], w.part_pose()[:3, 3], atol=1e-9)
        yaw = math.atan2(head[1, 0], head[0, 0])
        assert yaw == pytest.approx(math.remainder(w.object_angle(), 2 * math.pi), abs=1e-6)
        assert now["fixture"] is before["fixture"]
