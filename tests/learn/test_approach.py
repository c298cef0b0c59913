"""Approach candidates: paper Table 1 (generalisation) and the Table 2 reference case."""

import math

import numpy as np
import pytest

from lab.learn.approach import end_error_pct, plan_candidates
from lab.learn.dmp import DMP
from lab.learn.potentials import METHODS, Superquadric
from lab.paths import SCENARIO_DIR
from lab.scenario import Potentials

#: The paper's Table 2 (the scenario schema's defaults).
TABLE2 = Potentials().as_dicts()

# paper Table 1 target points, mm (row 4's target is printed equal to row 3's end point)
TABLE1_MM = {
    "1": (-682.26, 74.35, 363.78),
    "2": (-683.62, -73.51, 361.67),
    "3": (-593.05, -72.52, 362.11),
    "4": (-595.29, -68.36, 361.78),
}


@pytest.mark.parametrize("row", list(TABLE1_MM), ids=[f"row{r}" for r in TABLE1_MM])
def test_table1_generalised_end_error_below_001_percent(approach_demo, row):
    t, Y = approach_demo
    dmp = DMP(n_basis=50, K=1050.0).fit(t, Y)  # taught towards row 1's target
    goal = np.asarray(TABLE1_MM[row]) / 1000.0
    c = plan_candidates(dmp, Y[0], goal, [], TABLE2, dt=0.002)["none"]
    assert c.end_error_pct < 0.01  # the paper: 0.108-1.410 % at a tolerance stop
    assert not c.collided and c.min_C == math.inf
    # the shape is kept: the path still lifts above the straight line like the demo
    assert c.Y[:, 2].max() > max(Y[0, 2], goal[2]) - 1e-9


def test_end_error_pct_definition():
    assert end_error_pct([1.0, 0, 0], [0.99, 0, 0], [0, 0, 0]) == pytest.approx(1.0)
    assert end_error_pct([1.0, 1.0], [1.0, 1.0], [1.0, 1.0]) == 0.0
    assert end_error_pct([1.0, 1.0], [1.1, 1.0], [1.0, 1.0]) == math.inf
    with pytest.raises(ValueError, match="shape"):
        end_error_pct([1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0])


@pytest.fixture(scope="module")
def reference_case():
    """docs/method.md: curve (t cos pi t, t sin pi t), 500 samples, ellipse (-0.5, 0.7)
    with semi-axes (0.3, 0.2), K = 1050, dt = 0.002."""
    t = np.linspace(0.0, 1.0, 500)
    Y = np.column_stack([t * np.cos(np.pi * t), t * np.sin(np.pi * t)])
    dmp = DMP(n_basis=50, K=1050.0).fit(t, Y)
    ob = Superquadric([-0.5, 0.7], [0.3, 0.2])
    return dmp, Y, ob


# The point methods see the ellipse as its 16 boundary points (potentials.boundary_points), their
# fields summed. Table 2's point static already avoids it; lam = 0.2 and gamma = 20 barely bend
# the path (test_table2_point_dynamic_and_steering_do_not_avoid_the_reference_ellipse). Scaled:
REFERENCE_PARAMS = {
    **TABLE2,
    "point_dynamic": {"lam": 0.5, "beta": 2.0},
    "steering": {"gamma": 40.0, "beta": 3.0},
}


def test_reference_case_all_fields_avoid_and_volume_dynamic_is_closest(reference_case):
    dmp, Y, ob = reference_case
    c = plan_candidates(dmp, Y[0], Y[-1], [ob], REFERENCE_PARAMS, dt=0.002)
    assert list(c) == list(METHODS)
    assert c["none"].collided and c["none"].min_C < -0.3  # the plain rollout enters it
    for m in METHODS[1:]:
        assert not c[m].collided, (m, c[m].min_C)
        assert c[m].min_C > 0.0
        assert c[m].end_error_pct < 0.01
    errs = {m: c[m].error_m for m in METHODS[1:]}
    assert min(errs, key=errs.get) == "volume_dynamic", errs
    # docs/method.md, reference case: the mean deviations, mm
    expected_mm = {
        "point_static": 28.8,
        "point_dynamic": 38.6,
        "steering": 38.2,
        "volume_static": 27.2,
        "volume_dynamic": 16.8,
    }
    for m, mm in expected_mm.items():
        assert c[m].error_m * 1e3 == pytest.approx(mm, abs=0.1), m
    assert c["none"].error_m == 0.0 and c["none"].max_error_m == 0.0


