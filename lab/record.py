"""Rerun recording of one run: the only module that imports rerun.

Why a separate observer: the executor and the learner hand back plain arrays;
:func:`recording_data` copies what is worth seeing from the stages' results into a
:class:`RecordingData` and :func:`write_recording` logs it, so recording never changes what is
simulated and can be switched off (``--no-record``) without touching a stage. Everything goes
through an explicit ``rr.RecordingStream`` (never the global one), time-varying data is sent in
batches with ``send_columns`` over one ``sim_time`` timeline (per-step logging costs several
times the simulation), the robot URDF is logged once as static through Rerun's built-in loader
(its primitives then made solid) and animated by joint transforms, and the layout is the
blueprint's, built in code (:func:`layout`), never the viewer's heuristics. The file is written
to a temporary name in the target directory and renamed, so a crash never leaves a
half-written ``.rrd`` under the real name.

Entity layout (all in the robot base frame, m; :func:`layout` takes a prefix so two recordings
can be shown side by side, ``lab.replay``):

- ``/<urdf robot name>/...``: the URDF geometry (built-in loader, static, solid);
  ``/robot/joints/<joint>``: one Transform3D column per joint over ``sim_time``;
  ``/robot/base``: ties the URDF root frame to the world (identity, static).
- ``/world/bodies/<name>``: objects, fixtures and obstacles, a Transform3D column when moving.
- ``/world/tcp/trail``: the executed TCP path, one segment per trace sample, shown up to the
  time cursor (it grows with time); ``/world/tcp/point``: the TCP now.
- ``/world/demos/{approach,twist}/raw``: demonstrated TCP paths (taught, i.e. offset, pose);
  ``/world/skill/gmr/{mean,band}``: the GMR twist transferred to the real object, 2-sigma band.
- ``/world/candidates/<method>``: the six approach candidates, one fixed colour per method
  (:data:`METHOD_COLORS`), ``.../label`` a labelled point on each.
- ``/key``: the colour key (2-D). ``/plots/twist/{angle,deviation}``: the learned twist as
  2-D plots with drawn axes, ticks and units (progress %, deg).
- ``/series/<plot>/<line>``: rr.Scalars on ``sim_time``, one view per plot (:data:`PLOT_TITLES`).
- ``/phases`` (StateChange) and ``/events`` (TextLog): the execution phases on ``sim_time``.
- ``/verdict`` and ``/provenance``: Markdown documents.
"""

from __future__ import annotations

import functools
import json
import math
import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Callable, Sequence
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
from lab.record_tightening import log_tightening, tightening_view

if TYPE_CHECKING:
    from lab.execution import Execution
    from lab.sim.objects import BodyGeometry
    from lab.stage_results import PreparedSkill, RunResults

__all__ = [
    "APPLICATION_ID",
    "METHOD_COLORS",
    "PLOT_TITLES",
    "TIMELINE",
    "Body",
    "CandidatePath",
    "GMRBand",
    "JointMotion",
    "Line",
    "Part",
    "Phase",
    "Plot",
    "Profile",
    "RecordingData",
    "RecordingError",
    "check_recording",
    "entity_rows",
    "layout",
    "plot_title",
    "recording_data",
    "write_recording",
]

TIMELINE = "sim_time"
APPLICATION_ID = "screwlab"

RGB = tuple[int, int, int]

#: One fixed colour per approach method (tab10), RGB; no other entity uses these.
METHOD_COLORS: dict[str, RGB] = {
    "none": (127, 127, 127),
    "point_static": (31, 119, 180),
    "point_dynamic": (255, 127, 14),
    "steering": (44, 160, 44),
    "volume_static": (214, 39, 40),
    "volume_dynamic": (148, 103, 189),
}
OBSTACLE_COLOR: RGB = (227, 119, 194)  # pink
TCP_COLOR: RGB = (23, 190, 207)  # cyan, drawn thicker than any candidate
GMR_COLOR: RGB = (140, 86, 75)  # brown
GMR_BAND_COLOR = (196, 156, 148, 150)  # light brown: the mean stays visible on it
DEMO_COLOR: RGB = (188, 189, 34)  # olive
OBJECT_COLOR: RGB = (230, 190, 60)
#: Time series: the measured line, and every limit, target or commanded value in grey.
MEASURED_COLOR: RGB = (20, 60, 160)
LIMIT_COLOR: RGB = (150, 150, 150)

SELECTED_RADIUS_M = 0.0018
CANDIDATE_RADIUS_M = 0.001
TCP_RADIUS_M = 0.0026

#: View titles of the time-series plots (unit in the title); joints/torques A1..A7 are added.
PLOT_TITLES: dict[str, str] = {
    "twist/turned_angle": "turned angle [deg] vs target",
    "twist/advance": "axial advance [mm] vs expected",
    "twist/slip": "slip [deg]",
    "grip/force": "pad force [N] vs commanded (while closed)",
    "clearance": "clearance [mm] vs margin",
}
for _j in range(1, 8):
    PLOT_TITLES[f"joints/A{_j}"] = f"A{_j} [deg] vs limits"
    PLOT_TITLES[f"torques/A{_j}"] = f"A{_j} torque [Nm] vs data sheet"
_TASK_PLOTS = ("twist/turned_angle", "twist/advance", "twist/slip", "grip/force", "clearance")


def plot_title(path: str) -> str:
    """The view title (with unit) of the plot at ``/series/<path>``."""
    return PLOT_TITLES.get(path, path)


class RecordingError(ValueError):
    """A file that is not a readable Rerun recording (the CLI prints it and exits 2)."""


@dataclass(frozen=True, eq=False)
class Line:
    """One entity of a plot: ``t (n,)`` s on ``sim_time``, ``values (n,)`` (NaN: a gap).

    ``names``: ``values`` is ``(n, k)``, k lines of one colour under these legend names (the
    limits of a plot share one entity: one log call, not k).
    """

    name: str
    t: np.ndarray
    values: np.ndarray
    color: RGB = MEASURED_COLOR
    width: float = 1.5
    names: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class Plot:
    """A time-series view: ``path`` under ``/series`` (a key of :data:`PLOT_TITLES`), its lines."""

    path: str
    lines: tuple[Line, ...]


@dataclass(frozen=True)
class Phase:
    """An execution phase beginning at ``t`` s on ``sim_time``, e.g. "twist (grip 1)"."""

    t: float
    label: str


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
    color: tuple[int, ...] = (180, 180, 180)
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
    """GMR mean path (L, 3) m and its positional covariance (L, 3, 3) m^2, where it is drawn."""

    mean: np.ndarray
    cov: np.ndarray


@dataclass(frozen=True, eq=False)
class Profile:
    """Turned-angle curves for the 2-D twist plots: x progress %, y angle deg, one per curve."""

    raw: tuple[np.ndarray, ...] = ()  # each (n_i, 2)
    aligned: tuple[np.ndarray, ...] = ()
    mean: np.ndarray | None = None  # (L, 2)
    gmr: np.ndarray | None = None  # (L, 2)
    gmr_sigma_deg: np.ndarray | None = None  # (L,)


