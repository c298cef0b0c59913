"""The recording's torque-angle plot of a tightening: angle on the axis, not time.

What an integrator reads off a nutrunner's curve: the measured torque (A7's sensor, dark blue)
and the thread's own reaction (grey) over the angle turned, the seat and the snug point as
vertical marks, the target torque and the torque window as horizontal lines and a shaded box
where the torque and angle windows cross. Drawn as 2-D primitives (a Spatial2DView), since a
Rerun time-series view plots against a timeline only. Input: the report's ``tightening`` block
(``lab.tightening_verdict.tightening_block``), so the plot shows exactly what the JSON says.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

#: Entity of the plot, and its drawing size (2-D views point y down).
ENTITY = "plots/tightening"
WIDTH, HEIGHT = 150.0, 80.0
SENSOR_COLOR = (20, 50, 140)
THREAD_COLOR = (150, 150, 150)
MARK_COLOR = (200, 90, 20)
WINDOW_COLOR = (40, 160, 60, 60)
TARGET_COLOR = (40, 140, 60)
AXES_COLOR = (60, 60, 60)


def tightening_view(prefix: str) -> rrb.View:
    """The tab of the torque-angle plot (shown when the run tightened)."""
    return rrb.Spatial2DView(
        origin=f"{prefix}/{ENTITY}",
        name="tightening: torque [N m] vs angle [deg]",
        visual_bounds=rrb.VisualBounds2D(x_range=[-18.0, WIDTH + 6.0], y_range=[-92.0, 14.0]),
    )


def _ticks(lo: float, hi: float, n: int = 5) -> np.ndarray:
    raw = (hi - lo if hi > lo else 1.0) / n
    mag = 10.0 ** math.floor(math.log10(raw))
    step = next(s * mag for s in (1.0, 2.0, 2.5, 5.0, 10.0) if s * mag >= raw)
    return np.arange(math.ceil(lo / step) * step, hi + step * 1e-9, step)


class _Axes:
    """Data (angle deg, torque N m) to drawing coordinates."""

    def __init__(self, x0: float, x1: float, y0: float, y1: float) -> None:
        self.x0, self.x1, self.y0, self.y1 = x0, x1, y0, y1

    def map(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        u = (np.asarray(x, dtype=float) - self.x0) / (self.x1 - self.x0) * WIDTH
        v = -(np.asarray(y, dtype=float) - self.y0) / (self.y1 - self.y0) * HEIGHT
        return np.column_stack([u, v])


def _axes_for(block: dict[str, Any], angle: np.ndarray, torque: np.ndarray) -> _Axes:
    """Angles from a little before the seat (the curve's interesting part) to the stop."""
    seat = block.get("seat_deg")
    end = float(angle.max())
    start = float(angle.min())
    if seat is not None:
        start = max(start, float(seat) - 0.5 * max(end - float(seat), 20.0))
    tops = [float(torque.max())]
    for key in ("torque_window_nm",):
        if block.get(key):
            tops.append(float(block[key][1]))
    if block.get("target_torque_nm") is not None:
        tops.append(float(block["target_torque_nm"]))
    return _Axes(start, end + 0.03 * (end - start + 1.0), 0.0, 1.1 * max(tops))


def log_tightening(rec: rr.RecordingStream, block: dict[str, Any] | None) -> None:
    """Log the torque-angle plot of the report's ``tightening`` block (nothing when None)."""
    if not block or not block["trace"]["angle_deg"]:
        return
    tr = block["trace"]
    angle = np.asarray(tr["angle_deg"], dtype=float)
    torque = np.asarray(tr["torque_nm"], dtype=float)
    thread = np.asarray(tr["thread_torque_nm"], dtype=float)
    ax = _axes_for(block, angle, torque)
    shown = angle >= ax.x0
    _log_frame(rec, ax)
    rec.log(
        f"{ENTITY}/thread_torque",
        rr.LineStrips2D([ax.map(angle[shown], thread[shown])], colors=THREAD_COLOR, radii=0.3),
        static=True,
    )
    rec.log(
        f"{ENTITY}/measured_torque",
        rr.LineStrips2D([ax.map(angle[shown], torque[shown])], colors=SENSOR_COLOR, radii=0.45),
        static=True,
    )
    _log_marks(rec, ax, block)


def _log_frame(rec: rr.RecordingStream, ax: _Axes) -> None:
    lines = [np.array([[0.0, 0.0], [WIDTH, 0.0]]), np.array([[0.0, 0.0], [0.0, -HEIGHT]])]
    pts, labels = [], []
    for x in _ticks(ax.x0, ax.x1):
        u = float(ax.map(np.array([x]), np.array([ax.y0]))[0, 0])
        lines.append(np.array([[u, 0.0], [u, 1.5]]))
        pts.append([u, 3.5])
        labels.append(f"{x:g}")
    for y in _ticks(ax.y0, ax.y1):
        v = float(ax.map(np.array([ax.x0]), np.array([y]))[0, 1])
        lines.append(np.array([[-1.5, v], [0.0, v]]))
        pts.append([-9.0, v])
        labels.append(f"{y:g}")
    rec.log(
        f"{ENTITY}/axes/lines", rr.LineStrips2D(lines, colors=AXES_COLOR, radii=0.2), static=True
    )
    pts += [[WIDTH / 2, 9.0], [0.0, -HEIGHT - 6.0]]
    labels += ["angle turned [deg] (task sense, from the start)", "torque [N m]"]
    rec.log(
        f"{ENTITY}/axes/labels",
        rr.Points2D(pts, radii=0.05, colors=(40, 40, 40), labels=labels, show_labels=True),
        static=True,
    )


def _log_marks(rec: rr.RecordingStream, ax: _Axes, block: dict[str, Any]) -> None:
    """Seat and snug (vertical), target and torque window (horizontal), the OK box."""
    strips, names, pts = [], [], []

    def vertical(x: float, name: str) -> None:
        p = ax.map(np.array([x, x]), np.array([ax.y0, ax.y1]))
        strips.append(p)
        pts.append(p[1] + np.array([1.0, 2.0]))
        names.append(name)

    def horizontal(y: float, name: str) -> None:
        p = ax.map(np.array([ax.x0, ax.x1]), np.array([y, y]))
        strips.append(p)
        pts.append(p[1] + np.array([-30.0, -1.5]))
        names.append(name)

    if block.get("seat_deg") is not None and block["seat_deg"] >= ax.x0:
        vertical(float(block["seat_deg"]), f"seat {block['seat_deg']:.0f} deg")
    snug = block.get("snug_angle_deg")
    if snug is not None:
        vertical(float(snug), f"snug {snug:.1f} deg")
    if block.get("target_torque_nm") is not None and block["strategy"] == "torque":
        horizontal(float(block["target_torque_nm"]), f"target {block['target_torque_nm']:g} N m")
    tw = block.get("torque_window_nm")
    if tw:
        horizontal(float(tw[0]), f"window low {tw[0]:g} N m")
        horizontal(float(tw[1]), f"window high {tw[1]:g} N m")
    if strips:
        rec.log(
            f"{ENTITY}/marks", rr.LineStrips2D(strips, colors=MARK_COLOR, radii=0.2), static=True
        )
        rec.log(
            f"{ENTITY}/marks/labels",
            rr.Points2D(pts, radii=0.05, colors=MARK_COLOR, labels=names, show_labels=True),
            static=True,
        )
    aw = block.get("angle_window_deg")
    if tw and snug is not None:
        lo, hi = (snug + aw[0], snug + aw[1]) if aw else (ax.x0, ax.x1)
        box = ax.map(np.array([lo, hi]), np.array([tw[1], tw[0]]))
        rec.log(
            f"{ENTITY}/window",
            rr.Boxes2D(mins=[box[0]], sizes=[box[1] - box[0]], colors=WINDOW_COLOR),
            static=True,
        )
    final = block.get("final_torque_nm")
    if final is not None and snug is not None and block.get("final_angle_deg") is not None:
        end = ax.map(np.array([snug + block["final_angle_deg"]]), np.array([final]))
        verdict = "OK" if block["ok"] else "NOK"
        rec.log(
            f"{ENTITY}/stop",
            rr.Points2D(
                end, radii=1.0, colors=SENSOR_COLOR, labels=[f"stop: {final:.2f} N m, {verdict}"]
            ),
            static=True,
        )
