"""Certified clearance: touching is flagged, thin obstacles between waypoints are caught, the
minimum equals dense brute force, and self-collisions are found."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from lab.check.clearance import _set_pose, fcl_distance, self_collision_pairs, sweep_clearance
from lab.check.collision_model import RobotCollisionModel
from lab.check.scene import StaticBody, build_scene
from lab.scenario import Obstacle

MODEL = RobotCollisionModel()
SELF_PAIRS, EXCLUDED = self_collision_pairs(MODEL)
Q_A = np.radians([-30.0, 45.0, 0.0, -80.0, 0.0, 55.0, 0.0])
Q_B = np.radians([30.0, 45.0, 0.0, -80.0, 0.0, 55.0, 0.0])


def _scene(*statics: StaticBody, obstacles: tuple = ()):
    return build_scene(SimpleNamespace(obstacles=obstacles), statics)


def _brute_min(scene, q_path: np.ndarray) -> float:
    """Reference: exact FCL distance of every robot body at every configuration given."""
    robot, objs = MODEL.fcl_objects(), scene.fcl_objects()
    best = np.inf
    for P in MODEL.body_poses(q_path):
        for o, T in zip(robot, P, strict=True):
            _set_pose(o, T)
        best = min(best, min(fcl_distance(r, s) for r in robot[1:] for s in objs))
    return float(best)


def test_a_configuration_touching_the_obstacle_is_flagged() -> None:
    T_grip = MODEL.body_poses(Q_A[None])[0, MODEL.body_names.index("gripper_base")]
    lamp = Obstacle(
        name="lamp", shape="ellipsoid", position_m=tuple(T_grip[:3, 3] + [0.0, 0.0, 0.07]),
        semi_axes_m=(0.05, 0.04, 0.06),
    )  # fmt: skip
    scene = _scene(obstacles=(lamp,))
    cr = sweep_clearance(MODEL, scene, np.array([0.0, 1.0]), np.stack([Q_A, Q_A]), 0.01)
    assert cr.min_clearance_m is not None and cr.min_clearance_m < 0.0
    assert cr.min_obstacle == "lamp" and cr.min_body in ("gripper_base", "link_7", "link_6")


def test_a_thin_plate_between_two_waypoints_is_caught() -> None:
    """The TCP sweeps ~0.5 m sideways between two waypoints, through a 2 mm plate."""
    q_mid = 0.5 * (Q_A + Q_B)
    T_mid = MODEL.tcp_pose(q_mid[None])[0]
    T_plate = np.eye(4)
    T_plate[:3, 3] = T_mid[:3, 3]
    yaw = np.arctan2(T_mid[1, 3], T_mid[0, 3])  # plate in the radial plane, across the motion
    c, s = np.cos(yaw), np.sin(yaw)
    T_plate[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    plate = StaticBody("plate", "box", (0.20, 0.002, 0.20), T_plate)
    scene = _scene(plate)
    ends = _brute_min(scene, np.stack([Q_A, Q_B]))
    assert ends > 0.05  # both waypoints are far from the plate: sampling alone would miss it
    cr = sweep_clearance(MODEL, scene, np.array([0.0, 2.0]), np.stack([Q_A, Q_B]), 0.01)
    assert cr.min_clearance_m < 0.0 and cr.min_obstacle == "plate"
    assert 0.0 < cr.min_time_s < 2.0


@pytest.mark.parametrize("offset", [0.03, 0.012, 0.004], ids=["30mm", "12mm", "4mm"])
def test_minimum_equals_dense_brute_force(offset: float) -> None:
    """A wide slab raised to ``offset`` below the lowest point of the sweep: coarse waypoints
    plus certification give the minimum that 801 exact samples give."""
    s = np.linspace(0.0, 1.0, 801)
    path = Q_A + s[:, None] * (Q_B - Q_A)

    def slab(top: float) -> StaticBody:
        T = np.eye(4)
        T[:3, 3] = (0.0, 0.0, top - 0.005)
        return StaticBody("table", "box", (3.0, 3.0, 0.01), T)

    far = _brute_min(_scene(slab(0.0)), path)  # distance of the lowest point to z = 0
    scene = _scene(slab(far - offset))
    ref = _brute_min(scene, path)
    # FCL's GJK overestimates capsule-to-large-box distances by up to ~0.5 mm (a 3 m slab; an
    # upper bound, seen in probes), so the slab lands within that of the intended offset.
    assert ref == pytest.approx(offset, abs=1e-3)
    W = 21
    q_w = Q_A + np.linspace(0, 1, W)[:, None] * (Q_B - Q_A)
    cr = sweep_clearance(MODEL, scene, np.linspace(0, 2, W), q_w, 0.01, tol_m=1e-3)
    assert cr.min_clearance_m == pytest.approx(ref, abs=1e-3)
    assert cr.min_clearance_m >= ref - 1e-9  # a sampled minimum, never below the truth
    assert (cr.min_clearance_m < 0.01) == (ref < 0.01)


def test_self_collision_is_found_and_the_stretched_arm_is_clean() -> None:
    q_fold = np.radians([65.0, 110.0, -3.0, -114.0, 11.0, -57.0, 0.0])  # link_5 into the base
    t = np.array([0.0, 1.0, 2.0])
    scene = _scene()
    clean = sweep_clearance(MODEL, scene, t, np.zeros((3, 7)), 0.01, self_pairs=SELF_PAIRS)
    assert clean.self_pairs == ()
    hit = sweep_clearance(
        MODEL, scene, t, np.stack([np.zeros(7), q_fold, q_fold]), 0.01, self_pairs=SELF_PAIRS
    )
    assert ("link_0", "link_5") in {(p.a, p.b) for p in hit.self_pairs}


def test_excluded_pairs_are_adjacent_rigid_or_touching_at_zero() -> None:
    ex = {(a, b): why for a, b, why in EXCLUDED}
    assert ex[("link_7", "gripper_base")] == "rigidly connected"
    assert ex[("gripper_base", "finger_left")] == "rigidly connected"
    assert ex[("link_3", "link_4")] == "adjacent"
    assert ex[("link_5", "link_7")] == "touch at q = 0"
    names = MODEL.body_names
    kept = {(names[a], names[b]) for a, b in SELF_PAIRS}
    assert ("link_0", "link_5") in kept and ("link_2", "gripper_base") in kept