@dataclass(frozen=True, eq=False)
class RecordingData:
    """Everything the recording shows; any stage that did not run leaves its part empty.

    ``focus`` (3,) m: where the 3-D view looks (the object), None: the scene's centre;
    ``approach_start`` (3,) m: where the approach begins (the camera looks from its side).
    """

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
    plots: tuple[Plot, ...] = ()
    phases: tuple[Phase, ...] = ()
    focus: np.ndarray | None = None
    approach_start: np.ndarray | None = None
    #: The report's ``tightening`` block (lab/record_tightening.py draws it), or None.
    tightening: dict[str, Any] | None = None


def _quat_xyzw(R: np.ndarray) -> np.ndarray:
    return Rotation.from_matrix(R).as_quat()


def _time(t: np.ndarray) -> rr.TimeColumn:
    return rr.TimeColumn(TIMELINE, duration=np.asarray(t, dtype=float))


def _slug(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "_-" else "_" for ch in name)


# -- layout --------------------------------------------------------------------------------------


@functools.cache
def _urdf_tree() -> rru.UrdfTree:
    return rru.UrdfTree.from_file_path(robot_description().urdf)


def _urdf_name() -> str:
    return _urdf_tree().name


#: What the twist plots' views show of their 150 x 55 drawings (axes, ticks and titles).
_PLOT_BOUNDS = rrb.VisualBounds2D(x_range=[-16.0, 156.0], y_range=[-66.0, 16.0])
#: Entities that are not part of the 3-D scene.
_NOT_IN_SCENE = ("series", "plots", "key", "verdict", "provenance", "events", "phases", "layout")
#: Where the 3-D camera sits, seen from the object: distance (m) and elevation (deg) on the side
#: of the base-to-object line, a little beyond the object, so the arm, the object, the obstacle
#: and the candidates are all in the picture.
_EYE_DISTANCE_M = 1.1
_EYE_ELEVATION_DEG = 30.0
#: From the base-to-object direction, towards the side the approach starts on (seen from above).
_EYE_AZIMUTH_DEG = 65.0


@dataclass(frozen=True)
class PlotView:
    """One time-series view: ``/series/<path>``, its y range and the corner of its legend.

    The range is set, not left to the viewer, so a limit or target at the data's edge is not
    drawn on the plot's border (where it reads as an axis); the legend goes to the corner the
    lines leave emptiest.
    """

    path: str
    y_range: tuple[float, float] | None = None
    legend: str = "LeftTop"


@dataclass(frozen=True)
class LayoutHints:
    """What the blueprint is built from; stored in the recording (entity ``/layout``) so
    ``lab replay A.rrd B.rrd`` lays each side out as it is laid out alone."""

    plots: tuple[PlotView, ...] = ()
    profile: bool = False
    phases: bool = False
    focus: tuple[float, float, float] | None = None
    #: +1: the camera sits counter-clockwise of the base-to-object line (seen from above), -1: not.
    eye_side: float = 1.0
    #: The run tightened (a torque-angle tab).
    tightening: bool = False

    def to_json(self) -> str:
        return json.dumps(
            {
                "plots": [[p.path, p.y_range, p.legend] for p in self.plots],
                "profile": self.profile,
                "phases": self.phases,
                "focus": self.focus,
                "eye_side": self.eye_side,
                "tightening": self.tightening,
            }
        )

    @classmethod
    def from_json(cls, text: str) -> LayoutHints:
        d = json.loads(text)
        return cls(
            plots=tuple(
                PlotView(p, tuple(r) if r is not None else None, c)  # type: ignore[arg-type]
                for p, r, c in d["plots"]
            ),
            profile=bool(d["profile"]),
            phases=bool(d["phases"]),
            focus=tuple(d["focus"]) if d["focus"] is not None else None,  # type: ignore[arg-type]
            eye_side=float(d.get("eye_side", 1.0)),
            tightening=bool(d.get("tightening", False)),
        )

    def sharing_ranges(self, other: LayoutHints) -> LayoutHints:
        """These hints with each plot's y range widened to cover ``other``'s (a comparison
        shows both sides of a plot on one scale)."""
        theirs = {p.path: p.y_range for p in other.plots}
        plots = []
        for p in self.plots:
            r = theirs.get(p.path)
            if p.y_range is not None and r is not None:
                p = PlotView(p.path, (min(p.y_range[0], r[0]), max(p.y_range[1], r[1])), p.legend)
            plots.append(p)
        return LayoutHints(tuple(plots), self.profile, self.phases, self.focus, self.eye_side)


def _eye(focus: Sequence[float], side: float = 1.0) -> rrb.EyeControls3D:
    """An orbital camera on ``focus`` from :data:`_EYE_DISTANCE_M`, beside the arm on ``side``
    (+1 counter-clockwise of the base-to-object line seen from above, -1 clockwise)."""
    f = np.asarray(focus, dtype=float)
    out = f[:2] / (np.linalg.norm(f[:2]) or 1.0)
    az, el = np.radians(_EYE_AZIMUTH_DEG * side), np.radians(_EYE_ELEVATION_DEG)
    c, s = math.cos(az), math.sin(az)
    horiz = np.array([c * out[0] - s * out[1], s * out[0] + c * out[1], 0.0])
    d = math.cos(el) * horiz + np.array([0.0, 0.0, math.sin(el)])
    return rrb.EyeControls3D(
        kind="Orbital", position=f + _EYE_DISTANCE_M * d, look_target=f, eye_up=[0, 0, 1]
    )


def _scene_view(p: str, name: str, hints: LayoutHints) -> rrb.Spatial3DView:
    """The 3-D scene under ``p``: everything but the plots and texts, the TCP trail growing up to
    the time cursor, the camera on the hints' focus when given."""
    trail = f"{p}/world/tcp/trail"
    hidden = [f"- {p}/{h}/**" for h in _NOT_IN_SCENE] + [f"- {p}/{h}" for h in _NOT_IN_SCENE]
    return rrb.Spatial3DView(
        origin=p or "/",
        name=f"{name}scene (base frame, m)",
        contents=[f"+ {p}/**", *hidden],
        overrides={
            f"{p}/{_urdf_name()}/collision_geometries": rrb.EntityBehavior(visible=False),
            trail: rrb.VisibleTimeRanges(
                timeline=TIMELINE,
                start=rrb.TimeRangeBoundary.infinite(),
                end=rrb.TimeRangeBoundary.cursor_relative(),
            ),
        },
        eye_controls=_eye(hints.focus, hints.eye_side) if hints.focus is not None else None,
    )