def test_table2_point_dynamic_and_steering_do_not_avoid_the_reference_ellipse(reference_case):
    """With Table 2's own values the point static field (on the boundary points) and the two
    volume fields avoid the ellipse; point dynamic and steering need larger gains."""
    dmp, Y, ob = reference_case
    c = plan_candidates(dmp, Y[0], Y[-1], [ob], TABLE2, dt=0.002)
    assert {m for m in METHODS if c[m].collided} == {"none", "point_dynamic", "steering"}


def test_candidates_in_3d_with_rotated_obstacle_and_bad_params(approach_demo):
    from scipy.spatial.transform import Rotation

    t, Y = approach_demo
    dmp = DMP().fit(t, Y)
    ob = Superquadric(
        Y[100] + [0, 0, -0.02],
        [0.06, 0.04, 0.05],
        [1, 2, 1],
        Rotation.from_rotvec([0, 0, 0.6]).as_matrix(),
    )
    c = plan_candidates(dmp, Y[0], Y[-1], [ob], TABLE2, dt=0.002)
    assert c["none"].collided
    assert not c["volume_static"].collided and not c["volume_dynamic"].collided
    for cand in c.values():
        assert cand.Y.shape == (cand.t.size, 3) and cand.V.shape == cand.Y.shape
        np.testing.assert_allclose(cand.min_C, np.min(ob.C(cand.Y)))
    with pytest.raises(ValueError, match="params must give the field methods"):
        plan_candidates(dmp, Y[0], Y[-1], [ob], {**TABLE2, "magnetic": {}}, dt=0.002)
    without = {m: p for m, p in TABLE2.items() if m != "steering"}
    with pytest.raises(ValueError, match=r"got \['point_dynamic', 'point_static', 'volume"):
        plan_candidates(dmp, Y[0], Y[-1], [ob], without, dt=0.002)


def test_the_tool_column_matches_the_robot_model():
    """Everything the TCP pose alone places (links 6, 7 and the gripper, tool down) lies in the
    column the planner grows obstacles by: along the tool axis and within the inflation."""
    from lab.check.collision_model import RobotCollisionModel
    from lab.learn.demos import TOOL_COLUMN_ABOVE_M, TOOL_COLUMN_BELOW_M
    from lab.scenario import Learner

    model = RobotCollisionModel()
    radius = Learner().obstacle_inflation_m
    for q in np.radians([[0, 30, 0, -90, 0, 60, 0], [20, 50, -30, -70, 40, -60, 80]]):
        poses = model.body_poses(q[None])[0]
        Ti = np.linalg.inv(model.tcp_pose(q[None])[0])
        for b in np.flatnonzero(model.n_moving >= 6):
            seg = model.segments(poses[None])[0, b] @ Ti[:3, :3].T + Ti[:3, 3]
            r = model.seg_radius[b]
            # TCP frame: +z along the tool (down), so "above the TCP" is -z.
            assert -seg[:, 2].min() + r <= TOOL_COLUMN_ABOVE_M + 1e-9, model.body_names[b]
            assert seg[:, 2].max() <= TOOL_COLUMN_BELOW_M + 1e-9, model.body_names[b]
            # The capsule bounds are loose (the gripper's corners are 78 mm off the axis).
            assert np.hypot(seg[:, 0], seg[:, 1]).max() <= radius, model.body_names[b]


def _one_obstacle(faucet, **kw):
    data = faucet.model_dump(mode="json")
    data["obstacles"] = [{**data["obstacles"][0], **kw}]
    return type(faucet).model_validate(data)


