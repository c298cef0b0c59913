"""Rerun recording of one run: the only module that imports rerun.

Why a separate observer: the executor and the learner hand back plain arrays;
:func:`recording_data` copies what is worth seeing from the stages' results into a
:class:`RecordingData` and :func:`write_recording` logs it, so recording never changes what is
simulated (STYLE.md item 13) and can be switched off (``--no-record``) without touching a stage.
Everything goes through an explicit ``rr.RecordingStream`` (never the global one), time-varying
data is sent in batches with ``send_columns`` over one ``sim_time`` timeline (DESIGN.md section 7:
per-step logging costs ~6x the simulation), the robot URDF is logged once as static through Rerun's
built-in loader and animated by joint transforms, and the default blueprint is built in code. The
file is written to a temporary name in the target directory and renamed, so a crash never leaves a
half-written ``.rrd`` under the real name.

Entity layout (all in the robot base frame, m):

- ``/<urdf robot name>/...``: the URDF geometry (built-in loader, static);
  ``/robot/joints/<joint>``: one Transform3D column per joint over ``sim_time``;
  ``/robot/base``: ties the URDF root frame to the world (identity, static).
- ``/world/bodies/<name>``: objects, fixtures and obstacles (Boxes3D / Ellipsoids3D /
  Cylinders3D), a Transform3D column when the body moves.
- ``/world/tcp``: the executed TCP path (static strip) and the TCP point over ``sim_time``.
- ``/world/demos/{approach,twist}/raw``: demonstrated TCP paths;
  ``/world/skill/gmr/{mean,band}``: the GMR mean path and its 2-sigma ellipsoids.
- ``/world/candidates/<method>``: the six approach candidates, one colour per method, the
  selected one thicker and labelled.
- ``/plots/twist/{raw,aligned,mean,gmr,gmr_band}``: turned angle (deg, up) against progress (%)
  as 2-D strips (demonstrations have their own clocks, so they are not put on ``sim_time``).
- ``/series/...``: rr.Scalars time series on ``sim_time`` (clearance, joints vs limits, twist
  angle, advance, slip, torques).
- ``/verdict`` and ``/provenance``: Markdown documents.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
import rerun.urdf as rru
from rerun.chunk import RrdReader
from scipy.spatial.transform import Rotation

from lab.models.robot import robot_description

if TYPE_CHECKING:
    from lab.execution import Execution
    from lab.sim.objects import BodyGeometry
    from lab.stage_results import PreparedSkill, RunResults

__all__ = [
    "METHOD_COLORS",
    "TIMELINE",
    "Body",
    "CandidatePath",
    "GMRBand",
    "JointMotion",
    "Part",
    "Profile",
    "RecordingData",
    "RecordingError",
    "Series",
    "check_recording",
    "entity_rows",
    "open_viewer",
    "recording_data",
    "viewer_command",
    "write_recording",
]

TIMELINE = "sim_time"
APPLICATION_ID = "screwlab"

#: One colour per approach method (DESIGN.md section 8 names), RGB.
METHOD_COLORS: dict[str, tuple[int, int, int]] = {
    "none": (150, 150, 150),
    "point_static": (31, 119, 180),
    "point_dynamic": (255, 127, 14),
    "steering": (44, 160, 44),
    "volume_static": (214, 39, 40),
    "volume_dynamic": (148, 103, 189),
}
SELECTED_RADIUS_M = 0.004
CANDIDATE_RADIUS_M = 0.0012


class RecordingError(ValueError):
    """A file that is not a readable Rerun recording (the CLI prints it and exits 2)."""


@dataclass(frozen=True, eq=False)
class Series:
    """Scalar time series on ``sim_time``.

    path : entity path under ``/series`` (e.g. ``"clearance/min_m"``).
    t : (n,) s. values : (n,) or (n, k); ``names`` labels the k lines.
    """

    path: str
    t: np.ndarray
    values: np.ndarray
    names: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class Part:
    """A primitive in its body's frame: ``shape`` box | ellipsoid | cylinder | mesh.

    half_sizes : (3,) m (a cylinder uses (radius, radius, half length) along its z).
    T_body_part : (4, 4) pose of the primitive in the body frame.
    vertices (n, 3) m and faces (m, 3) int: a mesh in the part frame (``shape="mesh"``).
    """

    shape: str
    half_sizes: np.ndarray
    T_body_part: np.ndarray = field(default_factory=lambda: np.eye(4))
    color: tuple[int, int, int] = (180, 180, 180)
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class Body:
    """A rigid body drawn from primitives; ``t``/``T_base_body_t`` animate it over ``sim_time``."""

    name: str
    parts: tuple[Part, ...]
    T_base_body: np.ndarray
    t: np.ndarray | None = None
    T_base_body_t: np.ndarray | None = None  # (n, 4, 4)


@dataclass(frozen=True, eq=False)
class JointMotion:
    """Joint values (rad or m) of the URDF's joints over ``sim_time``: t (n,), values (n, j)."""

    t: np.ndarray
    names: tuple[str, ...]
    values: np.ndarray


