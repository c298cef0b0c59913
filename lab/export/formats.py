"""The exported files: ROS 2 ``JointTrajectory`` YAML, CSV at a fixed rate, JSON; and reading
them back into a :class:`lab.export.trajectory.Trajectory` for playback.

Why the ROS 2 file is JSON text: JSON is YAML (``ros2 topic pub`` and a ``FollowJointTrajectory``
goal read it as YAML), and the lab parses YAML only for scenarios (docs/architecture.md
§Dependency rules), so writing the message as JSON with YAML-1.1-safe numbers (always a decimal
point, never a bare exponent) keeps one file readable by both without a second YAML reader.
Every file is written atomically (:func:`lab.report.write_text_atomic`).
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from lab.export.trajectory import SCHEMA, GripperEvent, PhaseMark, Trajectory
from lab.measurements import PHASES
from lab.report import write_text_atomic

FORMATS = ("ros2", "csv", "json")
#: Decimals of every number in the CSV and ROS 2 files (1e-9 rad, 1e-9 s).
DECIMALS = 9


class TrajectoryFileError(ValueError):
    """A trajectory file that cannot be read: one line naming file, place and problem."""

    def __init__(self, file: str | Path, where: str, problem: str) -> None:
        self.file, self.where, self.problem = str(file), where, problem
        super().__init__(
            f"{Path(file).name}: {where}: {problem}" if where else f"{file}: {problem}"
        )

    def __reduce__(self) -> tuple:
        return type(self), (self.file, self.where, self.problem)


def _num(x: float) -> str:
    return f"{float(x):.{DECIMALS}f}"


def _duration(t: float) -> dict[str, int]:
    ns = round(float(t) * 1e9)
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def file_names(scenario: str, fmt: str) -> list[str]:
    """The files an export of ``fmt`` writes (the trajectory first), without the certificate."""
    if fmt == "ros2":
        return [f"{scenario}.joint_trajectory.yaml", f"{scenario}.gripper.yaml"]
    return [f"{scenario}.trajectory.{fmt}"]


def certificate_name(scenario: str, fmt: str) -> str:
    return f"{scenario}.{fmt}.certificate.json"


# -- writing ------------------------------------------------------------------------------------


def _list(a: np.ndarray) -> str:
    return "[" + ", ".join(_num(x) for x in a) + "]"


def ros2_text(traj: Trajectory) -> str:
    """``trajectory_msgs/msg/JointTrajectory`` as JSON-compatible YAML, one point per line."""
    names = ", ".join(json.dumps(n) for n in traj.joint_names)
    lines = [
        "{",
        '  "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},',
        f'  "joint_names": [{names}],',
        '  "points": [',
    ]
    n = len(traj.t)
    for i in range(n):
        d = _duration(traj.t[i])
        lines.append(
            f'    {{"positions": {_list(traj.q[i])}, "velocities": {_list(traj.qd[i])}, '
            f'"accelerations": {_list(traj.qdd[i])}, "effort": [], '
            f'"time_from_start": {{"sec": {d["sec"]}, "nanosec": {d["nanosec"]}}}}}'
            + ("," if i < n - 1 else "")
        )
    lines += ["  ]", "}"]
    return "\n".join(lines) + "\n"


def _events(traj: Trajectory) -> list[dict[str, Any]]:
    return [
        {
            "time_s": e.time_s,
            "time_from_start": _duration(e.time_s),
            "action": e.action,
            "width_m": e.width_m,
            "speed_m_s": e.speed_m_s,
            "force_n": e.force_n,
            # control_msgs/action/GripperCommand goal: pad gap [m] and force [N]
            "goal": {"command": {"position": e.width_m, "max_effort": e.force_n}},
        }
        for e in traj.gripper
    ]


def _header(traj: Trajectory) -> dict[str, Any]:
    return {
        "schema": SCHEMA,
        "scenario": traj.scenario,
        "scenario_sha256": traj.scenario_sha256,
        **traj.meta,
    }


def gripper_text(traj: Trajectory, trajectory_file: str) -> str:
    """The gripper commands and phases that go with a ROS 2 trajectory file (JSON)."""
    data = {
        **_header(traj),
        "joint_trajectory_file": trajectory_file,
        "events": _events(traj),
        "phases": [{"time_s": p.time_s, "phase": p.phase} for p in traj.phases],
    }
    return json.dumps(_finite(data), indent=1) + "\n"


def csv_text(traj: Trajectory) -> str:
    """One row per sample: time, seven joint positions, the gripper command in force, phase."""
    buf = io.StringIO()
    head = _header(traj)
    buf.write(
        f"# {SCHEMA} scenario={traj.scenario} scenario_sha256={traj.scenario_sha256} "
        f"rate_hz={head.get('rate_hz')} joints={head.get('joint_naming')}\n"
    )
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(
        [
            "time_s",
            *traj.joint_names,
            "gripper_close",
            "gripper_width_m",
            "gripper_speed_m_s",
            "gripper_force_n",
            "phase",
        ]
    )
    g = traj.gripper_state(traj.t)
    marks = np.array([p.time_s for p in traj.phases])
    ph = np.clip(np.searchsorted(marks, traj.t + 1e-9, side="right") - 1, 0, len(marks) - 1)
    for i in range(len(traj.t)):
        e = traj.gripper[g[i]] if g[i] >= 0 else None
        grip = (
            [1 if e.action == "close" else 0, _num(e.width_m), _num(e.speed_m_s), _num(e.force_n)]
            if e is not None
            else ["", "", "", ""]
        )
        w.writerow(
            [_num(traj.t[i]), *(_num(x) for x in traj.q[i]), *grip, traj.phases[ph[i]].phase]
        )
    return buf.getvalue()


def _finite(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def json_data(traj: Trajectory) -> dict[str, Any]:
    """Metadata, the ROS 2 message (as data) and the gripper commands and phases."""
    return _finite(
        {
            **_header(traj),
            "joint_trajectory": {
                "joint_names": list(traj.joint_names),
                "points": [
                    {
                        "positions": traj.q[i].tolist(),
                        "velocities": traj.qd[i].tolist(),
                        "accelerations": traj.qdd[i].tolist(),
                        "time_from_start": _duration(traj.t[i]),
                        "time_s": float(traj.t[i]),
                    }
                    for i in range(len(traj.t))
                ],
            },
            "gripper": _events(traj),
            "phases": [{"time_s": p.time_s, "phase": p.phase} for p in traj.phases],
        }
    )


def write_trajectory(traj: Trajectory, out: Path, fmt: str) -> list[Path]:
    """Write ``traj`` as ``fmt`` into ``out``; returns the written files (trajectory first)."""
    names = file_names(traj.scenario, fmt)
    if fmt == "ros2":
        paths = [
            write_text_atomic(out / names[0], ros2_text(traj)),
            write_text_atomic(out / names[1], gripper_text(traj, names[0])),
        ]
    elif fmt == "csv":
        paths = [write_text_atomic(out / names[0], csv_text(traj))]
    elif fmt == "json":
        text = json.dumps(json_data(traj), separators=(",", ":")) + "\n"
        paths = [write_text_atomic(out / names[0], text)]
    else:
        raise ValueError(f"format {fmt!r}: expected one of {', '.join(FORMATS)}")
    return paths


# -- reading ------------------------------------------------------------------------------------


def _read_text(path: Path) -> str:
    """The file's UTF-8 text; a missing or unreadable file is a one-line error naming it."""
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise TrajectoryFileError(path, "", "no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise TrajectoryFileError(path, "", f"cannot be read ({exc})") from None


def _load_json(path: Path, what: str) -> Any:
    text = _read_text(path)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise TrajectoryFileError(
            path, f"line {exc.lineno}", f"got invalid text ({exc.msg}); expected {what}"
        ) from None


def _get(data: Any, key: str, path: Path, where: str = "") -> Any:
    if not isinstance(data, dict) or key not in data:
        raise TrajectoryFileError(path, where or key, f"missing; expected the key {key!r}")
    return data[key]


def _array(value: Any, shape_tail: int | None, path: Path, where: str) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TrajectoryFileError(path, where, "got non-numbers; expected numbers") from None
    if shape_tail is not None and (a.ndim != 2 or a.shape[1] != shape_tail):
        raise TrajectoryFileError(
            path, where, f"got shape {a.shape}; expected rows of {shape_tail} values"
        )
    if not np.all(np.isfinite(a)):
        raise TrajectoryFileError(path, where, "got a non-finite value; expected finite numbers")
    return a


def _events_from(items: Any, path: Path, where: str) -> tuple[GripperEvent, ...]:
    if not isinstance(items, list):
        raise TrajectoryFileError(path, where, "expected a list of gripper commands")
    out = []
    for k, e in enumerate(items):
        w = f"{where}[{k}]"
        action = _get(e, "action", path, f"{w}.action")
        if action not in ("open", "close"):
            raise TrajectoryFileError(path, f"{w}.action", f"got {action!r}; expected open|close")
        vals = [
            _get(e, key, path, f"{w}.{key}")
            for key in ("time_s", "width_m", "speed_m_s", "force_n")
        ]
        nums = _array(vals, None, path, w)
        out.append(GripperEvent(float(nums[0]), action, *(float(x) for x in nums[1:])))
    return tuple(out)


def _phases_from(items: Any, path: Path, where: str) -> tuple[PhaseMark, ...]:
    if not isinstance(items, list) or not items:
        raise TrajectoryFileError(path, where, "expected a non-empty list of phases")
    out = []
    for k, p in enumerate(items):
        name = _get(p, "phase", path, f"{where}[{k}].phase")
        if name not in PHASES:
            raise TrajectoryFileError(
                path, f"{where}[{k}].phase", f"got {name!r}; expected one of {', '.join(PHASES)}"
            )
        out.append(PhaseMark(float(_get(p, "time_s", path, f"{where}[{k}].time_s")), name))
    return tuple(out)


def _points(
    msg: Any, path: Path
) -> tuple[tuple[str, ...], np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    names = tuple(_get(msg, "joint_names", path, "joint_names"))
    points = _get(msg, "points", path, "points")
    if not isinstance(points, list) or len(points) < 2:
        raise TrajectoryFileError(path, "points", "expected at least two points")
    t = []
    for k, p in enumerate(points):
        d = _get(p, "time_from_start", path, f"points[{k}].time_from_start")
        t.append(
            float(_get(d, "sec", path, f"points[{k}].time_from_start.sec"))
            + 1e-9 * float(_get(d, "nanosec", path, f"points[{k}].time_from_start.nanosec"))
        )
    q = _array(
        [_get(p, "positions", path, f"points[{k}].positions") for k, p in enumerate(points)],
        7,
        path,
        "points[].positions",
    )
    v = [p.get("velocities") if isinstance(p, dict) else None for p in points]
    qd = _array(v, 7, path, "points[].velocities") if all(x for x in v) else np.zeros_like(q)
    a = [p.get("accelerations") if isinstance(p, dict) else None for p in points]
    qdd = _array(a, 7, path, "points[].accelerations") if all(x for x in a) else np.zeros_like(q)
    return names, np.asarray(t), q, qd, qdd


def _trajectory(
    path: Path,
    head: Any,
    names: tuple[str, ...],
    t: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    events: tuple[GripperEvent, ...],
    phases: tuple[PhaseMark, ...],
) -> Trajectory:
    if _get(head, "schema", path) != SCHEMA:
        raise TrajectoryFileError(path, "schema", f"got {head.get('schema')!r}; expected {SCHEMA}")
    if len(names) != 7:
        raise TrajectoryFileError(path, "joint_names", f"got {len(names)} names; expected 7")
    if t[0] != 0.0 or np.any(np.diff(t) <= 0):
        raise TrajectoryFileError(path, "time", "expected times from 0, strictly increasing")
    meta = {k: v for k, v in head.items() if k in ("rate_hz", "joint_naming", "report_sha256")}
    return Trajectory(
        names,
        t,
        q,
        qd,
        qdd,
        events,
        phases,
        str(_get(head, "scenario", path)),
        str(_get(head, "scenario_sha256", path)),
        meta,
    )


def _read_json(path: Path) -> Trajectory:
    data = _load_json(path, "a screwlab trajectory JSON")
    names, t, q, qd, qdd = _points(_get(data, "joint_trajectory", path), path)
    events = _events_from(_get(data, "gripper", path), path, "gripper")
    phases = _phases_from(_get(data, "phases", path), path, "phases")
    return _trajectory(path, data, names, t, q, qd, qdd, events, phases)


def _read_ros2(path: Path) -> Trajectory:
    msg = _load_json(path, "the JointTrajectory text lab export writes")
    names, t, q, qd, qdd = _points(msg, path)
    stem = path.name.removesuffix(".joint_trajectory.yaml")
    if stem == path.name:
        raise TrajectoryFileError(
            path, "", "expected a file named <scenario>.joint_trajectory.yaml"
        )
    side = path.with_name(f"{stem}.gripper.yaml")
    data = _load_json(side, "the gripper commands lab export writes")
    events = _events_from(_get(data, "events", side), side, "events")
    phases = _phases_from(_get(data, "phases", side), side, "phases")
    return _trajectory(side, data, names, t, q, qd, qdd, events, phases)


def _read_csv(path: Path) -> Trajectory:
    text = _read_text(path)
    lines = text.splitlines()
    if not lines or not lines[0].startswith(f"# {SCHEMA} "):
        raise TrajectoryFileError(path, "line 1", f"expected the header '# {SCHEMA} scenario=...'")
    head: dict[str, Any] = {"schema": SCHEMA}
    for item in lines[0][2:].split()[1:]:
        k, _, v = item.partition("=")
        head[k] = v
    rows = list(csv.reader(lines[1:]))
    if len(rows) < 3 or len(rows[0]) != 13:
        raise TrajectoryFileError(path, "line 2", "expected a header of 13 columns and rows")
    names = tuple(rows[0][1:8])
    body = rows[1:]
    for k, r in enumerate(body):
        if len(r) != 13:
            raise TrajectoryFileError(path, f"line {k + 3}", f"got {len(r)} columns; expected 13")
    try:
        num = np.array([[float(x) for x in r[:8]] for r in body])
    except ValueError:
        raise TrajectoryFileError(
            path, "time/joints", "got a non-number; expected numbers"
        ) from None
    t, q = num[:, 0], num[:, 1:8]
    qd = np.gradient(q, t, axis=0) if len(t) > 2 else np.zeros_like(q)
    events: list[GripperEvent] = []
    last: tuple[str, ...] | None = None
    for k, r in enumerate(body):
        cmd = tuple(r[8:12])
        if cmd != last and cmd[0] != "":
            try:
                vals = [float(x) for x in cmd]
            except ValueError:
                raise TrajectoryFileError(
                    path, f"line {k + 3}", "gripper: expected numbers"
                ) from None
            action = "close" if vals[0] == 1 else "open"
            events.append(GripperEvent(float(t[k]), action, vals[1], vals[2], vals[3]))
        last = cmd
    phases: list[dict[str, Any]] = []
    for k, r in enumerate(body):
        if not phases or phases[-1]["phase"] != r[12]:
            phases.append({"time_s": float(t[k]), "phase": r[12]})
    return _trajectory(
        path,
        head,
        names,
        t,
        q,
        qd,
        np.zeros_like(q),
        tuple(events),
        _phases_from(phases, path, "phase"),
    )


def read_trajectory(path: str | Path) -> Trajectory:
    """Read any format lab export writes (by its name), checked on the way."""
    path = Path(path)
    if not path.exists():
        raise TrajectoryFileError(path, "", "no such file")
    if path.name.endswith(".joint_trajectory.yaml"):
        return _read_ros2(path)
    if path.suffix == ".csv":
        return _read_csv(path)
    if path.suffix == ".json":
        return _read_json(path)
    raise TrajectoryFileError(
        path, "", "got an unknown file type; expected *.joint_trajectory.yaml, *.csv or *.json"
    )