def _series_view(p: str, pv: PlotView, *, legend: bool = True) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(
        origin=f"{p}/series/{pv.path}",
        name=plot_title(pv.path),
        axis_y=rrb.ScalarAxis(range=pv.y_range) if pv.y_range is not None else None,
        plot_legend=rrb.PlotLegend(
            corner=getattr(rrb.components.Corner2D, pv.legend), visible=legend
        ),
    )


def _task_tab(p: str, hints: LayoutHints, name: str) -> rrb.Container | None:
    views = [_series_view(p, pv) for s in _TASK_PLOTS for pv in hints.plots if pv.path == s]
    return rrb.Grid(*views, grid_columns=2, name="task figures") if views else None


def _group_tab(group: str, label: str) -> Callable[[str, LayoutHints, str], rrb.Container | None]:
    """A tab of a grid of the plots under ``/series/<group>/`` (one per joint), no legends:
    the title says what the blue line and the grey limits are."""

    def tab(p: str, hints: LayoutHints, name: str) -> rrb.Container | None:
        views = [
            _series_view(p, pv, legend=False)
            for pv in hints.plots
            if pv.path.startswith(group + "/")
        ]
        return rrb.Grid(*views, grid_columns=2, name=label) if views else None

    return tab


def _twist_tab(p: str, hints: LayoutHints, name: str) -> rrb.Container | None:
    if not hints.profile:
        return None
    return rrb.Vertical(
        rrb.Spatial2DView(
            origin=f"{p}/plots/twist/angle",
            name="learned twist: turned angle [deg] vs progress [%]",
            visual_bounds=_PLOT_BOUNDS,
        ),
        rrb.Spatial2DView(
            origin=f"{p}/plots/twist/deviation",
            name="learned twist: angle − GMR mean [deg] vs progress [%]",
            visual_bounds=_PLOT_BOUNDS,
        ),
        name="learned twist",
    )


def _tightening_tab(p: str, hints: LayoutHints, name: str) -> rrb.View | None:
    return tightening_view(p) if hints.tightening else None


def _verdict_tab(p: str, hints: LayoutHints, name: str) -> rrb.View:
    return rrb.TextDocumentView(origin=f"{p}/verdict", name=f"{name}verdict")


def _provenance_tab(p: str, hints: LayoutHints, name: str) -> rrb.View:
    return rrb.TextDocumentView(origin=f"{p}/provenance", name=f"{name}provenance")


#: The right-hand tabs, in order: ``build(prefix, hints, name)`` makes a tab under the entity
#: prefix (``name``: "A: " or "" to put in a title), or None when the recording has nothing for
#: it. One more tab is one more entry.
TABS: list[Callable[[str, LayoutHints, str], rrb.Container | rrb.View | None]] = [
    _task_tab,
    _group_tab("joints", "A1–A7 [deg]"),
    _group_tab("torques", "torques A1–A7 [Nm]"),
    _twist_tab,
    _tightening_tab,
    _verdict_tab,
    _provenance_tab,
]


def layout(
    prefix: str, hints: LayoutHints, *, title: str = "", active_tab: str | None = None
) -> rrb.Container:
    """One recording's views under entity ``prefix`` ("" for a file of its own).

    Left: the 3-D scene beside its colour key, over the phase lanes on ``sim_time``; right: the
    tabs of :data:`TABS` (task figures, A1..A7, torques, learned twist, verdict, provenance)
    over the event log. ``active_tab``: the first tab whose name contains it is shown (default:
    the first). ``title`` names the scene and the verdict (the two sides of a comparison).
    """
    p = prefix.rstrip("/")
    name = f"{title}: " if title else ""
    tabs = [t for t in (build(p, hints, name) for build in TABS) if t is not None]
    names = [str(t.name) for t in tabs]
    active = next((i for i, n in enumerate(names) if active_tab and active_tab in n), 0)
    key = rrb.Spatial2DView(origin=f"{p}/key", name="colour key", visual_bounds=_KEY_BOUNDS)
    left: list[rrb.Container | rrb.View] = [
        rrb.Horizontal(_scene_view(p, name, hints), key, column_shares=[4, 1])
    ]
    right: list[rrb.Container | rrb.View] = [rrb.Tabs(*tabs, active_tab=active)]
    if hints.phases:
        left.append(rrb.StateTimelineView(origin=f"{p}/phases", name="phases (sim_time)"))
        right.append(rrb.TextLogView(origin=f"{p}/events", name="events (sim_time)"))
    return rrb.Horizontal(
        rrb.Vertical(*left, row_shares=[5, 1][: len(left)]),
        rrb.Vertical(*right, row_shares=[4, 1][: len(right)]),
        column_shares=[5, 4],
    )


def layout_hints(data: RecordingData) -> LayoutHints:
    """The hints of a run's recording: its plots with their ranges, what else it shows."""
    return LayoutHints(
        plots=tuple(_plot_view(pl) for pl in data.plots),
        profile=data.profile is not None,
        phases=bool(data.phases),
        focus=tuple(float(v) for v in data.focus) if data.focus is not None else None,  # type: ignore[arg-type]
        eye_side=_eye_side(data.focus, data.approach_start),
        tightening=data.tightening is not None,
    )


def _eye_side(focus: np.ndarray | None, start: np.ndarray | None) -> float:
    """+1 when the approach starts counter-clockwise of the base-to-object line (seen from
    above), so the camera looks from there and the arm does not hide the approach; else -1."""
    if focus is None or start is None:
        return 1.0
    f, d = np.asarray(focus, dtype=float), np.asarray(start, dtype=float) - np.asarray(focus)
    return 1.0 if f[0] * d[1] - f[1] * d[0] >= 0.0 else -1.0


def hints_in(path: str | Path) -> LayoutHints:
    """The layout hints stored in the recording at ``path`` (entity ``/layout``)."""
    for chunk in check_recording(path).stream():
        if chunk.entity_path == "/layout":
            col = chunk.to_record_batch().column(_HINTS_FIELD).to_pylist()
            return LayoutHints.from_json(col[-1][0])
    raise RecordingError(f"{path}: the recording has no layout hints (written by an older lab?)")


_HINTS_FIELD = "hints"
_CORNERS = ("LeftTop", "RightTop", "LeftBottom", "RightBottom")


