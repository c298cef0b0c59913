"""An edited trajectory file is refused before anything moves, with the reason: one made faster
than a joint's data-sheet speed, and one bent into the obstacle of an obstacle scenario."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from lab import cli
from lab.export.limits import export_limits
from lab.export.run import run_trajectory
from lab.export.trajectory import Trajectory
from lab.export.verify import check_trajectory
from lab.paths import SCENARIO_DIR

BOLT = SCENARIO_DIR / "bolt_m30_nylon.yaml"
BOX = SCENARIO_DIR / "bolt_m24_steel_box.yaml"


def test_a_file_sped_up_past_a_joint_speed_limit_is_refused(exported, tmp_path: Path) -> None:
    data = json.loads(exported.json.read_text())
    for p in data["joint_trajectory"]["points"]:  # the same path in 40 % of the time
        t = 0.4 * p["time_s"]
        p["time_s"] = t
        ns = round(t * 1e9)
        p["time_from_start"] = {"sec": ns // 10**9, "nanosec": ns % 10**9}
        p["velocities"] = [v / 0.4 for v in p["velocities"]]
    for e in data["gripper"] + data["phases"]:
        e["time_s"] *= 0.4
    fast = tmp_path / "bolt_m30_nylon.trajectory.json"
    fast.write_text(json.dumps(data))
    out = tmp_path / "out"
    code = cli.main(["run", str(BOLT), "--trajectory", str(fast), "--out", str(out)])
    report = json.loads((out / "bolt_m30_nylon.playback.json").read_text())
    assert code == 1
    assert not report["passed"] and report["stages"]["execute"]["ran"] is False
    speed = [f for f in report["failures"] if "data-sheet speed" in f]
    assert speed and speed[0].startswith("trajectory refused: A"), report["failures"]
    assert report["trajectory"]["refused"] is True


def _bent_into(traj: Trajectory, q_obs: np.ndarray, t_mid: float, width_s: float) -> Trajectory:
    """``traj`` with a smooth bump (cos², ``width_s`` wide at ``t_mid``) towards ``q_obs``."""
    x = np.clip((traj.t - t_mid) / width_s, -0.5, 0.5)
    w = np.cos(np.pi * x) ** 2
    k = int(np.argmin(np.abs(traj.t - t_mid)))
    q = traj.q + w[:, None] * (q_obs - traj.q[k])[None, :]
    qd = np.gradient(q, traj.t, axis=0)
    return Trajectory(
        traj.joint_names,
        traj.t,
        q,
        qd,
        np.gradient(qd, traj.t, axis=0),
        traj.gripper,
        traj.phases,
        traj.scenario,
        traj.scenario_sha256,
        traj.meta,
    )


@pytest.mark.slow
def test_a_file_bent_into_the_obstacle_is_refused(tmp_path: Path) -> None:
    from scipy.spatial.transform import Rotation

    from lab.check.collision_model import RobotCollisionModel
    from lab.export.command import plan_export
    from lab.sim.ik import IKSolver

    planned = plan_export(BOX, rate_hz=200.0)
    sc, traj = planned.source.scenario, planned.trajectory
    ob = sc.obstacles[0]
    centre = np.asarray(ob.position_m)
    # the approach sample whose TCP comes nearest the obstacle, and a posture with the TCP in it
    end = next(p.time_s for p in traj.phases if p.phase == "settle")
    m = traj.t <= end
    tcp = RobotCollisionModel().tcp_pose(traj.q[m])
    k = int(np.argmin(np.linalg.norm(tcp[:, :3, 3] - centre, axis=1)))
    solver = IKSolver()
    try:
        quat = Rotation.from_matrix(tcp[k, :3, :3]).as_quat()
        q_obs = np.asarray(solver.solve(centre, quat, seed=traj.q[k]).q)
    finally:
        solver.close()
    bent = _bent_into(traj, q_obs, float(traj.t[k]), 3.0)
    check = check_trajectory(sc, bent, export_limits(sc), planned.replanned.geometry)
    clip = [r for r in check.reasons if r.startswith("clearance:")]
    assert clip and ob.name in clip[0] and "penetrates" in clip[0], check.reasons
    assert check.obstacles.min_m is not None and check.obstacles.min_m < 0
    # the unedited file of the same plan is accepted, and lab run --trajectory says why not
    ok = check_trajectory(sc, traj, export_limits(sc), planned.replanned.geometry)
    assert ok.accepted, ok.reasons
    assert ok.obstacles.min_m is not None and ok.obstacles.min_m >= sc.checks.clearance_margin_m
    run = run_trajectory(sc, bent, file=tmp_path / "bent.json")
    assert not run.passed
    assert any(f.startswith("trajectory refused: clearance:") for f in run.report["failures"])