@dataclass(frozen=True, eq=False)
class CandidatePath:
    """One approach candidate: positions (n, 3) m; feasibility (None: not checked) and selection."""

    method: str
    positions: np.ndarray
    feasible: bool | None
    selected: bool


@dataclass(frozen=True, eq=False)
class GMRBand:
    """GMR mean path (L, 3) m and its positional covariance (L, 3, 3) m^2."""

    mean: np.ndarray
    cov: np.ndarray


@dataclass(frozen=True, eq=False)
class Profile:
    """Turned-angle curves for the 2-D twist plot: x progress %, y angle deg, one per curve."""

    raw: tuple[np.ndarray, ...] = ()  # each (n_i, 2)
    aligned: tuple[np.ndarray, ...] = ()
    mean: np.ndarray | None = None  # (L, 2)
    gmr: np.ndarray | None = None  # (L, 2)
    gmr_sigma_deg: np.ndarray | None = None  # (L,)


@dataclass(frozen=True, eq=False)
class RecordingData:
    """Everything the recording shows; any stage that did not run leaves its part empty."""

    scenario: str
    seed: int
    verdict_md: str
    provenance_md: str
    robot: JointMotion | None = None
    bodies: tuple[Body, ...] = ()
    tcp_t: np.ndarray | None = None
    tcp_positions: np.ndarray | None = None
    demos_approach: tuple[np.ndarray, ...] = ()
    demos_twist: tuple[np.ndarray, ...] = ()
    gmr: GMRBand | None = None
    candidates: tuple[CandidatePath, ...] = ()
    profile: Profile | None = None
    series: tuple[Series, ...] = ()


def _quat_xyzw(R: np.ndarray) -> np.ndarray:
    return Rotation.from_matrix(R).as_quat()


def _time(t: np.ndarray) -> rr.TimeColumn:
    return rr.TimeColumn(TIMELINE, duration=np.asarray(t, dtype=float))


def blueprint(data: RecordingData) -> rrb.Blueprint:
    """Default layout: the 3-D scene left; time series, twist profile and verdict right."""
    groups = sorted({s.path.split("/")[0] for s in data.series})
    plots = [rrb.TimeSeriesView(origin=f"/series/{g}", name=g.replace("_", " ")) for g in groups]
    right: list[rrb.Container | rrb.View] = []
    if plots:
        right.append(rrb.Tabs(*plots, name="time series"))
    if data.profile is not None:
        right.append(rrb.Spatial2DView(origin="/plots/twist", name="twist: turned deg vs %"))
    right.append(rrb.TextDocumentView(origin="/verdict", name="verdict"))
    scene = rrb.Spatial3DView(
        origin="/",
        name="scene",
        contents=["+ /**", "- /series/**", "- /plots/**", "- /verdict", "- /provenance"],
        overrides={_urdf_prefix() + "/collision_geometries": rrb.EntityBehavior(visible=False)},
    )
    return rrb.Blueprint(
        rrb.Horizontal(scene, rrb.Vertical(*right), column_shares=[3, 2]),
        collapse_panels=False,
    )


def _urdf_prefix() -> str:
    return "/" + rru.UrdfTree.from_file_path(robot_description().urdf).name