def _plot_view(pl: Plot) -> PlotView:
    """A plot's y range (all its lines, limits included, 8 % room) and its emptiest corner."""
    vals = [_line_values(pl, ln).reshape(len(ln.t), -1) for ln in pl.lines]
    finite = [v[np.isfinite(v)] for v in vals]
    finite = [f for f in finite if f.size]
    if not finite:
        return PlotView(pl.path)
    lo = min(float(f.min()) for f in finite)
    hi = max(float(f.max()) for f in finite)
    if pl.path == "clearance":
        lo = min(lo, 0.0)  # distances from zero, so the margin stands clear of the floor
    pad = 0.08 * (hi - lo) if hi > lo else max(1.0, abs(hi) * 0.1)
    y_range = (lo - pad, hi + pad)
    t0 = min(float(np.min(ln.t)) for ln in pl.lines)
    t1 = max(float(np.max(ln.t)) for ln in pl.lines)
    counts = dict.fromkeys(_CORNERS, 0)
    for ln, v in zip(pl.lines, vals, strict=True):
        t = np.asarray(ln.t, dtype=float)
        if len(t) == 2:  # a constant: sample it along the plot like a line is drawn
            t, v = np.linspace(t[0], t[1], 50), np.linspace(v[0], v[1], 50)
        u = (t - t0) / (t1 - t0) if t1 > t0 else np.full(len(t), 0.5)
        w = (v - y_range[0]) / (y_range[1] - y_range[0])
        for k in range(w.shape[1]):
            ok = np.isfinite(w[:, k])
            uu, ww = u[ok], w[ok, k]
            left, right, low, top = uu < 0.4, uu > 0.6, ww < 0.35, ww > 0.65
            counts["LeftTop"] += int(np.sum(left & top))
            counts["RightTop"] += int(np.sum(right & top))
            counts["LeftBottom"] += int(np.sum(left & low))
            counts["RightBottom"] += int(np.sum(right & low))
    legend = min(_CORNERS, key=lambda c: counts[c])  # ties: the order of _CORNERS
    return PlotView(pl.path, y_range, legend)


def blueprint(data: RecordingData) -> rrb.Blueprint:
    """The recording's default blueprint: :func:`layout`, side panels collapsed."""
    return panels(layout("", layout_hints(data)))


def panels(*parts: rrb.Container | rrb.View) -> rrb.Blueprint:
    """A blueprint around ``parts``: blueprint and selection panels collapsed, time panel on."""
    return rrb.Blueprint(
        *parts,
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=TIMELINE, play_state="paused"),
        auto_layout=False,
        auto_views=False,
    )


# -- logging -------------------------------------------------------------------------------------

_URDF_SHAPES = {"box": rr.Boxes3D, "cylinder": rr.Cylinders3D, "capsule": rr.Capsules3D}


@functools.cache
def _urdf_visual_shapes(tree: rru.UrdfTree) -> tuple[tuple[str, type], ...]:
    """(entity path, archetype) of every URDF visual the loader draws as a primitive.

    The loader gives primitives no fill mode (they render as see-through wireframes); the
    URDF says which primitive each visual is, in the order the loader numbers them.
    """
    out: list[tuple[str, type]] = []
    root = ET.parse(robot_description().urdf).getroot()
    for link in root.findall("link"):
        paths = tree.get_visual_geometry_paths(link.get("name", ""))
        for path, visual in zip(paths, link.findall("visual"), strict=False):
            geom = visual.find("geometry")
            kind = next(iter(geom), None) if geom is not None else None
            if kind is not None and kind.tag in _URDF_SHAPES:
                out.append((path, _URDF_SHAPES[kind.tag]))
    return tuple(out)


def _log_robot(rec: rr.RecordingStream, motion: JointMotion | None) -> None:
    rec.log_file_from_path(robot_description().urdf, static=True)
    tree = _urdf_tree()
    for path, arch in _urdf_visual_shapes(tree):
        rec.log(path, arch.from_fields(fill_mode="solid"), static=True)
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
            raise ValueError(f"joint {name!r} is not in {robot_description().urdf.name}")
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
        common = {"centers": centers, "quaternions": quats, "colors": colors, "fill_mode": "solid"}
        if shape == "box":
            arch: Any = rr.Boxes3D(half_sizes=half, **common)
        elif shape == "ellipsoid":
            arch = rr.Ellipsoids3D(half_sizes=half, **common)
        elif shape == "cylinder":
            arch = rr.Cylinders3D(lengths=2.0 * half[:, 2], radii=half[:, 0], **common)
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
    """Centres, 2-sigma half sizes and orientations (xyzw) of every ``every``-th covariance."""
    idx = np.arange(0, len(band.mean), max(1, every))
    C = np.asarray(band.cov, dtype=float)[idx]
    w, V = np.linalg.eigh(0.5 * (C + np.swapaxes(C, 1, 2)))
    V[np.linalg.det(V) < 0, :, 0] *= -1.0  # a rotation, not a reflection
    half = 2.0 * np.sqrt(np.clip(w, 0.0, None)) + 1e-5
    return np.asarray(band.mean, dtype=float)[idx], half, Rotation.from_matrix(V).as_quat()


#: Most points a drawn path keeps (a candidate comes at the DMP's 1 ms, 20 000 points and more).
_DRAWN_POINTS = 1500


def _drawn(P: np.ndarray) -> np.ndarray:
    """``P`` thinned to at most :data:`_DRAWN_POINTS` evenly spaced samples, both ends kept:
    at the DMP's speeds the dropped points lie within a fraction of a millimetre of the chord."""
    P = np.asarray(P, dtype=float)
    if len(P) <= _DRAWN_POINTS:
        return P
    idx = np.unique(np.linspace(0, len(P) - 1, _DRAWN_POINTS).round().astype(int))
    return P[idx]