def test_column_obstacle_holds_every_tcp_whose_column_touches_the_obstacle():
    from lab.learn.demos import TOOL_COLUMN_ABOVE_M, tool_column_obstacles
    from lab.models.superquadric import cube_directions, surface_points
    from lab.scenario import load_scenario

    sc = load_scenario(SCENARIO_DIR / "faucet_obstacle.yaml")
    start, goal = sc.T_base_start()[:3, 3], sc.T_base_pregrasp()[:3, 3]
    for kw in ({}, {"shape": "superquadric", "exponents": [4, 4, 4], "rpy_deg": [0, 0, 70]}):
        s2 = _one_obstacle(sc, **kw)
        (grown,) = tool_column_obstacles(s2, start, goal)
        assert grown.column_m == TOOL_COLUMN_ABOVE_M  # the start and goal stay outside
        assert grown.shape.C(start) > 0 and grown.shape.C(goal) > 0
        o = s2.obstacles[0]
        a = np.asarray(o.semi_axes_m)
        pts = surface_points(a, o.exponents, cube_directions(a, 7)) @ o.matrix()[:3, :3].T
        pts = pts + o.position_m
        # A TCP right under any surface point, the wrist touching it, is inside.
        for h in (0.0, 0.1, 0.2, TOOL_COLUMN_ABOVE_M - 1e-3):
            assert np.all(grown.shape.C(pts - [0.0, 0.0, h]) < 0.0), h
        # So is a TCP beside it within the tool's radius.
        side = pts.copy()
        side[:, :2] += (
            0.05
            * (pts[:, :2] - o.position_m[:2])
            / np.maximum(np.linalg.norm(pts[:, :2] - o.position_m[:2], axis=1, keepdims=True), 1e-9)
        )
        assert np.all(grown.shape.C(side) < 0.0)


def test_a_column_that_would_swallow_the_goal_is_shortened():
    from lab.learn.demos import TOOL_COLUMN_ABOVE_M, tool_column_obstacles
    from lab.scenario import load_scenario

    sc = load_scenario(SCENARIO_DIR / "faucet_obstacle.yaml")
    start, goal = sc.T_base_start()[:3, 3], sc.T_base_pregrasp()[:3, 3]
    above_goal = [float(goal[0]), float(goal[1]), float(goal[2]) + 0.3]
    (grown,) = tool_column_obstacles(_one_obstacle(sc, position_m=above_goal), start, goal)
    assert grown.column_m < TOOL_COLUMN_ABOVE_M
    assert grown.shape.C(goal) > 0.0


@pytest.mark.parametrize("n", [(1, 1), (2, 2), (4, 4), (1, 4), (10, 3)])
def test_the_rounded_cross_section_holds_the_whole_box(n):
    """The ellipse the planner puts in place of a box-like cross-section goes through the box's
    outermost boundary points and holds every one of them (it has no flat face to stall at)."""
    from lab.learn.demos import circumscribing_ellipse_scale

    s = circumscribing_ellipse_scale(*n)
    a, b = 0.05, 0.03
    u = np.linspace(0.0, 2.0 * np.pi, 2001)
    x = a * np.sign(np.cos(u)) * np.abs(np.cos(u)) ** (1.0 / n[0])
    y = b * np.sign(np.sin(u)) * np.abs(np.sin(u)) ** (1.0 / n[1])
    r = (x / (s * a)) ** 2 + (y / (s * b)) ** 2
    assert r.max() <= 1.0 + 1e-6 and r.max() > 1.0 - 1e-3  # holds all, touches the corners
    assert (s == 1.0) == (n == (1, 1))