def _log_robot(rec: rr.RecordingStream, motion: JointMotion | None) -> None:
    urdf = robot_description().urdf
    rec.log_file_from_path(urdf, static=True)
    tree = rru.UrdfTree.from_file_path(urdf)
    rec.log(
        "robot/base",
        rr.Transform3D(parent_frame="tf#/", child_frame=tree.root_link().name),
        static=True,
    )
    if motion is None:
        return
    values = np.asarray(motion.values, dtype=float)
    for j, name in enumerate(motion.names):
        joint = tree.get_joint_by_name(name)
        if joint is None:
            raise ValueError(f"joint {name!r} is not in {urdf.name}")
        cols = joint.compute_transform_columns(values[:, j].tolist(), clamp=False)
        rec.send_columns(f"robot/joints/{name}", indexes=[_time(motion.t)], columns=cols)


def _log_parts(rec: rr.RecordingStream, path: str, parts: Sequence[Part]) -> None:
    by_shape: dict[str, list[Part]] = {}
    for p in parts:
        by_shape.setdefault(p.shape, []).append(p)
    meshes = by_shape.pop("mesh", [])
    for i, p in enumerate(meshes):
        if p.vertices is None or p.faces is None:
            raise ValueError(f"{path}: a mesh part needs vertices and faces")
        V = np.asarray(p.vertices, dtype=float) @ p.T_body_part[:3, :3].T + p.T_body_part[:3, 3]
        rec.log(
            f"{path}/mesh_{i}",
            rr.Mesh3D(
                vertex_positions=V,
                triangle_indices=np.asarray(p.faces, dtype=np.uint32),
                albedo_factor=p.color,
            ),
            static=True,
        )
    for shape, ps in by_shape.items():
        centers = [p.T_body_part[:3, 3] for p in ps]
        quats = [_quat_xyzw(p.T_body_part[:3, :3]) for p in ps]
        colors = [p.color for p in ps]
        half = np.array([p.half_sizes for p in ps], dtype=float)
        if shape == "box":
            arch = rr.Boxes3D(
                half_sizes=half,
                centers=centers,
                quaternions=quats,
                colors=colors,
                fill_mode="solid",
            )
        elif shape == "ellipsoid":
            arch = rr.Ellipsoids3D(
                half_sizes=half,
                centers=centers,
                quaternions=quats,
                colors=colors,
                fill_mode="solid",
            )
        elif shape == "cylinder":
            arch = rr.Cylinders3D(
                lengths=2.0 * half[:, 2],
                radii=half[:, 0],
                centers=centers,
                quaternions=quats,
                colors=colors,
                fill_mode="solid",
            )
        else:
            raise ValueError(f"unknown primitive {shape!r} (box | ellipsoid | cylinder | mesh)")
        rec.log(f"{path}/{shape}", arch, static=True)


def _log_bodies(rec: rr.RecordingStream, bodies: Sequence[Body]) -> None:
    for b in bodies:
        path = f"world/bodies/{b.name}"
        T = b.T_base_body
        rec.log(
            path,
            rr.Transform3D(translation=T[:3, 3], quaternion=_quat_xyzw(T[:3, :3])),
            static=True,
        )
        if b.t is not None and b.T_base_body_t is not None:
            Ts = np.asarray(b.T_base_body_t, dtype=float)
            rec.send_columns(
                path,
                indexes=[_time(b.t)],
                columns=rr.Transform3D.columns(
                    translation=Ts[:, :3, 3],
                    quaternion=Rotation.from_matrix(Ts[:, :3, :3]).as_quat(),
                ),
            )
        _log_parts(rec, path, b.parts)