def _label_point(P: np.ndarray, fraction: float) -> np.ndarray:
    """Where a path's label goes: the point at ``fraction`` of its length. Each method takes
    its own fraction (:func:`_label_fraction`), so labels of paths that run side by side sit
    apart along them instead of on top of each other."""
    P = np.asarray(P, dtype=float)
    if len(P) < 2:
        return P[0]
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))]
    if s[-1] <= 0:
        return P[len(P) // 2]
    return P[int(np.searchsorted(s, fraction * s[-1]).clip(0, len(P) - 1))]


def _label_fraction(method: str) -> float:
    """0.2 … 0.8 along the path, one step per method in :data:`METHOD_COLORS`' order."""
    names = list(METHOD_COLORS)
    i = names.index(method) if method in names else 0
    return 0.2 + 0.6 * i / max(1, len(names) - 1)


_STATE = {None: "not checked", False: "infeasible", True: "feasible"}


def _candidate_label(c: CandidatePath) -> str:
    return f"{c.method}{' (selected)' if c.selected else ''}: {_STATE[c.feasible]}"


def _log_learning(rec: rr.RecordingStream, data: RecordingData) -> None:
    """Demonstrations, the GMR skill, the candidates and the twist profile."""
    if data.demos_approach:
        rec.log(
            "world/demos/approach/raw",
            rr.LineStrips3D(list(data.demos_approach), colors=(*DEMO_COLOR, 150), radii=0.0006),
            static=True,
        )
    if data.demos_twist:
        rec.log(
            "world/demos/twist/raw",
            rr.LineStrips3D(list(data.demos_twist), colors=(*DEMO_COLOR, 150), radii=0.0004),
            static=True,
        )
    if data.gmr is not None:
        rec.log(
            "world/skill/gmr/mean",
            rr.LineStrips3D([data.gmr.mean], colors=GMR_COLOR, radii=0.0008),
            static=True,
        )
        c, h, q = _band_ellipsoids(data.gmr, every=max(1, len(data.gmr.mean) // 25))
        rec.log(
            "world/skill/gmr/band",
            rr.Ellipsoids3D(
                centers=c, half_sizes=h, quaternions=q, colors=(*GMR_COLOR, 90), fill_mode="solid"
            ),
            static=True,
        )
    for cand in data.candidates:
        rgb = METHOD_COLORS.get(cand.method, (0, 0, 0))
        alpha = 140 if cand.feasible is False else 255
        label = _candidate_label(cand)
        rec.log(
            f"world/candidates/{cand.method}",
            rr.LineStrips3D(
                [_drawn(cand.positions)],
                colors=(*rgb, alpha),
                radii=SELECTED_RADIUS_M if cand.selected else CANDIDATE_RADIUS_M,
                labels=label,
                show_labels=False,
            ),
            static=True,
        )
        rec.log(
            f"world/candidates/{cand.method}/label",
            rr.Points3D(
                [_label_point(cand.positions, _label_fraction(cand.method))],
                colors=rgb,
                radii=0.004,
                labels=cand.method + (" (selected)" if cand.selected else ""),
                show_labels=True,
            ),
            static=True,
        )
    if data.profile is not None:
        _log_profile(rec, data.profile)


#: The colour key's drawing: one row per item, a bar 10 units wide, rows 2.6 units apart.
_KEY_ROW, _KEY_BAR = 2.6, 10.0
#: What else the key names, after the six methods.
_KEY_OTHERS: tuple[tuple[str, RGB], ...] = (
    ("executed TCP path", TCP_COLOR),
    ("obstacle", OBSTACLE_COLOR),
    ("object", OBJECT_COLOR),
    ("GMR twist ± 2σ", GMR_COLOR),
    ("demonstrations", DEMO_COLOR),
)
_KEY_ITEMS = len(METHOD_COLORS) + len(_KEY_OTHERS)
_KEY_BOUNDS = rrb.VisualBounds2D(
    x_range=[-0.6, _KEY_BAR + 0.6], y_range=[-0.9, _KEY_ROW * _KEY_ITEMS - 0.5]
)
_KEY_TEXT: RGB = (40, 40, 40)


def _candidate_key(c: CandidatePath | None, method: str) -> str:
    if c is None:
        return method
    if c.selected:
        return f"{method}: selected"
    return f"{method}: {_STATE[c.feasible]}"


def _log_key(rec: rr.RecordingStream, data: RecordingData) -> None:
    """The colour key: a column of coloured bars, each with its name in dark text under it.

    The viewer centres a label under its point, so each name hangs from the middle of its bar's
    lower edge and never covers a bar; an infeasible candidate's bar is faded as in the scene.
    """
    by_method = {c.method: c for c in data.candidates}
    items: list[tuple[str, tuple[int, ...]]] = []
    for m, rgb in METHOD_COLORS.items():
        c = by_method.get(m)
        faded = c is not None and c.feasible is False
        items.append((_candidate_key(c, m), (*rgb, 140 if faded else 255)))
    items += list(_KEY_OTHERS)
    y = _KEY_ROW * np.arange(len(items))
    strips = np.stack([np.column_stack([[0.0, _KEY_BAR], [yi, yi]]) for yi in y])
    rec.log(
        "key/bars",
        rr.LineStrips2D(strips, colors=[c for _, c in items], radii=0.35),
        static=True,
    )
    rec.log(
        "key/names",
        rr.Points2D(
            np.column_stack([np.full(len(y), _KEY_BAR / 2), y + 0.35]),
            radii=0.01,
            colors=_KEY_TEXT,
            labels=[n for n, _ in items],
            show_labels=True,
        ),
        static=True,
    )


def _nice_ticks(lo: float, hi: float, n: int = 5) -> np.ndarray:
    span = hi - lo if hi > lo else 1.0
    raw = span / n
    mag = 10.0 ** math.floor(math.log10(raw))
    step = next(s * mag for s in (1.0, 2.0, 2.5, 5.0, 10.0) if s * mag >= raw)
    return np.arange(math.ceil(lo / step) * step, hi + step * 1e-9, step)


@dataclass(frozen=True)
class _Axes2D:
    """Data (x, y) to a 150 x 55 drawing (2-D views point y down); axes drawn at the edges.

    Wide, because the twist tab shows its two plots one above the other.
    """

    x0: float
    x1: float
    y0: float
    y1: float
    width: float = 150.0
    height: float = 55.0

    def map(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        u = (xy[:, 0] - self.x0) / (self.x1 - self.x0) * self.width
        v = -(xy[:, 1] - self.y0) / (self.y1 - self.y0) * self.height
        return np.column_stack([u, v])


def _log_axes(rec: rr.RecordingStream, path: str, ax: _Axes2D, x_title: str, y_title: str) -> None:
    """Axis lines, ticks with their values and the axis titles (units), as 2-D primitives."""
    W, H = ax.width, ax.height
    lines = [np.array([[0.0, 0.0], [W, 0.0]]), np.array([[0.0, 0.0], [0.0, -H]])]
    grid, pts, labels = [], [], []
    for x in _nice_ticks(ax.x0, ax.x1):
        u = float(ax.map(np.array([[x, ax.y0]]))[0, 0])
        lines.append(np.array([[u, 0.0], [u, 1.5]]))
        grid.append(np.array([[u, 0.0], [u, -H]]))
        pts.append([u, 3.0])
        labels.append(f"{x:g}")
    for y in _nice_ticks(ax.y0, ax.y1):
        v = float(ax.map(np.array([[ax.x0, y]]))[0, 1])
        lines.append(np.array([[-1.5, v], [0.0, v]]))
        grid.append(np.array([[0.0, v], [W, v]]))
        pts.append([-8.0, v - 1.5])
        labels.append(f"{y:g}")
    strips = np.stack(grid + lines)  # all two-point strips: numpy's fast path
    rec.log(
        f"{path}/axes/lines",
        rr.LineStrips2D(
            strips,
            colors=[(225, 225, 225)] * len(grid) + [(60, 60, 60)] * len(lines),
            radii=[0.1] * len(grid) + [0.2] * len(lines),
            draw_order=_Z_AXES,
        ),
        static=True,
    )
    pts += [[W / 2, 8.5], [0.0, -H - 7.0]]
    labels += [x_title, y_title]
    rec.log(
        f"{path}/axes/labels",
        rr.Points2D(
            pts,
            radii=0.05,
            colors=(40, 40, 40),
            labels=labels,
            show_labels=True,
            draw_order=_Z_AXES,
        ),
        static=True,
    )


#: 2-D draw order of the twist plots: band below the demonstrations, below the mean, axes on top.
_Z_BAND, _Z_DEMOS, _Z_MEAN, _Z_AXES = 10.0, 20.0, 30.0, 40.0


def _band_strips(ax: _Axes2D, x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """A filled band: one vertical segment per sample, as wide as the samples' spacing."""
    bottom = ax.map(np.column_stack([x, lo]))
    top = ax.map(np.column_stack([x, hi]))
    return np.stack([bottom, top], axis=1)  # (n, 2, 2)


def _log_profile(rec: rr.RecordingStream, p: Profile) -> None:
    """The learned twist: angle vs progress, and its deviation from the GMR mean (band filled)."""
    curves = [*p.raw, *p.aligned] + [c for c in (p.mean, p.gmr) if c is not None]
    if not curves:
        return
    ys = np.concatenate([np.asarray(c, dtype=float)[:, 1] for c in curves])
    lo, hi = float(np.nanmin(ys)), float(np.nanmax(ys))
    pad = 0.05 * (hi - lo if hi > lo else 1.0)
    ax = _Axes2D(0.0, 100.0, min(0.0, lo - pad), hi + pad)
    base = "plots/twist/angle"
    _log_axes(rec, base, ax, "progress [%]", "turned angle [deg]")
    if p.raw:
        rec.log(
            f"{base}/raw",
            rr.LineStrips2D(
                [ax.map(s) for s in p.raw], colors=(190, 190, 190), radii=0.25, draw_order=_Z_DEMOS
            ),
            static=True,
        )
    if p.aligned:
        rec.log(
            f"{base}/aligned",
            rr.LineStrips2D(
                [ax.map(s) for s in p.aligned],
                colors=(*DEMO_COLOR, 200),
                radii=0.25,
                draw_order=_Z_DEMOS,
            ),
            static=True,
        )
    if p.gmr is None:
        return
    g = np.asarray(p.gmr, dtype=float)
    s2 = 2.0 * np.asarray(p.gmr_sigma_deg if p.gmr_sigma_deg is not None else np.zeros(len(g)))
    width = 0.5 * ax.width / max(1, len(g) - 1)
    _log_gmr(rec, base, ax, g, s2, width)

    _log_deviation(rec, p, g, s2, width)


def _log_gmr(
    rec: rr.RecordingStream, base: str, ax: _Axes2D, mean: np.ndarray, s2: np.ndarray, width: float
) -> None:
    """The GMR mean (progress, angle) rows with its ±``s2`` band filled around it."""
    rec.log(
        f"{base}/gmr_band",
        rr.LineStrips2D(
            _band_strips(ax, mean[:, 0], mean[:, 1] - s2, mean[:, 1] + s2),
            colors=GMR_BAND_COLOR,
            radii=width,
            draw_order=_Z_BAND,
        ),
        static=True,
    )
    rec.log(
        f"{base}/gmr",
        rr.LineStrips2D([ax.map(mean)], colors=GMR_COLOR, radii=0.4, draw_order=_Z_MEAN),
        static=True,
    )


def _log_deviation(
    rec: rr.RecordingStream, p: Profile, g: np.ndarray, s2: np.ndarray, width: float
) -> None:
    """The aligned demonstrations' deviation from the GMR mean ``g`` with its 2σ band ``s2``:
    on this scale the band's width becomes readable."""
    base = "plots/twist/deviation"
    dev = [
        np.column_stack([a[:, 0], a[:, 1] - np.interp(a[:, 0], g[:, 0], g[:, 1])])
        for a in (np.asarray(c, dtype=float) for c in p.aligned)
    ]
    m = max([float(np.max(s2)) if len(s2) else 0.0] + [float(np.max(np.abs(d[:, 1]))) for d in dev])
    m = 1.1 * m if m > 0 else 1.0
    ax = _Axes2D(0.0, 100.0, -m, m)
    _log_axes(rec, base, ax, "progress [%]", "angle − GMR mean [deg]")
    _log_gmr(rec, base, ax, np.column_stack([g[:, 0], 0 * g[:, 0]]), s2, width)
    if dev:
        rec.log(
            f"{base}/aligned",
            rr.LineStrips2D(
                [ax.map(d) for d in dev], colors=(*DEMO_COLOR, 220), radii=0.25, draw_order=_Z_DEMOS
            ),
            static=True,
        )


def _line_values(pl: Plot, ln: Line) -> np.ndarray:
    """``ln``'s values as floats, (n,) or (n, k) for its n times, or ValueError naming it."""
    values = np.asarray(ln.values, dtype=float)
    shape = (len(ln.t), len(ln.names)) if ln.names else (len(ln.t),)
    if values.shape != shape:
        raise ValueError(
            f"plot {pl.path}/{ln.name}: {values.shape[0]} values for {len(ln.t)} times"
        )
    return values


def _log_plots(rec: rr.RecordingStream, plots: Sequence[Plot]) -> None:
    times: dict[int, rr.TimeColumn] = {}  # most lines share the trace's time array: one column
    for pl in plots:
        for ln in pl.lines:
            values = _line_values(pl, ln)
            if id(ln.t) not in times:
                times[id(ln.t)] = _time(ln.t)
            path = f"series/{pl.path}/{_slug(ln.name)}"
            k = max(1, len(ln.names))
            style = rr.SeriesLines(
                names=list(ln.names) or ln.name, colors=[ln.color] * k, widths=[ln.width] * k
            )
            rec.log(path, style, static=True)
            rec.send_columns(
                path, indexes=[times[id(ln.t)]], columns=rr.Scalars.columns(scalars=values)
            )


def _log_phases(rec: rr.RecordingStream, phases: Sequence[Phase]) -> None:
    if not phases:
        return
    t = np.array([ph.t for ph in phases], dtype=float)
    labels = [ph.label for ph in phases]
    rec.send_columns("phases", indexes=[_time(t)], columns=rr.StateChange.columns(state=labels))
    rec.send_columns(
        "events",
        indexes=[_time(t)],
        columns=rr.TextLog.columns(
            text=[f"{ph.label} begins at sim_time {ph.t:.2f} s" for ph in phases],
            level=["INFO"] * len(phases),
        ),
    )


def _log_tcp(rec: rr.RecordingStream, t: np.ndarray, P: np.ndarray) -> None:
    """The executed TCP: a trail of segments (one per sample, shown up to the cursor), a point."""
    P = np.asarray(P, dtype=float)
    t = np.asarray(t, dtype=float)
    segs = np.stack([np.vstack([P[:1], P[:-1]]), P], axis=1)  # (n, 2, 3)
    rec.log(
        "world/tcp/trail",
        rr.LineStrips3D.from_fields(colors=TCP_COLOR, radii=TCP_RADIUS_M),
        static=True,
    )
    rec.send_columns(
        "world/tcp/trail",
        indexes=[_time(t)],
        columns=rr.LineStrips3D.columns(strips=segs),  # (n, 2, 3): numpy's fast path
    )
    rec.send_columns(
        "world/tcp/point", indexes=[_time(t)], columns=rr.Points3D.columns(positions=P)
    )
    rec.log(
        "world/tcp/point",
        rr.Points3D.from_fields(radii=0.005, colors=TCP_COLOR),
        static=True,
    )


def write_recording(path: str | Path, data: RecordingData) -> Path:
    """Write ``data`` to ``path`` (``.rrd``) atomically: temp file in the same dir, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with rr.RecordingStream(
            APPLICATION_ID, recording_id=f"{data.scenario}-seed{data.seed}"
        ) as rec:
            hints = layout_hints(data)
            rec.save(tmp, default_blueprint=panels(layout("", hints)))
            rec.send_recording_name(f"{data.scenario} (seed {data.seed})")
            rec.log("layout", rr.AnyValues(**{_HINTS_FIELD: hints.to_json()}), static=True)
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
            if data.tcp_positions is not None and data.tcp_t is not None and len(data.tcp_t):
                _log_tcp(rec, data.tcp_t, data.tcp_positions)
            _log_learning(rec, data)
            _log_key(rec, data)
            _log_plots(rec, data.plots)
            _log_phases(rec, data.phases)
            log_tightening(rec, data.tightening)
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


# -- what a run's recording shows, built from the stages' results ---------------------------------

_BODY_COLORS = {"fixture": (110, 110, 120), "pedestal": (140, 140, 150), "floor": (200, 200, 200)}
#: Phases in which the fingers squeeze the object (the commanded force applies).
_CLOSED_PHASES = ("close", "twist", "regrip")


def recording_data(results: RunResults, report: dict[str, Any]) -> RecordingData:
    """Copy what the stages produced into the recorder's plain-array form.

    ``report`` is the run's report as far as it is filled; the verdict shown in the recording
    is the JSON's, with the candidates' plan times restated on ``sim_time``.
    """
    from lab import report as rep

    sc, skill = results.scenario, results.skill
    tcp_t = tcp_p = None
    if results.execution is not None and len(results.execution.trace.sim_time):
        tcp_t = np.asarray(results.execution.trace.sim_time)
        tcp_p = np.asarray(results.execution.trace.tcp_pos)
    demos = skill.demos if skill is not None else None
    return RecordingData(
        scenario=sc.name,
        seed=sc.seed,
        verdict_md=rep.verdict_markdown(rep.to_jsonable(_on_sim_time(results, report))),
        provenance_md=rep.provenance_markdown(report),
        robot=_robot_motion(results),
        bodies=_bodies(results),
        tcp_t=tcp_t,
        tcp_positions=tcp_p,
        plots=_plots(results),
        phases=_phases(results),
        demos_approach=tuple(np.asarray(d.position) for d in demos.approach) if demos else (),
        demos_twist=tuple(np.asarray(d.position) for d in demos.twist) if demos else (),
        gmr=_gmr_where_executed(results),
        candidates=_candidates(results, report),
        tightening=report.get("tightening"),
        profile=_twist_profile(skill, sc.turn_sign) if skill is not None else None,
        focus=np.asarray(sc.T_base_object()[:3, 3], dtype=float),
        approach_start=np.asarray(sc.T_base_start()[:3, 3], dtype=float),
    )


_PLAN_TIME = re.compile(r"at t = (-?[0-9]+(?:\.[0-9]+)?) s")


def _on_sim_time(results: RunResults, report: dict[str, Any]) -> dict[str, Any]:
    """The report with every candidate's "at t = X s" (plan time) restated on ``sim_time``.

    The executor retimes the selected joint path uniformly (``lab.execution.paths.retime``) and
    starts it at ``sim_time`` 0, so a plan time maps to the ``sim_time`` at which the arm is (or,
    for a candidate that was not executed, would be) at that point of the path.
    """
    checks = results.checked.checks if results.checked is not None else {}
    cands = report.get("approach", {}).get("candidates") or []
    if not cands or not checks:
        return report
    out = dict(report)
    out["approach"] = dict(report["approach"])
    rows = []
    for c in cands:
        scale = _retime_scale(checks.get(c["method"]))
        if scale is None:
            reasons = [_PLAN_TIME.sub(r"at plan time \1 s", r) for r in c["reasons"]]
        else:
            tail = "" if c["selected"] else " if executed"
            reasons = [
                _PLAN_TIME.sub(
                    lambda m, s=scale, tl=tail: f"at sim_time {float(m.group(1)) * s:.2f} s{tl}", r
                )
                for r in c["reasons"]
            ]
        rows.append({**c, "reasons": reasons})
    out["approach"]["candidates"] = rows
    # The run's failures quote candidates' reasons together (a refused plan); there no one
    # candidate's timing applies, so their times are named as plan times.
    out["failures"] = [_PLAN_TIME.sub(r"at plan time \1 s", f) for f in report.get("failures", [])]
    return out


def _retime_scale(check: Any) -> float | None:
    """sim_time per plan second of a candidate's joint path as the executor would run it."""
    if check is None:
        return None
    t, q = np.asarray(getattr(check, "t", ()), dtype=float), np.asarray(getattr(check, "q", ()))
    if t.ndim != 1 or t.size < 2 or q.shape != (t.size, 7) or t[-1] <= t[0]:
        return None
    from lab.execution.paths import retime
    from lab.execution.phases import APPROACH_SPEED_FRACTION

    path = retime(t, q, robot_description().max_speed, APPROACH_SPEED_FRACTION)
    return float(path.t[-1] / (t[-1] - t[0]))


def _robot_motion(results: RunResults) -> JointMotion | None:
    """The executed joint motion, or the robot standing at its start posture when nothing ran."""
    ex = results.execution
    if ex is not None and len(ex.trace.sim_time):
        tr = ex.trace
        return JointMotion(
            np.asarray(tr.sim_time),
            (*robot_description().arm_joints, *robot_description().finger_joints),
            np.column_stack([np.asarray(tr.q), np.asarray(tr.fingers)]),
        )
    if results.reach is not None:
        q = np.asarray(results.reach.q_start, dtype=float)
        return JointMotion(np.zeros(1), robot_description().arm_joints, q[None, :])
    return None


def _candidates(results: RunResults, report: dict[str, Any]) -> tuple[CandidatePath, ...]:
    if results.plan is None:
        return ()
    rows = {c["method"]: c for c in report["approach"]["candidates"]}
    checks = results.checked.checks if results.checked is not None else {}
    return tuple(
        CandidatePath(
            m,
            np.asarray(_checked_path(c, checks.get(m))),
            rows[m]["feasible"],
            bool(rows[m]["selected"]),
        )
        for m, c in results.plan.candidates.items()
    )


def _checked_path(planned: Any, check: Any) -> Any:
    """The path the checker judged: a detour variant of the planned candidate when it used one."""
    checked = getattr(check, "candidate", None)
    return checked.Y if checked is not None else planned.Y


def _gmr_where_executed(results: RunResults) -> GMRBand | None:
    """The GMR twist mean and covariance moved onto the real object (the plan's transfer).

    The plan moves the taught twist rigidly (paper Eq. 12), so the covariance turns with the
    transfer's rotation. Without a plan it stays where it was taught.
    """
    skill = results.skill
    if skill is None:
        return None
    mean = np.asarray(skill.twist.mean, dtype=float)
    cov = np.asarray(skill.twist.cov[:, :3, :3], dtype=float)
    if results.plan is None:
        return GMRBand(mean[:, :3], cov)
    T = np.asarray(results.plan.T_twist, dtype=float)
    R_taught0 = Rotation.from_euler("xyz", mean[0, 3:6]).as_matrix()
    R = T[0, :3, :3] @ R_taught0.T
    return GMRBand(T[:, :3, 3], R @ cov @ R.T)


def _part(g: BodyGeometry, color: tuple[int, ...]) -> Part | None:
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


def _body_color(g: BodyGeometry) -> tuple[int, ...]:
    if g.name.startswith("obstacle"):
        return (*OBSTACLE_COLOR, 200)
    if g.moving:
        return OBJECT_COLOR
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
        T0 = np.asarray(g.T_base, dtype=float)
        t = Ts = None
        if g.moving and tr is not None and len(tr.sim_time):
            M = np.tile(np.eye(4), (len(tr.sim_time), 1, 1))
            ang = np.asarray(tr.object_angle, dtype=float)
            M[:, :3, :3] = Rotation.from_rotvec(np.outer(ang, [0.0, 0.0, 1.0])).as_matrix()
            M[:, 2, 3] = np.asarray(tr.object_advance)
            Ts = T_obj @ M @ (T_inv @ T0)
            t = np.asarray(tr.sim_time, dtype=float)
        bodies.append(Body(f"{_slug(g.name)}_{i}", (part,), T0, t=t, T_base_body_t=Ts))
    return tuple(bodies)


def _limit(name: str, t: np.ndarray, value: float) -> Line:
    """A constant (limit, target) as a grey two-sample line over the plot's time span."""
    return Line(name, np.array([t[0], t[-1]]), np.full(2, float(value)), LIMIT_COLOR, 2.0)


def _limits(t: np.ndarray, **bounds: float) -> Line:
    """Several constants of one plot as one grey entity ``limits`` (two samples, k lines)."""
    values = np.tile(np.array(list(bounds.values()), dtype=float), (2, 1))
    return Line("limits", np.array([t[0], t[-1]]), values, LIMIT_COLOR, 2.0, tuple(bounds))


def _phase_names(tr: Any) -> np.ndarray:
    names = np.asarray(tr.phases, dtype=object)
    return names[np.asarray(tr.phase, dtype=int)]


def _plots(results: RunResults) -> tuple[Plot, ...]:
    """The execution trace as one plot per quantity on ``sim_time`` (none when nothing ran)."""
    if results.execution is None or not len(results.execution.trace.sim_time):
        return ()
    tr, sc = results.execution.trace, results.scenario
    t = np.asarray(tr.sim_time, dtype=float)
    angle = sc.turn_sign * np.degrees(np.asarray(tr.object_angle, dtype=float))
    adv = np.asarray(tr.object_advance, dtype=float) * 1000.0
    force = np.asarray(tr.grip_force, dtype=float)
    closed = np.isin(_phase_names(tr), _CLOSED_PHASES)
    commanded = np.where(closed, float(sc.grasp.force_n), np.nan)
    out = [
        Plot(
            "twist/turned_angle",
            (Line("turned", t, angle), _limit("target", t, sc.task.turn_deg)),
        ),
        Plot(
            "twist/advance",
            (Line("advance", t, adv), _limit("expected", t, sc.expected_advance_m * 1000.0)),
        ),
        Plot("twist/slip", (Line("slip", t, np.degrees(np.asarray(tr.slip, dtype=float))),)),
        Plot(
            "grip/force",
            (
                Line("pad force reached", t, force),
                Line("commanded", t, commanded, LIMIT_COLOR, 4.0),  # wide: seen under
            ),
        ),
    ]
    clear = np.asarray(tr.clearance, dtype=float)
    if np.any(np.isfinite(clear)):
        margin = sc.checks.clearance_margin_m
        if sc.expect.min_clearance_m is not None:
            margin = sc.expect.min_clearance_m
        mm = np.where(np.isfinite(clear), clear, np.nan) * 1000.0
        out.append(Plot("clearance", (Line("clearance", t, mm), _limit("margin", t, margin * 1e3))))
    return (*out, *_joint_plots(results.execution, t))


def _joint_plots(execution: Execution, t: np.ndarray) -> list[Plot]:
    """Each joint's angle against its range and its torque against the data sheet."""
    tr, f = execution.trace, execution.figures
    lower, upper = f.joint_lower_deg, f.joint_upper_deg
    q = np.degrees(np.asarray(tr.q, dtype=float))
    tau = np.asarray(tr.joint_torque, dtype=float)
    tmax = np.asarray(f.max_joint_torque_nm, dtype=float)
    out = []
    for j in range(q.shape[1]):
        a = f"A{j + 1}"
        out.append(
            Plot(
                f"joints/{a}",
                (Line(a, t, q[:, j]), _limits(t, lower=lower[j], upper=upper[j])),
            )
        )
    for j in range(q.shape[1]):
        a = f"A{j + 1}"
        out.append(
            Plot(
                f"torques/{a}",
                (Line(a, t, tau[:, j]), _limits(t, min=-tmax[j], max=tmax[j])),
            )
        )
    return out


def _phases(results: RunResults) -> tuple[Phase, ...]:
    """Where each execution phase begins; twists are numbered by grip, regrasps by count."""
    if results.execution is None or not len(results.execution.trace.sim_time):
        return ()
    tr = results.execution.trace
    t = np.asarray(tr.sim_time, dtype=float)
    names = _phase_names(tr)
    starts = np.flatnonzero(np.r_[True, names[1:] != names[:-1]])
    seq = [str(names[i]) for i in starts]
    out, grip = [], 0
    for k, (i, name) in enumerate(zip(starts, seq, strict=True)):
        later = seq[k + 1 :]
        if name == "twist":
            grip += 1
            label = f"twist (grip {grip})"
        elif name == "release" and "twist" in later:
            label = f"regrasp {grip}: release"
        elif name in ("turn_back", "regrip"):
            label = f"regrasp {grip}: {name.replace('_', ' ')}"
        else:
            label = name
        out.append(Phase(float(t[i]), label))
    return tuple(out)


def _twist_profile(skill: PreparedSkill, sign: float) -> Profile:
    """Turned angle (deg, in the task's sense) against progress (%) for the 2-D twist plots."""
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
