"""The PyBullet world of one scenario: robot, fixture, pedestal, object + thread, obstacles.

``build_world`` loads everything into a caller-owned DIRECT client; ``World`` holds the handles,
the ``(body, link) -> semantic name`` map that contact reports and the FCL checker share, the
static collision geometry for FCL, and the per-step thread coupling (``World.step``). The world
description (what is where) is built once; the caller owns the simulation lifecycle.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as pb

from lab.models.objects import object_model
from lab.scenario import Scenario
from lab.sim.objects import (
    BodyGeometry,
    ObjectBodies,
    StaticBody,
    load_object,
    load_obstacle,
    load_scene,
)
from lab.sim.robot import RobotModel, load_robot
from lab.sim.screw_thread import ScrewThread
from lab.tightening import seating

DT = 1.0 / 240.0
GRAVITY = (0.0, 0.0, -9.81)


@dataclass
class World:
    """Handles of one built scenario world (all poses in the robot base frame, SI units)."""

    client: int
    scenario: Scenario
    robot: RobotModel
    object: ObjectBodies
    thread: ScrewThread
    #: Static bodies by semantic name: "fixture", "pedestal", "floor", "bottle_neck" (bottle).
    statics: dict[str, int]
    #: Obstacle bodies by the scenario's obstacle name.
    obstacles: dict[str, int]
    #: ``(body, link) -> name`` for every link of every body (robot links by URDF link name,
    #: object links "bolt_head"/"bolt_shank"/"cap"/"faucet_tab"/..., "fixture", "pedestal",
    #: "floor", "obstacle:<name>").
    names: dict[tuple[int, int], str]
    #: Collision shapes for FCL: static scene plus the object links (``moving=True``) at build.
    geometry: list[BodyGeometry]
    #: The gripped part is round (:func:`is_round_part`): held by friction alone, its pad
    #: friction anchored and its pad contacts rebuilt while it turns (lab.sim.runner).
    round_part: bool = False
    dt: float = DT
    solver_iterations: int = 50
    steps: int = 0

    # -- handles ------------------------------------------------------------------------------
    @property
    def fixture(self) -> int:
        return self.statics["fixture"]

    @property
    def pedestal(self) -> int:
        return self.statics["pedestal"]

    @property
    def object_body(self) -> int:
        return self.object.body

    @property
    def turn_joint(self) -> int:
        return self.object.turn_joint

    @property
    def advance_joint(self) -> int:
        return self.object.advance_joint

    @property
    def part_link(self) -> int:
        """Link index of the gripped part (hex head, cap, faucet tab) in ``object_body``."""
        return self.object.part_link

    # -- simulation ---------------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """``n`` physics steps of ``dt``, each preceded by the thread coupling update."""
        for _ in range(n):
            # The thread was synced after the previous step (or at construction).
            self.thread.update(resync=False)
            pb.stepSimulation(physicsClientId=self.client)
            self.thread.sync()
            self.steps += 1

    def set_solver_iterations(self, n: int) -> None:
        """Contact solver iterations (the executor uses 200 while the pads touch the part)."""
        if not isinstance(n, int) or n < 1:
            raise ValueError(f"solver iterations must be an integer >= 1, got {n!r}")
        pb.setPhysicsEngineParameter(numSolverIterations=n, physicsClientId=self.client)
        self.solver_iterations = n

    def object_angle(self) -> float:
        """Signed rotation of the object about its +z since the start [rad], unwrapped."""
        return self.thread.angle()

    def object_advance(self) -> float:
        """Signed displacement of the object along its +z since the start [m]."""
        return self.thread.advance()

    def thread_coupling_error(self) -> float:
        """``advance - lead * angle`` [m]; µm-level while the thread works."""
        return self.thread.coupling_error()

    def end_stop_exceeded(self) -> bool:
        """True once the faucet handle has passed its end stop (latched; False for threads)."""
        return self.thread.end_stop_exceeded()

    def part_pose(self) -> np.ndarray:
        """``T_base_part`` (4, 4): the gripped part's centre (on the axis, at grip height)."""
        s = pb.getLinkState(
            self.object.body,
            self.object.part_link,
            computeForwardKinematics=True,
            physicsClientId=self.client,
        )
        # Our templates put each link's inertial origin at its shape centre, unrotated.
        T = np.eye(4)
        T[:3, :3] = np.array(pb.getMatrixFromQuaternion(s[1])).reshape(3, 3)
        T[:3, 3] = s[0]
        return T

    def geometry_now(self) -> list[BodyGeometry]:
        """``geometry`` with the moving object links at their current poses."""
        out: list[BodyGeometry] = []
        for g in self.geometry:
            if not g.moving:
                out.append(g)
                continue
            s = pb.getLinkState(
                g.body, g.link, computeForwardKinematics=True, physicsClientId=self.client
            )
            T = np.eye(4)
            T[:3, :3] = np.array(pb.getMatrixFromQuaternion(s[5])).reshape(3, 3)
            T[:3, 3] = s[4]
            # Shape centre sits at the BodyGeometry's offset along the link's z (link frame on
            # the object origin at build): reuse the build-time offset in the object frame.
            T0 = self.scenario.T_base_object()
            dz = float((T0[:3, :3].T @ (g.T_base[:3, 3] - T0[:3, 3]))[2])
            T[:3, 3] = T[:3, 3] + T[:3, :3] @ np.array([0.0, 0.0, dz])
            out.append(
                BodyGeometry(
                    g.name,
                    g.shape,
                    g.size,
                    T,
                    g.body,
                    g.link,
                    True,
                    g.vertices,
                    g.faces,
                    g.exponents,
                )
            )
        return out

    def remove(self) -> None:
        """Remove this world's bodies from the client (the client stays the caller's)."""
        if pb.isConnected(self.client):
            bodies = {b for b, _ in self.names}
            for b in sorted(bodies, reverse=True):
                pb.removeBody(b, physicsClientId=self.client)
        self.names = {}

    close = remove

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.remove()


