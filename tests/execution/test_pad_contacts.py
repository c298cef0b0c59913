"""The pad contacts stay fresh while the gripped part turns (no stale persistent-manifold normals).

Bullet keeps a contact point's world normal from the step it was found; a part turning with
the pads never moves the point, so without fresh contacts (SAT features, lab.sim.world) the
normals turn with the part and a point 90 deg stale pushes the part across the thread's axis
(it saturated A4 on a 20 deg tilted fixture). The deviation is read just before the release,
when the part has turned the whole stroke in the grip.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pytest

from lab.execution import phases
from lab.scenario import Scenario
from lab.sim.ik import IKSolver
from lab.sim.runner import Runner

from .conftest import run, scenario


def _stalest_pad_normal_deg(runner: Runner) -> float:
    """The largest angle [deg] between a pad-part contact normal and its pad's face normal."""
    w, c = runner.world, runner.c
    worst = 0.0
    for f in runner.r.fingers:
        xyzw = pb.getLinkState(runner.r.body, f, physicsClientId=c)[5]
        face = np.array(pb.getMatrixFromQuaternion(xyzw)).reshape(3, 3)[:, 1]
        pts = pb.getContactPoints(
            bodyA=runner.r.body,
            bodyB=w.object_body,
            linkIndexA=f,
            linkIndexB=w.part_link,
            physicsClientId=c,
        )
        for p in pts:
            cos = min(abs(float(np.dot(p[7], face))), 1.0)
            worst = max(worst, math.degrees(math.acos(cos)))
    return worst


def _tilted_20_about_y() -> Scenario:
    sc = scenario("bolt_m20_tilted")
    data = sc.model_dump()
    data["object"]["pose"]["rpy_deg"] = [0.0, 20.0, 0.0]
    data["expect"]["regrasps"] = None
    return Scenario.model_validate(data)


@pytest.fixture(scope="module")
def tilted() -> Scenario:
    return _tilted_20_about_y()


def _twist_then_read(monkeypatch, sc: Scenario, ik: IKSolver) -> tuple[float, object]:
    """Run a 180 deg ideal twist; the stalest pad normal at the release, and the figures."""
    seen: list[float] = []
    release = phases.release

    def spy(runner: Runner, q_hold: np.ndarray, opening: float) -> None:
        seen.append(_stalest_pad_normal_deg(runner))
        release(runner, q_hold, opening)

    monkeypatch.setattr(phases, "release", spy)
    ex = run(sc, ik, turn_deg=180.0, duration_s=3.0)
    return max(seen), ex.figures


def test_pad_normals_stay_fresh_through_a_half_turn(monkeypatch, ik, tilted) -> None:
    stalest, f = _twist_then_read(monkeypatch, tilted, ik)
    assert f.executed and abs(f.turned_angle_deg - 180.0) < 3.0
    assert stalest <= 2.0  # SAT clips the hex's contact afresh every step
    # the arm does not fight the thread: no joint comes near its torque limit
    ratio = np.array(f.peak_joint_torque_nm) / np.array(f.max_joint_torque_nm)
    assert ratio.max() < 0.8, f.peak_joint_torque_nm
