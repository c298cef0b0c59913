"""Verdict: each measured figure against the scenario's ``expect`` block, in plain words.

The defaults every scenario must meet: turned angle within ±3° of the target, axial
advance within 0.1 mm of pitch × turns, slip ≤ 2° in every grip, executed end error ≤ 0.1 %,
executed clearance ≥ the margin, no obstacle contact, no joint over its position, speed or
torque limit, the grip force reached, the faucet's end stop never passed. Every failed
expectation is listed, not only the first, so a user sees all that went wrong in one run. A
tightening that stops on torque (``scenario.tightening``) is judged by its own OK/NOK reasons
instead of the turned angle, each failure starting ``tightening NOK:``. What the scenario states
about the plan (the selected method, whether the plain DMP path collides) is judged too
(:func:`judge_plan`), so a stated expectation is never checked only by a test.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from lab.check.limits import LIMIT_TOLERANCE, at_limit, over_limit
from lab.measurements import ExecutionFigures
from lab.models.robot import robot_description
from lab.scenario import Scenario
from lab.tightening_verdict import tightening_reasons

if TYPE_CHECKING:
    from lab.check import CandidateCheck, Selection

# Every comparison with a joint limit (position, speed, torque) allows the one stated
# tolerance, ``lab.check.limits.LIMIT_TOLERANCE`` (a share of the limit): a figure exactly at
# its limit is at it, not past it. A force-limited drive within that tolerance of its
# data-sheet torque counts as saturated: the motors are capped at the data sheet, so
# saturation is how "over the limit" shows in physics.
#: The grip counts as reached at this fraction of the commanded pad force.
GRIP_FORCE_FRACTION = 0.9


@dataclass(frozen=True)
class Verdict:
    """``passed`` is True when ``failures`` is empty."""

    passed: bool
    failures: list[str] = field(default_factory=list)


def judge(scenario: Scenario, figures: ExecutionFigures) -> Verdict:
    """Compare the figures with ``scenario.expect``; every failure named with its numbers."""
    ex = scenario.expect
    f = figures
    fails: list[str] = list(f.plan_failures)
    if not f.executed:
        fails.append("not executed: the plan was rejected")
        return Verdict(False, fails)

    tf = f.tightening
    err = f.turned_angle_deg - f.target_angle_deg
    if tf is not None and tf.tightens:
        fails.extend(f"tightening NOK: {r}" for r in tightening_reasons(tf))
    elif not abs(err) <= ex.turned_angle_tol_deg:
        fails.append(
            f"turned {f.turned_angle_deg:.2f} deg, target {f.target_angle_deg:.2f} deg "
            f"(off by {err:+.2f} deg > ±{ex.turned_angle_tol_deg} deg allowed)"
        )
    adv = f.axial_advance_mm - f.expected_advance_mm
    if not abs(adv) <= ex.advance_tol_mm:
        fails.append(
            f"axial advance {f.axial_advance_mm:.3f} mm, expected {f.expected_advance_mm:.3f} mm "
            f"(off by {adv:+.3f} mm > ±{ex.advance_tol_mm} mm allowed)"
        )
    fails.extend(_slip_failures(f, ex.slip_max_deg))
    if not f.release_disturbance_deg <= ex.slip_max_deg:
        fails.append(
            f"release and retract turned the object by {f.release_disturbance_deg:.2f} deg "
            f"> {ex.slip_max_deg} deg allowed"
        )
    if not f.executed_end_error_pct <= ex.end_error_max_pct:
        fails.append(
            f"executed approach end error {f.executed_end_error_pct:.3f} % "
            f"> {ex.end_error_max_pct} % allowed"
        )
    margin = ex.min_clearance_m if ex.min_clearance_m is not None else None
    if margin is None:
        margin = scenario.checks.clearance_margin_m
    if scenario.obstacles and not f.executed_min_clearance_m >= margin:
        worst = min(f.clearance_by_obstacle_m, key=f.clearance_by_obstacle_m.__getitem__)
        fails.append(
            f"executed clearance {f.executed_min_clearance_m * 1000:.1f} mm to '{worst}' "
            f"< {margin * 1000:.1f} mm margin"
        )
    if f.obstacle_contact:
        fails.append("contact with obstacle(s): " + ", ".join(f.obstacle_contacts))
    if f.end_stop_passed:
        fails.append(f"end stop passed: the object reached {f.max_object_angle_deg:.1f} deg")
    if ex.regrasps is not None and f.regrasps != ex.regrasps:
        fails.append(f"{f.regrasps} regrasps, expected {ex.regrasps}")
    need = GRIP_FORCE_FRACTION * f.grip_force_commanded_n
    if not f.grip_force_reached_n >= need:
        fails.append(
            f"grip force reached {f.grip_force_reached_n:.1f} N of "
            f"{f.grip_force_commanded_n:.1f} N commanded (< {GRIP_FORCE_FRACTION:.0%})"
        )
    if not f.thread_coupling_error_mm <= ex.advance_tol_mm:
        fails.append(
            f"thread coupling error {f.thread_coupling_error_mm:.3f} mm "
            f"> {ex.advance_tol_mm} mm (the advance figure cannot be trusted)"
        )
    fails.extend(_joint_failures(f))
    return Verdict(not fails, fails)


def judge_plan(
    scenario: Scenario, checks: Mapping[str, CandidateCheck], selection: Selection
) -> list[str]:
    """The plan expectations a scenario states (``expect.selected_method``,
    ``expect.plain_dmp_collides``): one failure per stated expectation that does not hold."""
    ex = scenario.expect
    fails: list[str] = []
    if ex.selected_method is not None and selection.method != ex.selected_method:
        fails.append(
            f"selected approach {selection.method or 'none (nothing feasible)'}, "
            f"but the scenario expects {ex.selected_method} (expect.selected_method)"
        )
    if ex.plain_dmp_collides is not None and "none" in checks:
        collides = not checks["none"].collision_free
        if collides != ex.plain_dmp_collides:
            found = "collides" if collides else "is collision-free"
            wanted = "to collide" if ex.plain_dmp_collides else "to be collision-free"
            fails.append(
                f"the plain DMP path (method none) {found}, but the scenario expects it "
                f"{wanted} (expect.plain_dmp_collides)"
            )
    return fails


def _slip_failures(f: ExecutionFigures, slip_max_deg: float) -> list[str]:
    """Each grip's peak slip against the limit: a grip slips or holds on its own, so several
    grips are not summed (a 720 deg turn in three grips holds as well as one grip does)."""
    grips = [g["slip_deg"] for g in f.grips]
    if len(grips) <= 1:
        if not f.slip_deg <= slip_max_deg:
            return [f"slip {f.slip_deg:.2f} deg > {slip_max_deg} deg allowed"]
        return []
    n = len(grips)
    return [
        f"grip {i}/{n}: slip {s:.2f} deg > {slip_max_deg} deg allowed"
        for i, s in enumerate(grips, 1)
        if not s <= slip_max_deg
    ]


def _joint_failures(f: ExecutionFigures) -> list[str]:
    out: list[str] = []
    tol = f"{LIMIT_TOLERANCE:.1%} tolerance"
    for i, name in enumerate(robot_description().axis_names):
        lo, hi = f.joint_lower_deg[i], f.joint_upper_deg[i]
        jmin, jmax = f.joint_min_deg[i], f.joint_max_deg[i]
        if not (
            math.isfinite(jmin)
            and math.isfinite(jmax)
            and jmin >= lo - LIMIT_TOLERANCE * abs(lo)
            and jmax <= hi + LIMIT_TOLERANCE * abs(hi)
        ):
            out.append(
                f"{name} reached [{jmin:.1f}, {jmax:.1f}] deg, "
                f"outside its [{lo:.1f}, {hi:.1f}] deg range ({tol})"
            )
        v, vmax = f.peak_joint_speed_deg_s[i], f.max_joint_speed_deg_s[i]
        if not (math.isfinite(v) and not over_limit(v, vmax)):
            out.append(f"{name} speed {v:.1f} deg/s > {vmax:.1f} deg/s data-sheet limit ({tol})")
        tau, tmax = f.peak_joint_torque_nm[i], f.max_joint_torque_nm[i]
        if not (math.isfinite(tau) and not at_limit(tau, tmax)):
            out.append(
                f"{name} torque {tau:.1f} Nm at its {tmax:.1f} Nm data-sheet limit (saturated)"
            )
    return out