def _hold_robot(robot: RobotModel) -> None:
    """Default motors: hold the arm at its pose with data-sheet torques, fingers fully open.

    The executor replaces these; they only keep an idle robot from sagging onto the scene.
    """
    q = robot.arm_q()
    for j, qi, tau in zip(robot.arm, q, robot.max_torque, strict=True):
        pb.setJointMotorControl2(
            robot.body,
            j,
            pb.POSITION_CONTROL,
            targetPosition=float(qi),
            force=float(tau),
            physicsClientId=robot.client,
        )
    for j in robot.fingers:
        pb.resetJointState(robot.body, j, robot.finger_stroke, 0.0, physicsClientId=robot.client)
        pb.setJointMotorControl2(
            robot.body,
            j,
            pb.POSITION_CONTROL,
            targetPosition=robot.finger_stroke,
            force=robot.finger_force,
            physicsClientId=robot.client,
        )


def build_world(
    scenario: Scenario,
    client: int,
    *,
    with_obstacles: bool = True,
    solver_iterations: int = 50,
) -> World:
    """Load the scenario's world into ``client`` (a DIRECT client the caller owns).

    Sets gravity, ``dt = 1/240 s`` and the solver iterations; loads the robot at the origin
    (arm at q = 0, held; fingers open), the fixture and pedestal, the object with its thread
    (and the faucet's end stop), and the obstacles unless ``with_obstacles`` is False.

    The filled URDFs and meshes go to a temporary folder that is deleted before this returns:
    PyBullet reads them while loading and never again, so no world leaves files behind.
    """
    if not pb.isConnected(client):
        raise ValueError(f"PyBullet client {client} is not connected")
    with tempfile.TemporaryDirectory(prefix=f"screwlab_{scenario.name}_") as tmp:
        return _build(scenario, client, Path(tmp), with_obstacles, solver_iterations)


def is_round_part(client: int, body: int, link: int) -> bool:
    """True for a part held by friction alone on an implicit round shape (a cap's cylinder):
    not a box or mesh, so SAT cannot clip its pad contacts afresh every step."""
    shape = pb.getCollisionShapeData(body, link, physicsClientId=client)
    return shape[0][2] not in (pb.GEOM_BOX, pb.GEOM_MESH)