def test_side_copies_put_a_copy_beside_each_obstacle_on_the_other_side():
    from lab.learn.approach import side_copies

    start, goal = np.array([0.0, 0.0, 0.5]), np.array([0.6, 0.0, 0.5])
    ob = Superquadric([0.3, 0.0, 0.5], [0.05, 0.08, 0.05], [4, 4, 4])
    left = side_copies([ob], start, goal, "left")
    right = side_copies([ob], start, goal, "right")
    assert left[0] is ob and right[0] is ob  # the real obstacle stays in the set
    # "left" of the route seen from above (+y for a route along +x) is kept free: the copy is
    # on the right, one largest horizontal semi-axis away.
    assert left[1].center == pytest.approx([0.3, -0.08, 0.5])
    assert right[1].center == pytest.approx([0.3, 0.08, 0.5])
    # A copy that would hold the start is left out.
    near = Superquadric([0.02, 0.09, 0.5], [0.05, 0.1, 0.05])
    assert len(side_copies([near], start, goal, "left")) == 1


def test_volume_fields_carry_detour_variants_that_go_round_the_chosen_side():
    """A box square across a straight horizontal route: the volume dynamic field's detour
    variants go round the side they are named after and still clear the real box."""
    from lab.learn.approach import DETOUR_METHODS

    t = np.linspace(0.0, 2.0, 201)
    s = t / t[-1]
    start, goal = np.array([0.0, 0.0, 0.5]), np.array([0.8, 0.0, 0.5])
    Y = start + (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None] * (goal - start)
    dmp = DMP(n_basis=50, K=1050.0).fit(t, Y)
    ob = Superquadric([0.4, 0.0, 0.5], [0.08, 0.08, 0.08], [1, 1, 4])  # as the column rounds it
    cands = plan_candidates(dmp, start, goal, [ob], TABLE2, dt=0.002)
    assert {m for m, c in cands.items() if c.variants is not None} == set(DETOUR_METHODS)
    # The dynamic field goes round; the static one, a gradient field, stalls in front of the box
    # (a local minimum of its potential plus the DMP's attractor) with or without the copy.
    m = "volume_dynamic"
    for side, sign in (("left", 1.0), ("right", -1.0)):
        v = cands[m].variants.rollout(side)
        assert v.method == m and v.planner["detour"] == side and v.planner["virtual_copies"] == 1
        assert v.min_C > 0.0 and v.end_error_pct < 0.1  # clears the real box, reaches the goal
        near = np.abs(v.Y[:, 0] - 0.4) < 0.05  # beside the box: left of the route is +y
        assert sign * v.Y[near, 1].min() > 0.05, (m, side)


def test_gain_variants_scale_the_volume_fields_strength_only():
    """After its detours a volume field is tried with its strength (A, lam) scaled: the other
    parameters, the obstacles and the goal stay; a stronger field bends the route further."""
    from lab.learn.approach import DETOUR_SIDES, GAIN_SCALES, STRENGTH, VARIANTS

    t = np.linspace(0.0, 2.0, 201)
    s = t / t[-1]
    start, goal = np.array([0.0, 0.0, 0.5]), np.array([0.8, 0.0, 0.5])
    Y = start + (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None] * (goal - start)
    dmp = DMP(n_basis=50, K=1050.0).fit(t, Y)
    ob = Superquadric([0.4, 0.02, 0.5], [0.08, 0.08, 0.08], [1, 1, 4])
    cands = plan_candidates(dmp, start, goal, [ob], TABLE2, dt=0.002)
    for m, key in STRENGTH.items():
        base = cands[m]
        detour = [base.variants.rollout(v) for v in VARIANTS[len(DETOUR_SIDES) :]]
        for k, v in zip(GAIN_SCALES, detour, strict=True):
            assert v.planner["variant"] == f"gains x{k:g}" and v.planner["gain_scale"] == k
            assert v.planner["detour"] is None and "virtual_copies" not in v.planner
            assert v.planner["gains"][key] == pytest.approx(k * TABLE2[m][key])
            others = {p: x for p, x in v.planner["gains"].items() if p != key}
            assert others == {p: x for p, x in TABLE2[m].items() if p != key}
        weak, strong = detour
        dev = [np.abs(c.Y[:, 1]).max() for c in (weak, base, strong)]
        assert dev[0] < dev[1] < dev[2], (m, dev)
