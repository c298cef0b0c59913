"""The three formats carry one motion: CSV and ROS 2 YAML (and JSON) interpolated at the same
times give the same joints and the same gripper command; each reads back what was written."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from lab.export.formats import TrajectoryFileError, read_trajectory, write_trajectory


def test_csv_and_yaml_carry_the_same_motion(exported) -> None:
    a, b = read_trajectory(exported.csv), read_trajectory(exported.yaml)
    assert a.scenario == b.scenario and a.scenario_sha256 == b.scenario_sha256
    assert a.joint_names == b.joint_names == tuple(f"lbr_A{i}" for i in range(1, 8))
    times = np.random.default_rng(0).uniform(0.0, b.duration, 2000)
    qa = np.column_stack([np.interp(times, a.t, a.q[:, j]) for j in range(7)])
    qb = np.column_stack([np.interp(times, b.t, b.q[:, j]) for j in range(7)])
    np.testing.assert_allclose(qa, qb, atol=2e-9)
    # as played (Hermite through positions and velocities): the CSV's velocities are finite
    # differences, which round the acceleration steps of TOPP-RA's timing by a few µrad
    np.testing.assert_allclose(a.at(times)[0], b.at(times)[0], atol=2e-5)
    # the gripper command in force agrees except within one 5 ms sample of a command
    ev = np.array([e.time_s for e in b.gripper])
    away = np.min(np.abs(times[:, None] - ev[None, :]), axis=1) > 1.0 / 200.0
    ga, gb = a.gripper_state(times[away]), b.gripper_state(times[away])
    for i, j in zip(ga, gb, strict=True):
        ea, eb = a.gripper[i], b.gripper[j]
        assert (ea.action, ea.width_m, ea.force_n) == pytest.approx(
            (eb.action, eb.width_m, eb.force_n)
        )
    assert [p.phase for p in a.phases] == [p.phase for p in b.phases]


def test_the_json_holds_the_yaml_points_and_the_gripper_plan(exported) -> None:
    j, y = read_trajectory(exported.json), read_trajectory(exported.yaml)
    np.testing.assert_allclose(j.q, y.q, atol=1e-9)
    np.testing.assert_allclose(j.qd, y.qd, atol=1e-9)
    np.testing.assert_allclose(j.t, y.t, atol=1e-9)
    assert [p.phase for p in j.phases] == [
        "approach",
        "settle",
        "descend",
        "close",
        "twist",
        "release",
        "retract",
    ]
    assert [e.action for e in j.gripper] == ["open", "close", "open"]
    assert j.gripper[0].time_s == 0.0
    assert j.gripper[1].force_n == 100.0  # the scenario's grasp.force_n (default)
    # a dwell holds still: zero velocity while the gripper closes
    close = j.phases[3]
    m = (j.t > close.time_s + 1e-6) & (j.t < j.phases[4].time_s - 1e-6)
    assert np.count_nonzero(m) > 10 and np.max(np.abs(j.qd[m])) == 0.0


def test_the_ros2_file_is_a_joint_trajectory_message(exported) -> None:
    """JSON text is YAML; the keys and types are trajectory_msgs/msg/JointTrajectory's, and
    every number has a decimal point (YAML 1.1 would read ``1e-05`` as text)."""
    text = exported.yaml.read_text()
    msg = json.loads(text)
    assert set(msg) == {"header", "joint_names", "points"}
    p = msg["points"][1]
    assert set(p) == {"positions", "velocities", "accelerations", "effort", "time_from_start"}
    assert set(p["time_from_start"]) == {"sec", "nanosec"}
    assert "e-" not in text and "e+" not in text


def test_each_format_reads_back_what_was_written(exported, tmp_path: Path) -> None:
    traj = read_trajectory(exported.json)
    for fmt in ("ros2", "csv", "json"):
        back = read_trajectory(write_trajectory(traj, tmp_path, fmt)[0])
        np.testing.assert_allclose(back.q, traj.q, atol=1e-9)
        np.testing.assert_allclose(back.t, traj.t, atol=1e-9)
        assert [e.action for e in back.gripper] == [e.action for e in traj.gripper]


def test_broken_files_are_named_in_one_line(exported, tmp_path: Path) -> None:
    csv = tmp_path / "x.trajectory.csv"
    csv.write_text("\n".join(exported.csv.read_text().splitlines()[1:]))
    with pytest.raises(TrajectoryFileError, match="line 1"):
        read_trajectory(csv)
    lonely = tmp_path / "bolt_m30_nylon.joint_trajectory.yaml"
    lonely.write_text(exported.yaml.read_text())
    with pytest.raises(TrajectoryFileError, match="no such file"):
        read_trajectory(lonely)  # its gripper file is missing
    data = json.loads(exported.json.read_text())
    data["gripper"][1]["action"] = "squeeze"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(TrajectoryFileError, match=r"gripper\[1\]\.action: got 'squeeze'"):
        read_trajectory(bad)