def _anchor_pad_friction(robot: RobotModel, obj: ObjectBodies, client: int) -> None:
    """Static friction that holds, not creeps, between the pads and a round part (call for
    round parts only).

    Bullet solves friction on velocities alone, so a sticking contact still drifts by the
    solver's residual every step; a cap held by friction alone, with the arm and a tilted
    thread pulling at it, crept out of the pads. A friction anchor keeps a contact's touching
    points and pulls them back together, within the same Coulomb bound (docs/traps.md,
    friction creep). Seen without it: a cap on a fixture tilted 15 deg about x slipped 2.2 deg
    per grip, the free-yaw cap tilted 20 deg about y 2.6 deg (0.4 and 1.2 deg with it); held at
    0.95 of its Coulomb bound a cap crept 5.1 deg over a 90 deg turn (1.6 deg with it). Only
    round parts: on SAT-clipped faces (hex, tab) the anchor pulls across the clipped polygon
    and locked a hex at 60 N with 350 N on a pad.
    """
    pb.changeDynamics(obj.body, obj.part_link, frictionAnchor=1, physicsClientId=client)
    for finger in robot.fingers:
        pb.changeDynamics(robot.body, finger, frictionAnchor=1, physicsClientId=client)


def _screw_thread(scenario: Scenario, obj: ObjectBodies, client: int) -> ScrewThread:
    """The turn/advance coupling of the loaded object, with the kind's end stop if it has one."""
    return ScrewThread(
        client=client,
        body=obj.body,
        turn_joint=obj.turn_joint,
        advance_joint=obj.advance_joint,
        lead_m_per_rad=obj.lead_m_per_rad,
        friction_torque_nm=obj.friction_torque_nm,
        stop_range_rad=object_model(scenario).stop_range_rad(scenario.turn_sign),
        dt=DT,
        seating=seating(scenario),
    )


def _build(
    scenario: Scenario,
    client: int,
    tmpdir: Path,
    with_obstacles: bool,
    solver_iterations: int,
) -> World:
    """``build_world`` with the folder the filled templates and meshes are written to."""
    pb.setGravity(*GRAVITY, physicsClientId=client)
    pb.setTimeStep(DT, physicsClientId=client)
    # SAT collision between bodies loaded with SAT features (the robot and the object): a pad's
    # contact with a hex head or a tab is clipped from the face polygons every step, so every
    # cached manifold point gets a fresh normal. With GJK alone Bullet's persistent manifold
    # keeps each old point's world normal while pads and part turn together, and those stale
    # normals lock the part against the pads (docs/traps.md, stale contact normals).
    pb.setPhysicsEngineParameter(
        numSolverIterations=solver_iterations, enableSAT=1, physicsClientId=client
    )
    robot = load_robot(client)
    _hold_robot(robot)
    names: dict[tuple[int, int], str] = {(robot.body, j): n for j, n in robot.link_names.items()}
    geometry: list[BodyGeometry] = []
    statics: dict[str, int] = {}

    floor_shape = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=client)
    floor = pb.createMultiBody(0.0, floor_shape, physicsClientId=client)
    statics["floor"] = floor
    names[(floor, -1)] = "floor"
    scene: list[StaticBody] = load_scene(scenario, client, tmpdir)
    for s in scene:
        statics[s.name] = s.body
        names[(s.body, -1)] = s.name
        geometry.append(s.geometry)

    obj = load_object(scenario, client, tmpdir)
    for link, n in obj.link_names.items():
        names[(obj.body, link)] = n
    geometry.extend(obj.geometry)
    # The thread replaces the contact between the object and what it is screwed into.
    for s in scene:
        for link in obj.link_names:
            pb.setCollisionFilterPair(obj.body, s.body, link, -1, 0, physicsClientId=client)

    obstacles: dict[str, int] = {}
    for o in scenario.obstacles if with_obstacles else ():
        s = load_obstacle(o, client, tmpdir)
        obstacles[o.name] = s.body
        names[(s.body, -1)] = s.name
        geometry.append(s.geometry)

    round_part = is_round_part(client, obj.body, obj.part_link)
    if round_part:
        _anchor_pad_friction(robot, obj, client)
    thread = _screw_thread(scenario, obj, client)
    world = World(
        client=client,
        scenario=scenario,
        robot=robot,
        object=obj,
        thread=thread,
        statics=statics,
        obstacles=obstacles,
        names=names,
        geometry=geometry,
        round_part=round_part,
        solver_iterations=solver_iterations,
    )
    world.set_solver_iterations(solver_iterations)
    return world
