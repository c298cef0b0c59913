"""``lab export REPORT.json|SCENARIO.yaml --format ros2|csv|json [--rate HZ] --out DIR``.

Re-plan (refusing a report the re-plan does not reproduce), build the skill's segments, time
them with TOPP-RA, sample at the rate, write the files atomically, read them back, check and
play exactly what was written, and write the certificate beside them. Exit 0 when the played
file passes the verdict, 1 when it does not (the files and the certificate are still written:
they say why), 2 on bad input (one line, nothing written).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from lab import report as rep
from lab.export.certificate import certificate, overshoot
from lab.export.formats import FORMATS, certificate_name, read_trajectory, write_trajectory
from lab.export.limits import ExportLimits, export_limits
from lab.export.motion import skill_segments
from lab.export.replan import (
    ExportInputError,
    Replanned,
    Source,
    load_source,
    replan,
    scenario_sha256,
)
from lab.export.run import run_trajectory
from lab.export.timing import TimedSegment, TimingError, time_segments
from lab.export.trajectory import JOINT_NAMING, Trajectory, sample

#: Accepted sample rates [Hz]: FRI runs at 1-1000 Hz (5 ms is the usual cycle).
RATE_RANGE_HZ = (1.0, 1000.0)


def _outcome(run: object) -> dict[str, object]:
    """The simulated outcome of the exported file, in the certificate's words."""
    r = run.report  # type: ignore[attr-defined]
    tw, a = r["twist"], r["approach"]
    ex = r.get("execution") or {}
    return {
        "passed": r["passed"],
        "failures": r["failures"],
        "turned_angle_deg": tw["turned_angle_deg"],
        "axial_advance_mm": tw["axial_advance_mm"],
        "expected_advance_mm": tw["expected_advance_mm"],
        "slip_deg": tw["slip_deg"],
        "regrasps": tw["regrasps"],
        "executed_end_error_pct": a["executed_end_error_pct"],
        "executed_min_clearance_m": a["executed_min_clearance_m"],
        "grip_force_reached_n": ex.get("grip_force_reached_n"),
        "peak_joint_speed_deg_s": ex.get("peak_joint_speed_deg_s"),
        "peak_joint_torque_nm": ex.get("peak_joint_torque_nm"),
        "how": "the written file read back and played in PyBullet (lab run --trajectory)",
    }


@dataclass(frozen=True, eq=False)
class Planned:
    """An export before it is written: its source, limits, timed segments and samples."""

    source: Source
    replanned: Replanned
    limits: ExportLimits
    timed: list[TimedSegment]
    trajectory: Trajectory


def check_options(fmt: str, rate_hz: float, joints: str) -> None:
    """The options, checked before anything is planned (one line each)."""
    if fmt not in FORMATS:
        raise ExportInputError(f"--format {fmt}: expected one of {', '.join(FORMATS)}")
    lo, hi = RATE_RANGE_HZ
    if not lo <= rate_hz <= hi:
        raise ExportInputError(f"--rate {rate_hz:g}: expected {lo:g} to {hi:g} Hz")
    if joints not in JOINT_NAMING:
        raise ExportInputError(f"--joints {joints}: expected one of {', '.join(JOINT_NAMING)}")


def plan_export(
    source_file: Path, *, rate_hz: float, joints: str = "lbr_fri", seed: int | None = None
) -> Planned:
    """Re-plan the source, build its segments, time them with TOPP-RA and sample them
    (``seed`` replaces a scenario file's seed; benches)."""
    src = load_source(source_file, seed=seed)
    sc = src.scenario
    planned = replan(src)
    lim = export_limits(sc)
    segments = skill_segments(
        sc, planned.approach.q, planned.twist, lim.timing_velocity, lim.timing_acceleration
    )
    try:
        timed = time_segments(segments, lim.timing_velocity, lim.timing_acceleration)
    except TimingError as exc:
        raise ExportInputError(f"{source_file.name}: cannot time the trajectory: {exc}") from None
    meta = {
        "rate_hz": rate_hz,
        "joint_naming": joints,
        "source": src.file.name,
        "report_sha256": src.report_sha256,
        "selected_method": planned.approach.method,
        "regrasps": planned.twist.regrasps,
        "speed_fraction": lim.fraction,
    }
    traj = sample(timed, rate_hz, JOINT_NAMING[joints], sc.name, scenario_sha256(sc), meta)
    return Planned(src, planned, lim, timed, traj)


def export_command(
    source_file: Path, *, fmt: str, rate_hz: float, out: Path, joints: str = "lbr_fri"
) -> int:
    """Export one skill; returns the exit code (bad input raises ``ExportInputError``)."""
    check_options(fmt, rate_hz, joints)
    cpu0 = time.process_time()
    p = plan_export(source_file, rate_hz=rate_hz, joints=joints)
    return write_export(p, fmt, out, cpu0=cpu0)


def write_export(p: Planned, fmt: str, out: Path, *, cpu0: float | None = None) -> int:
    """Write the files of ``p`` as ``fmt``, read them back, check and play them, and write the
    certificate; returns the exit code (0: the played file passes). ``cpu0`` is
    ``time.process_time()`` when the export started (default: now)."""
    cpu0 = time.process_time() if cpu0 is None else cpu0
    sc = p.source.scenario
    try:
        out.mkdir(parents=True, exist_ok=True)
        paths = write_trajectory(p.trajectory, out, fmt)
    except OSError as exc:
        raise ExportInputError(f"--out {out}: cannot write ({exc.strerror})") from None
    back = read_trajectory(paths[0])
    spline = overshoot(p.timed)
    cpu_export = time.process_time() - cpu0
    run = run_trajectory(sc, back, file=paths[0])
    cert = certificate(
        scenario=sc.name,
        scenario_sha256=back.scenario_sha256,
        report_sha256=p.source.report_sha256,
        files={f.name: rep.sha256_file(f) for f in paths},
        fmt=fmt,
        rate_hz=float(p.trajectory.meta["rate_hz"]),  # type: ignore[arg-type]
        duration_s=back.duration,
        limits=p.limits,
        check=run.check,
        spline=spline,
        outcome=_outcome(run),
        cpu_s=cpu_export,
    )
    cert_path = rep.write_json_atomic(out / certificate_name(sc.name, fmt), cert)
    _print(cert, paths, cert_path)
    return 0 if run.passed else 1


def _print(cert: dict, paths: list[Path], cert_path: Path) -> None:
    v = max(cert["peak_ratio"]["velocity"].values())
    a = max(cert["peak_ratio"]["acceleration"].values())
    c = cert["clearance"]["obstacles"]["min_m"]
    sim = cert["simulated"]
    clear = "no obstacle" if c is None else f"{c * 1000:.1f} mm"
    for p in paths:
        print(f"wrote {p}")
    print(
        f"wrote {cert_path}: {cert['duration_s']:.2f} s, peak speed {v:.2f} / accel {a:.2f} of "
        f"the limits, clearance {clear}, overshoot {cert['spline_overshoot']['tcp_mm']:.3f} mm, "
        f"played: {'PASS' if sim['passed'] else 'FAIL'}"
    )
    for f in sim["failures"]:
        print(f"{cert['scenario']}: {f}")