def _band_ellipsoids(band: GMRBand, every: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    idx = np.arange(0, len(band.mean), max(1, every))
    centers, half, quats = [], [], []
    for i in idx:
        w, V = np.linalg.eigh(0.5 * (band.cov[i] + band.cov[i].T))
        if np.linalg.det(V) < 0:
            V[:, 0] = -V[:, 0]
        centers.append(band.mean[i])
        half.append(2.0 * np.sqrt(np.clip(w, 0.0, None)) + 1e-5)
        quats.append(_quat_xyzw(V))
    return np.array(centers), np.array(half), np.array(quats)


def _log_learning(rec: rr.RecordingStream, data: RecordingData) -> None:
    """Demonstrations, the GMR skill, the candidates and the twist profile."""
    if data.demos_approach:
        rec.log(
            "world/demos/approach/raw",
            rr.LineStrips3D(list(data.demos_approach), colors=(120, 120, 220), radii=0.001),
            static=True,
        )
    if data.demos_twist:
        rec.log(
            "world/demos/twist/raw",
            rr.LineStrips3D(list(data.demos_twist), colors=(120, 120, 220), radii=0.0005),
            static=True,
        )
    if data.gmr is not None:
        rec.log(
            "world/skill/gmr/mean",
            rr.LineStrips3D([data.gmr.mean], colors=(230, 50, 50), radii=0.001),
            static=True,
        )
        c, h, q = _band_ellipsoids(data.gmr, every=max(1, len(data.gmr.mean) // 25))
        rec.log(
            "world/skill/gmr/band",
            rr.Ellipsoids3D(
                centers=c, half_sizes=h, quaternions=q, colors=(230, 50, 50, 60), fill_mode="solid"
            ),
            static=True,
        )
    for cand in data.candidates:
        rgb = METHOD_COLORS.get(cand.method, (0, 0, 0))
        alpha = 110 if cand.feasible is False else 255
        label = cand.method + (" (selected)" if cand.selected else "")
        label += {None: " (not checked)", False: " (infeasible)", True: ""}[cand.feasible]
        rec.log(
            f"world/candidates/{cand.method}",
            rr.LineStrips3D(
                [cand.positions],
                colors=(*rgb, alpha),
                radii=SELECTED_RADIUS_M if cand.selected else CANDIDATE_RADIUS_M,
                labels=label,
                show_labels=cand.selected,
            ),
            static=True,
        )
    if data.profile is not None:
        _log_profile(rec, data.profile)


def _up(xy: np.ndarray) -> np.ndarray:
    xy = np.asarray(xy, dtype=float)
    return np.column_stack([xy[:, 0], -xy[:, 1]])  # 2-D views point y down


def _log_profile(rec: rr.RecordingStream, p: Profile) -> None:
    """The twist's turned angle against progress: demonstrations, aligned, mean, GMR band."""
    up = _up
    if p.raw:
        strips = [up(s) for s in p.raw]
        rec.log("plots/twist/raw", rr.LineStrips2D(strips, colors=(170, 170, 170)), static=True)
    if p.aligned:
        strips = [up(s) for s in p.aligned]
        rec.log("plots/twist/aligned", rr.LineStrips2D(strips, colors=(90, 120, 230)), static=True)
    if p.mean is not None:
        rec.log("plots/twist/mean", rr.LineStrips2D([up(p.mean)], colors=(40, 40, 40)), static=True)
    if p.gmr is not None:
        rec.log(
            "plots/twist/gmr",
            rr.LineStrips2D([up(p.gmr)], colors=(230, 50, 50), radii=0.6),
            static=True,
        )
        if p.gmr_sigma_deg is not None:
            s = 2.0 * np.asarray(p.gmr_sigma_deg, dtype=float)
            lo = np.column_stack([p.gmr[:, 0], p.gmr[:, 1] - s])
            hi = np.column_stack([p.gmr[:, 0], p.gmr[:, 1] + s])
            rec.log(
                "plots/twist/gmr_band",
                rr.LineStrips2D([up(lo), up(hi)], colors=(230, 50, 50, 120)),
                static=True,
            )


def _log_series(rec: rr.RecordingStream, series: Sequence[Series]) -> None:
    for s in series:
        values = np.asarray(s.values, dtype=float)
        if values.shape[0] != len(s.t):
            raise ValueError(f"series {s.path}: {values.shape[0]} values for {len(s.t)} times")
        path = f"series/{s.path}"
        if s.names:
            rec.log(path, rr.SeriesLines(names=list(s.names)), static=True)
        rec.send_columns(path, indexes=[_time(s.t)], columns=rr.Scalars.columns(scalars=values))


def write_recording(path: str | Path, data: RecordingData) -> Path:
    """Write ``data`` to ``path`` (``.rrd``) atomically: temp file in the same dir, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with rr.RecordingStream(
            APPLICATION_ID, recording_id=f"{data.scenario}-seed{data.seed}"
        ) as rec:
            rec.save(tmp, default_blueprint=blueprint(data))
            rec.send_recording_name(f"{data.scenario} (seed {data.seed})")
            rec.log(
                "verdict", rr.TextDocument(data.verdict_md, media_type="text/markdown"), static=True
            )
            rec.log(
                "provenance",
                rr.TextDocument(data.provenance_md, media_type="text/markdown"),
                static=True,
            )
            _log_robot(rec, data.robot)
            _log_bodies(rec, data.bodies)
            if data.tcp_positions is not None and data.tcp_t is not None:
                P = np.asarray(data.tcp_positions, dtype=float)
                rec.log(
                    "world/tcp/path",
                    rr.LineStrips3D([P], colors=(20, 20, 20), radii=0.0008),
                    static=True,
                )
                rec.send_columns(
                    "world/tcp/point",
                    indexes=[_time(data.tcp_t)],
                    columns=rr.Points3D.columns(positions=P),
                )
                rec.log(
                    "world/tcp/point",
                    rr.Points3D.from_fields(radii=0.006, colors=(255, 200, 0)),
                    static=True,
                )
            _log_learning(rec, data)
            _log_series(rec, data.series)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def entity_rows(path: str | Path) -> dict[str, dict[str, int]]:
    """Rows per entity read back from disk: ``{entity: {"static": n, "temporal": n}}``.

    Tests compare these with what was logged, so a recording that silently lost data fails.
    """
    rows: dict[str, dict[str, int]] = {}
    for chunk in check_recording(path).stream():
        r = rows.setdefault(chunk.entity_path, {"static": 0, "temporal": 0})
        r["static" if chunk.is_static else "temporal"] += chunk.num_rows
    return rows


def check_recording(path: str | Path) -> RrdReader:
    """Open ``path`` as a Rerun recording or raise :class:`RecordingError` (one line, no trace)."""
    p = Path(path)
    if not p.is_file():
        raise RecordingError(f"{p}: no such recording file")
    if p.suffix != ".rrd":
        raise RecordingError(f"{p}: expected a Rerun .rrd file")
    try:
        reader = RrdReader(p)
        if not reader.recordings():
            raise RecordingError(f"{p}: the file holds no recording")
    except RecordingError:
        raise
    except Exception as exc:  # the reader raises plain exceptions from Rust for corrupt files
        raise RecordingError(f"{p}: not a readable Rerun recording ({exc})") from exc
    return reader


def viewer_command(path: str | Path, web: bool = False) -> list[str]:
    """The rerun-sdk viewer command for a recording (``--web-viewer`` serves it in a browser)."""
    exe = Path(sys.executable).with_name("rerun")
    cmd = [str(exe)] if exe.exists() else [shutil.which("rerun") or "rerun"]
    if web:
        cmd.append("--web-viewer")
    cmd.append(str(Path(path)))
    return cmd


def open_viewer(path: str | Path, web: bool = False) -> int:
    """Run the viewer on a checked recording until the user closes it; returns its exit code."""
    check_recording(path)
    return subprocess.call(viewer_command(path, web))


# -- what a run's recording shows, built from the stages' results ---------------------------------

_BODY_COLORS = {"fixture": (110, 110, 120), "pedestal": (140, 140, 150), "floor": (200, 200, 200)}
_ARM_JOINTS = tuple(f"iiwa_joint_{i}" for i in range(1, 8))


def recording_data(results: RunResults, report: dict[str, Any]) -> RecordingData:
    """Copy what the stages produced into the recorder's plain-array form.

    ``report`` is the run's report as far as it is filled (the verdict text shown in the
    recording is the one the JSON file holds).
    """
    from lab import report as rep

    sc, skill = results.scenario, results.skill
    tcp_t = tcp_p = None
    if results.execution is not None and len(results.execution.trace.sim_time):
        tcp_t = np.asarray(results.execution.trace.sim_time)
        tcp_p = np.asarray(results.execution.trace.tcp_pos)
    demos = skill.demos if skill is not None else None
    gmr = None
    if skill is not None:
        gmr = GMRBand(np.asarray(skill.twist.mean[:, :3]), np.asarray(skill.twist.cov[:, :3, :3]))
    return RecordingData(
        scenario=sc.name,
        seed=sc.seed,
        verdict_md=rep.verdict_markdown(rep.to_jsonable(report)),
        provenance_md=rep.provenance_markdown(report),
        robot=_robot_motion(results),
        bodies=_bodies(results),
        tcp_t=tcp_t,
        tcp_positions=tcp_p,
        series=_series(results),
        demos_approach=tuple(np.asarray(d.position) for d in demos.approach) if demos else (),
        demos_twist=tuple(np.asarray(d.position) for d in demos.twist) if demos else (),
        gmr=gmr,
        candidates=_candidates(results, report),
        profile=_twist_profile(skill, sc.turn_sign) if skill is not None else None,
    )


def _robot_motion(results: RunResults) -> JointMotion | None:
    """The executed joint motion, or the robot standing at its start posture when nothing ran."""
    ex = results.execution
    if ex is not None and len(ex.trace.sim_time):
        tr = ex.trace
        return JointMotion(
            np.asarray(tr.sim_time),
            (*_ARM_JOINTS, "finger_joint_left", "finger_joint_right"),
            np.column_stack([np.asarray(tr.q), np.asarray(tr.fingers)]),
        )
    if results.reach is not None:
        q = np.asarray(results.reach.q_start, dtype=float)
        return JointMotion(np.zeros(1), _ARM_JOINTS, q[None, :])
    return None


def _candidates(results: RunResults, report: dict[str, Any]) -> tuple[CandidatePath, ...]:
    if results.plan is None:
        return ()
    rows = {c["method"]: c for c in report["approach"]["candidates"]}
    return tuple(
        CandidatePath(m, np.asarray(c.Y), rows[m]["feasible"], bool(rows[m]["selected"]))
        for m, c in results.plan.candidates.items()
    )


def _part(g: BodyGeometry, color: tuple[int, int, int]) -> Part | None:
    """One world collision shape as a recorder primitive (None: a shape it cannot draw)."""
    size = np.asarray(g.size, dtype=float)
    if g.shape == "box":
        return Part("box", size / 2, color=color)
    if g.shape == "ellipsoid":
        return Part("ellipsoid", size, color=color)
    if g.shape == "cylinder":
        return Part("cylinder", np.array([size[0], size[0], size[1] / 2]), color=color)
    if g.shape == "convex" and g.vertices is not None and g.faces is not None:
        return Part("mesh", size / 2, color=color, vertices=g.vertices, faces=g.faces)
    return None


def _body_color(g: BodyGeometry) -> tuple[int, int, int]:
    if g.name.startswith("obstacle"):
        return (220, 60, 60)
    if g.moving:
        return (230, 190, 60)
    return _BODY_COLORS.get(g.name, (160, 160, 160))


def _bodies(results: RunResults) -> tuple[Body, ...]:
    """World shapes as recorder bodies; the object's links move with the traced joints.

    A moving link's pose at trace time t: ``T_obj · Tz(advance) · Rz(angle) · T_obj⁻¹ · T_build``
    (the advance and turn joints act along and about the object's z; the trace measures both
    from the start of the execution, when the world was as built).
    """
    T_obj = results.scenario.T_base_object()
    T_inv = np.linalg.inv(T_obj)
    tr = results.execution.trace if results.execution is not None else None
    bodies = []
    for i, g in enumerate(results.world_geometry):
        part = _part(g, _body_color(g))
        if part is None:
            continue
        name = "".join(ch if ch.isalnum() or ch in "_-" else "_" for ch in g.name)
        T0 = np.asarray(g.T_base, dtype=float)
        t = Ts = None
        if g.moving and tr is not None and len(tr.sim_time):
            M = np.tile(np.eye(4), (len(tr.sim_time), 1, 1))
            ang = np.asarray(tr.object_angle, dtype=float)
            M[:, :3, :3] = Rotation.from_rotvec(np.outer(ang, [0.0, 0.0, 1.0])).as_matrix()
            M[:, 2, 3] = np.asarray(tr.object_advance)
            Ts = T_obj @ M @ (T_inv @ T0)
            t = np.asarray(tr.sim_time, dtype=float)
        bodies.append(Body(f"{name}_{i}", (part,), T0, t=t, T_base_body_t=Ts))
    return tuple(bodies)


def _with_bounds(x: np.ndarray, *bounds: float | np.floating) -> np.ndarray:
    """``x`` (k,) and one constant column per bound: a measured line with its limits."""
    return np.column_stack([x, *(np.full(len(x), b) for b in bounds)])


def _series(results: RunResults) -> tuple[Series, ...]:
    """Time series of the execution trace on ``sim_time`` (empty when nothing executed)."""
    if results.execution is None or not len(results.execution.trace.sim_time):
        return ()
    tr, sc = results.execution.trace, results.scenario
    t = np.asarray(tr.sim_time, dtype=float)
    margin = sc.checks.clearance_margin_m
    if sc.expect.min_clearance_m is not None:
        margin = sc.expect.min_clearance_m
    clear = np.asarray(tr.clearance, dtype=float)
    clear = np.where(np.isfinite(clear), clear, np.nan)
    out = [Series("clearance", t, _with_bounds(clear, margin), ("clearance_m", "margin_m"))]
    out += _joint_series(results.execution, t)
    angle = sc.turn_sign * np.degrees(np.asarray(tr.object_angle, dtype=float))
    adv = np.asarray(tr.object_advance, dtype=float) * 1000.0
    force = np.asarray(tr.grip_force, dtype=float)
    out += [
        Series(
            "twist/angle_deg",
            t,
            _with_bounds(angle, sc.task.turn_deg),
            ("turned_deg", "target_deg"),
        ),
        Series(
            "twist/advance_mm",
            t,
            _with_bounds(adv, sc.expected_advance_m * 1000.0),
            ("advance_mm", "expected_mm"),
        ),
        Series("twist/slip_deg", t, np.degrees(np.asarray(tr.slip, dtype=float)), ("slip_deg",)),
        Series(
            "grip/force_n", t, _with_bounds(force, sc.grasp.force_n), ("pad_force_n", "commanded_n")
        ),
        Series("grip/phase", t, np.asarray(tr.phase, dtype=float), ("phase_index",)),
    ]
    return tuple(out)


def _joint_series(execution: Execution, t: np.ndarray) -> list[Series]:
    """Each joint's angle against its range and its torque against the data sheet."""
    tr, f = execution.trace, execution.figures
    lower, upper = np.radians(f.joint_lower_deg), np.radians(f.joint_upper_deg)
    q = np.asarray(tr.q, dtype=float)
    tau = np.asarray(tr.joint_torque, dtype=float)
    tmax = np.asarray(f.max_joint_torque_nm, dtype=float)
    out = []
    for j in range(q.shape[1]):
        a = f"A{j + 1}"
        angles = np.degrees(_with_bounds(q[:, j], lower[j], upper[j]))
        out.append(Series(f"joints/{a}", t, angles, (f"{a}_deg", "lower_deg", "upper_deg")))
        torques = _with_bounds(tau[:, j], -tmax[j], tmax[j])
        out.append(Series(f"torques/{a}", t, torques, (f"{a}_nm", "min_nm", "max_nm")))
    return out


def _twist_profile(skill: PreparedSkill, sign: float) -> Profile:
    """Turned angle (deg, in the task's sense) against progress (%) for the 2-D twist plot."""
    tw, ch = skill.twist, skill.twist_channel

    def curve(X: np.ndarray) -> np.ndarray:
        a = np.asarray(X, dtype=float)[:, ch]
        return np.column_stack([np.linspace(0.0, 100.0, len(a)), sign * np.degrees(a - a[0])])

    raw = []
    for d in skill.demos.twist:
        X = d.pose6()
        X[:, 3:6] -= 2 * np.pi * np.round((X[0, 3:6] - tw.mean[0, 3:6]) / (2 * np.pi))
        raw.append(curve(X))
    return Profile(
        raw=tuple(raw),
        aligned=tuple(curve(a) for a in tw.aligned),
        mean=curve(np.mean(tw.aligned, axis=0)),
        gmr=curve(tw.mean),
        gmr_sigma_deg=np.degrees(np.sqrt(np.clip(tw.cov[:, ch, ch], 0.0, None))),
    )
