"""The certificate written beside every export: what was checked on the exact file, and how.

It names the inputs (scenario and report hashes, the file's hash), the limits used and the peak
ratio each joint reached (speed and acceleration, from the file), the least FCL clearance along
the densely sampled file (:mod:`lab.export.verify`), how far the timed spline strays from the
waypoints it was fitted through, and the verdict of playing the file in PyBullet
(:func:`lab.execution.playback.play`, judged by :func:`lab.verdict.judge`).
"""

from __future__ import annotations

import math
from dataclasses import asdict
from typing import Any

import numpy as np

from lab.check.collision_model import RobotCollisionModel
from lab.export.limits import ExportLimits
from lab.export.timing import TimedSegment
from lab.export.verify import TrajectoryCheck

SCHEMA = "screwlab.export-certificate/1"
#: Spline samples per knot interval of the overshoot figure.
OVERSHOOT_SAMPLES_PER_KNOT = 8


def overshoot(timed: list[TimedSegment]) -> dict[str, Any]:
    """Largest deviation of each motion's spline from the piecewise-linear path through its
    waypoints, at the same path parameter: per joint [deg] and at the TCP [mm], and where."""
    model = RobotCollisionModel()
    joint = np.zeros(7)
    tcp, where = 0.0, None
    for seg in timed:
        if seg.path is None or seg.ss is None or seg.waypoints is None:
            continue
        s = np.linspace(0.0, 1.0, OVERSHOOT_SAMPLES_PER_KNOT * len(seg.ss))
        spline = np.asarray(seg.path(s))  # type: ignore[operator]
        lin = np.column_stack([np.interp(s, seg.ss, seg.waypoints[:, j]) for j in range(7)])
        joint = np.maximum(joint, np.max(np.abs(spline - lin), axis=0))
        d = np.linalg.norm(model.tcp_pose(spline)[:, :3, 3] - model.tcp_pose(lin)[:, :3, 3], axis=1)
        k = int(np.argmax(d))
        if d[k] > tcp:
            tcp, where = float(d[k]), seg.phase
    return {
        "joint_deg": np.degrees(joint).tolist(),
        "max_joint_deg": float(np.degrees(joint.max())),
        "tcp_mm": tcp * 1000.0,
        "tcp_phase": where,
        "what": "spline vs the straight joint-space line between its waypoints, same parameter",
    }


def certificate(
    *,
    scenario: str,
    scenario_sha256: str,
    report_sha256: str | None,
    files: dict[str, str],
    fmt: str,
    rate_hz: float,
    duration_s: float,
    limits: ExportLimits,
    check: TrajectoryCheck,
    spline: dict[str, Any],
    outcome: dict[str, Any],
    cpu_s: float,
) -> dict[str, Any]:
    """The certificate's data (plain JSON types)."""
    names = list(limits.names)
    return {
        "schema": SCHEMA,
        "scenario": scenario,
        "scenario_sha256": scenario_sha256,
        "report_sha256": report_sha256,
        "format": fmt,
        "files_sha256": files,
        "rate_hz": rate_hz,
        "duration_s": duration_s,
        "limits": limits.as_dict(),
        "peak_ratio": {
            "velocity": dict(zip(names, check.velocity_ratio.tolist(), strict=True)),
            "acceleration": dict(zip(names, check.acceleration_ratio.tolist(), strict=True)),
            "of": "the data-sheet speed and the acceleration limit (not their speed_fraction)",
        },
        "joint_range_deg": {
            n: [math.degrees(a), math.degrees(b)]
            for n, a, b in zip(names, check.q_min, check.q_max, strict=True)
        },
        "clearance": {
            "obstacles": asdict(check.obstacles),
            "approach_to_setup": asdict(check.approach_static),
            "sampled_at_hz": rate_hz,
            "method": "FCL, certified between the file's samples (lab.check.clearance)",
        },
        "spline_overshoot": spline,
        "refusals": list(check.reasons),
        "simulated": outcome,
        "export_cpu_s": cpu_s,
    }
