"""The tightened joint as numbers: nut factor, torque rate after seating, clamp force.

Pure arithmetic shared by the scenario check (is the target reachable, within A7's torque?), the
thread physics (how the resisting torque rises once the head sits on the fixture) and the
figures (the clamp force of the final torque). Imports no simulator and no SciPy, so a scenario
refusal stays quick. Model and limits: docs/tightening.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from lab import catalog

#: A7's data-sheet torque [N m] (docs/data-sheets.md, the iiwa 7 R800): the wrist turns the part,
#: so no tightening target can be larger. Equal to ``robot_description().max_torque[6]``
#: (tested); a constant here because reading the URDF imports SciPy.
A7_MAX_TORQUE_NM = 40.0
#: Friction coefficient of the gripper pads (docs/data-sheets.md §Gripper; the URDF's, written by
#: urdf/tools/make_iiwa7.py): PyBullet multiplies it with the part's.
PAD_FRICTION = 1.2
#: ISO 5393 joint classes: the angle over which the torque rises from 10 % to 100 % of the
#: target [deg]. A hard joint takes at most about 30 deg, a soft one at least about 324 deg;
#: a stated class uses its boundary value.
CLASS_RISE_DEG = {"hard": 30.0, "soft": 324.0}
#: Share of the target torque the class's rise angle covers (10 % to 100 %).
CLASS_RISE_SHARE = 0.9
#: The learned turn must leave at least this much angle past the planned stop [deg], so the stop
#: is decided by the torque and not by the end of the motion primitive.
STOP_MARGIN_DEG = 10.0
#: Torque window of the ``torque`` strategy when none is stated: target ± this share.
DEFAULT_TORQUE_WINDOW_SHARE = 0.1
#: Half width of the final-angle window of ``torque_angle`` when none is stated [deg].
DEFAULT_ANGLE_WINDOW_DEG = 3.0
#: ISO 16047 / VDI 2230 thread flank half angle factor for a metric thread: 1 / (2 cos 30 deg).
FLANK_FACTOR = 1.0 / (2.0 * math.cos(math.radians(30.0)))
#: Bearing diameter under a hex head as a share of (across flats + clearance hole), the hole
#: taken as 1.1 d (ISO 273 medium series, rounded).
HOLE_FACTOR = 1.1


@dataclass(frozen=True)
class JointGeometry:
    """What the nut-factor formula needs of the part [m]: nominal, pitch and bearing diameters."""

    diameter: float
    pitch: float
    pitch_diameter: float
    bearing_diameter: float


def joint_geometry(kind: str, size: str | None, pitch_m: float) -> JointGeometry:
    """The geometry of a bolt (ISO 4017 head on its bore) or of the cap on its 28 mm neck."""
    if kind == "bolt" and size is not None:
        spec = catalog.BOLTS[size]
        d = spec.diameter
        bearing = 0.5 * (spec.across_flats + HOLE_FACTOR * d)
    else:  # the cap seals on the neck's lip: its mean diameter is the neck's
        d = catalog.NECK_DIAMETER_M
        bearing = catalog.NECK_DIAMETER_M
    return JointGeometry(d, pitch_m, d - 0.6495 * pitch_m, bearing)


@dataclass(frozen=True)
class TorqueSplit:
    """Per newton of clamp force, the torque [N m/N] of the lead, the thread and the head."""

    lead: float
    thread: float
    head: float

    @property
    def total(self) -> float:
        return self.lead + self.thread + self.head


def torque_split(
    geometry: JointGeometry, thread_friction: float, head_friction: float
) -> TorqueSplit:
    """``T = F (P / 2 pi + mu_G d2 / (2 cos 30) + mu_K D_K / 2)`` split into its three terms."""
    g = geometry
    return TorqueSplit(
        lead=g.pitch / (2.0 * math.pi),
        thread=thread_friction * g.pitch_diameter * FLANK_FACTOR,
        head=head_friction * g.bearing_diameter / 2.0,
    )


def nut_factor(geometry: JointGeometry, thread_friction: float, head_friction: float) -> float:
    """K of ``T = K F d`` from the two friction coefficients (about 0.2 for dry steel)."""
    return torque_split(geometry, thread_friction, head_friction).total / geometry.diameter


def rate_nm_per_deg(joint: str | None, rate: float | None, target_nm: float | None) -> float:
    """Torque rise after seating [N m/deg]: the stated rate, or the class's over the target."""
    if rate is not None:
        return float(rate)
    if joint is None or target_nm is None:
        raise ValueError("a joint class needs a target torque to become a rate")
    return CLASS_RISE_SHARE * target_nm / CLASS_RISE_DEG[joint]


def clamp_force_n(torque_nm: float, prevailing_nm: float, k: float, diameter_m: float) -> float:
    """Clamp force of a tightening torque: ``F = (T - T_p) / (K d)``, 0 below the prevailing
    torque ``T_p`` (the running torque before the head seats builds no clamp force)."""
    return max(torque_nm - prevailing_nm, 0.0) / (k * diameter_m)


@dataclass(frozen=True)
class Seating:
    """The physics of a seated joint, in the thread's terms (rad, N m, about +z).

    ``sense`` is the tightening sense about the object's +z (+1 or -1); ``seat_rad`` how far the
    part turns in that sense from the start until its head (or the cap) meets the face; past it
    the advance stops and the resisting torque rises by ``rate_nm_per_rad``. ``clamp_n_per_rad``
    is the clamp force built per radian past the seat, ``rate / (K d)``.
    """

    sense: float
    seat_rad: float
    rate_nm_per_rad: float
    clamp_n_per_rad: float


def seating(scenario: Any) -> Seating | None:
    """The scenario's seating, or None when its joint never seats (no seat stated)."""
    t = scenario.tightening
    if t is None or t.seat_angle_deg(scenario.pitch_m) is None:
        return None
    rate = t.rate_nm_per_deg() * 180.0 / math.pi
    k, geo = t.k_and_geometry(scenario)
    return Seating(
        sense=scenario.turn_sign,
        seat_rad=math.radians(t.seat_angle_deg(scenario.pitch_m)),
        rate_nm_per_rad=rate,
        clamp_n_per_rad=rate / (k * geo.diameter),
    )


def seated_advance_m(scenario: Any) -> float:
    """The advance a run should end with [m]: pitch x turn, or up to the seat if it comes first."""
    t = scenario.tightening
    full = scenario.expected_advance_m
    seat = None if t is None else t.seat_angle_deg(scenario.pitch_m)
    if seat is None:
        return full
    turn = scenario.task.turn_deg
    return full * min(seat, turn) / turn
