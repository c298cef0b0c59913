"""World building: every scenario loads, names/geometry match PyBullet, grasp clears the fixture."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest
from scipy.spatial.transform import Rotation

from lab import catalog
from lab.models.objects import hex_prism_mesh, object_model
from lab.paths import SCENARIO_DIR
from lab.scenario import Scenario, load_scenario
from lab.sim.ik import IKSolver
from lab.sim.objects import MIN_INERTIA, superquadric_mesh
from lab.sim.world import DT, World, build_world

FILES = sorted(SCENARIO_DIR.glob("*.yaml"))
IDS = [f.stem for f in FILES]


@pytest.fixture
def client() -> Iterator[int]:
    c = pb.connect(pb.DIRECT)
    yield c
    pb.disconnect(c)


@pytest.fixture(scope="module")
def ik() -> Iterator[IKSolver]:
    with IKSolver() as solver:
        yield solver


def _build(path: Path, client: int, **kw: object) -> tuple[Scenario, World]:
    sc = load_scenario(path)
    return sc, build_world(sc, client, **kw)  # type: ignore[arg-type]


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_every_scenario_builds_its_world(path: Path, client: int) -> None:
    sc, w = _build(path, client)
    assert pb.getPhysicsEngineParameters(physicsClientId=client)["fixedTimeStep"] == DT
    # the gripped part starts where the TCP must be at the grasp
    np.testing.assert_allclose(w.part_pose()[:3, 3], sc.T_base_grasp()[:3, 3], atol=1e-9)
    names = set(w.names.values())
    assert {"fixture", "pedestal", "floor", "iiwa_link_4", "finger_left", "tcp"} <= names
    assert (
        w.names[(w.object_body, w.part_link)]
        == {
            "bolt": "bolt_head",
            "bottle_cap": "cap",
            "faucet": "faucet_tab",
        }[sc.object.kind]
    )
    assert {f"obstacle:{o.name}" for o in sc.obstacles} <= names
    assert set(w.obstacles) == {o.name for o in sc.obstacles}
    # every body and link in the client is named
    for b in range(pb.getNumBodies(physicsClientId=client)):
        body = pb.getBodyUniqueId(b, physicsClientId=client)
        for link in range(-1, pb.getNumJoints(body, physicsClientId=client)):
            assert (body, link) in w.names
    # the pedestal reaches the floor and the fixture's top face is the object origin
    lo, _ = pb.getAABB(w.pedestal, -1, physicsClientId=client)
    assert lo[2] == pytest.approx(0.0, abs=2e-3)  # AABB includes the collision margin
    T_obj = sc.T_base_object()
    beside = T_obj[:3, 3] + 0.025 * T_obj[:3, 0]  # off the axis, below the gripped part
    hit = pb.rayTest(
        (beside + 0.005 * T_obj[:3, 2]).tolist(),
        (beside - 0.02 * T_obj[:3, 2]).tolist(),
        physicsClientId=client,
    )[0]
    assert hit[0] == w.fixture
    top = float(T_obj[:3, 2] @ (np.array(hit[3]) - T_obj[:3, 3]))
    assert top == pytest.approx(0, abs=1.1e-3)  # rays see a Bullet cylinder's 1 mm margin
    # nothing starts in contact with the object (thread contacts are filtered out)
    pb.performCollisionDetection(physicsClientId=client)
    assert pb.getContactPoints(bodyA=w.object_body, physicsClientId=client) == ()
    w.step(24)
    assert w.steps == 24
    assert abs(w.object_angle()) < 1e-9 and abs(w.object_advance()) < 1e-9
    w.remove()
    assert pb.getNumBodies(physicsClientId=client) == 0


def test_without_obstacles(client: int) -> None:
    _, w = _build(SCENARIO_DIR / "faucet_obstacle.yaml", client, with_obstacles=False)
    assert w.obstacles == {}
    assert not any(n.startswith("obstacle:") for n in w.names.values())


@pytest.mark.parametrize("bad", [0, -3, 2.5], ids=["zero", "negative", "float"])
def test_bad_solver_iterations_are_refused(client: int, bad: object) -> None:
    _, w = _build(SCENARIO_DIR / "bolt_m20_nylon.yaml", client)
    with pytest.raises(ValueError, match="solver iterations"):
        w.set_solver_iterations(bad)  # type: ignore[arg-type]
    w.set_solver_iterations(200)
    assert pb.getPhysicsEngineParameters(physicsClientId=client)["numSolverIterations"] == 200


def test_disconnected_client_is_refused() -> None:
    sc = load_scenario(SCENARIO_DIR / "bolt_m20_nylon.yaml")
    with pytest.raises(ValueError, match="not connected"):
        build_world(sc, 12345)


@pytest.mark.parametrize(
    ("nylon", "steel"),
    [("bolt_m20_nylon", "bolt_m20_steel"), ("bolt_m24_nylon", "bolt_m24_steel")],
    ids=["M20", "M24"],
)
def test_material_sets_mass_and_friction(nylon: str, steel: str, client: int) -> None:
    out = {}
    for name in (nylon, steel):
        _, w = _build(SCENARIO_DIR / f"{name}.yaml", client)
        info = pb.getDynamicsInfo(w.object_body, w.part_link, physicsClientId=client)
        out[name] = (info[0], info[1], info[2])
        w.remove()
    ratio = catalog.MATERIALS["steel"].density / catalog.MATERIALS["nylon"].density
    assert out[steel][0] / out[nylon][0] == pytest.approx(ratio)
    assert out[nylon][1] == catalog.MATERIALS["nylon"].friction
    assert out[steel][1] == catalog.MATERIALS["steel"].friction
    spec = catalog.BOLTS[nylon[5:8].upper()]
    hexagon = math.sqrt(3) / 2 * spec.across_flats**2 * spec.head_height
    assert out[nylon][0] == pytest.approx(hexagon * catalog.MATERIALS["nylon"].density)
    assert min(out[nylon][2]) >= MIN_INERTIA  # light heads are clamped up


@pytest.mark.parametrize("size", ["M20", "M24", "M30"], ids=["M20", "M24", "M30"])
def test_hex_head_has_real_flats(size: str) -> None:
    spec = catalog.BOLTS[size]
    v, f = hex_prism_mesh(spec.across_flats, spec.head_height)
    assert v.shape == (12, 3) and f.shape == (20, 3)
    # flats at +-y: every vertex's |y| <= F/2 and four vertices lie on each flat
    assert np.max(np.abs(v[:, 1])) == pytest.approx(spec.across_flats / 2)
    assert np.sum(np.isclose(v[:, 1], spec.across_flats / 2)) == 4
    assert np.max(np.abs(v[:, 0])) == pytest.approx(spec.across_flats / math.sqrt(3))


@pytest.mark.parametrize("name", ["bolt_m20_nylon", "bolt_m30_nylon"], ids=["M20", "M30"])
def test_ray_across_the_head_hits_the_flats(name: str, client: int) -> None:
    sc, w = _build(SCENARIO_DIR / f"{name}.yaml", client)
    c = sc.T_base_grasp()[:3, 3]
    spec = catalog.BOLTS[sc.object.size]  # type: ignore[union-attr]
    for axis, expected in ((1, spec.across_flats / 2), (0, spec.across_flats / math.sqrt(3))):
        d = sc.T_base_object()[:3, axis]
        start = c + 0.1 * d
        hit = pb.rayTest(start.tolist(), c.tolist(), physicsClientId=client)[0]
        assert (hit[0], hit[1]) == (w.object_body, w.part_link)
        dist = float(np.linalg.norm(np.array(hit[3]) - c))
        assert dist == pytest.approx(expected, abs=1.5e-3)  # convex margin


@pytest.mark.parametrize(
    ("axes", "exponents"),
    [((0.05, 0.04, 0.06), (1, 1, 1)), ((0.05, 0.03, 0.02), (4, 4, 2))],
    ids=["ellipsoid", "superquadric"],
)
def test_obstacle_mesh_lies_on_the_isopotential(axes: tuple, exponents: tuple) -> None:
    v, _ = superquadric_mesh(axes, exponents)
    c = np.sum((v / np.array(axes)) ** (2 * np.array(exponents)), axis=1)
    np.testing.assert_allclose(c, 1.0, atol=1e-9)
    np.testing.assert_allclose(np.ptp(v, axis=0), 2 * np.array(axes), rtol=1e-9)


def test_obstacle_is_placed_and_rotated(client: int) -> None:
    sc, w = _build(SCENARIO_DIR / "faucet_obstacle.yaml", client)
    o = sc.obstacles[0]
    g = next(g for g in w.geometry if g.name == f"obstacle:{o.name}")
    assert g.shape == "ellipsoid" and g.size == tuple(o.semi_axes_m)
    np.testing.assert_allclose(g.T_base, o.matrix())
    pos, orn = pb.getBasePositionAndOrientation(w.obstacles[o.name], physicsClientId=client)
    np.testing.assert_allclose(pos, o.position_m, atol=1e-9)
    np.testing.assert_allclose(Rotation.from_quat(orn).as_matrix(), o.matrix()[:3, :3], atol=1e-9)
    # a ray along the obstacle's rotated x axis hits its surface at the first semi-axis
    centre = np.array(o.position_m)
    ax = o.matrix()[:3, 0]
    hit = pb.rayTest((centre + 0.3 * ax).tolist(), centre.tolist(), physicsClientId=client)[0]
    assert hit[0] == w.obstacles[o.name]
    assert float(np.linalg.norm(np.array(hit[3]) - centre)) == pytest.approx(
        o.semi_axes_m[0], abs=1.5e-3
    )


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_finger_pads_clear_the_fixture_at_the_grasp(path: Path, client: int, ik: IKSolver) -> None:
    sc, w = _build(path, client)
    T = sc.T_base_grasp()
    res = ik.solve(T[:3, 3], Rotation.from_matrix(T[:3, :3]).as_quat())
    assert res.ok()
    w.robot.set_arm(res.q)
    half = object_model(sc).grip_width_m / 2
    for j in w.robot.fingers:
        pb.resetJointState(w.robot.body, j, half + 3e-3, 0.0, physicsClientId=client)
    pb.performCollisionDetection(physicsClientId=client)
    # finger tips are 12 mm below the TCP along the tool axis
    tcp, _ = w.robot.tcp_pose()
    tips = tcp + T[:3, 2] * catalog.TCP_ABOVE_FINGER_TIPS_M
    origin = sc.T_base_object()[:3, 3]
    height = float(sc.T_base_object()[:3, 2] @ (tips - origin))
    assert height > abs(sc.expected_advance_m) + 0.5 * catalog.FINGER_TIP_CLEARANCE_M
    # clearance measured by PyBullet between each finger and every static scene body
    for name, body in w.statics.items():
        if name == "floor":
            continue
        for j in w.robot.fingers:
            pts = pb.getClosestPoints(
                w.robot.body, body, 0.2, linkIndexA=j, linkIndexB=-1, physicsClientId=client
            )
            d = min(p[8] for p in pts)
            assert d > abs(sc.expected_advance_m), (name, j, d)
    # the pads 3 mm open do not touch the gripped part before closing (measured by GJK: the
    # world's SAT collision, which pads and part use, reports no distance between separated
    # shapes)
    pb.setPhysicsEngineParameter(enableSAT=0, physicsClientId=client)
    for j in w.robot.fingers:
        pts = pb.getClosestPoints(
            w.robot.body,
            w.object_body,
            0.05,
            linkIndexA=j,
            linkIndexB=w.part_link,
            physicsClientId=client,
        )
        assert min(p[8] for p in pts) > 0.0
    pb.setPhysicsEngineParameter(enableSAT=1, physicsClientId=client)


@pytest.mark.parametrize("path", FILES, ids=IDS)
def test_no_temp_folder_outlives_a_world(
    path: Path, client: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The filled templates and meshes are read while loading; the folder goes before return."""
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    sc, w = _build(path, client)
    assert list(tmp_path.iterdir()) == []
    w.step(5)  # the loaded bodies do not need the files
    assert np.isfinite(w.object_angle())
    with pytest.raises(ValueError, match="not connected"):
        build_world(sc, 12345)
    assert list(tmp_path.iterdir()) == []
    with w:
        pass
    assert pb.getNumBodies(physicsClientId=client) == 0
