"""Data sheets of the screwed objects and materials, pure data.

What each object kind does with these numbers (grip height, width, symmetry, bodies) is
``lab/models/objects.py``.

Object frame convention: the origin is on the rotation axis at the fixture's top face (where the
thread enters the fixture), z along the axis pointing out of the fixture. Tightening a right-hand
thread turns the object clockwise seen from +z and advances it along -z.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Clearance kept between the finger tips and the fixture at the end of the turn [m].
FINGER_TIP_CLEARANCE_M = 0.010
#: Finger tips sit this far below the TCP (pad centre) [m]; must match the robot URDF.
TCP_ABOVE_FINGER_TIPS_M = 0.012


@dataclass(frozen=True)
class BoltSpec:
    """ISO 4017 hex head bolt (lengths in m): ``pitch`` is the ISO 261 coarse pitch, the
    default; ``fine_pitches`` are the size's ISO 261 fine pitches (first choice), which a
    scenario may state instead."""

    size: str
    diameter: float
    pitch: float
    across_flats: float
    head_height: float
    fine_pitches: tuple[float, ...] = ()


BOLTS: dict[str, BoltSpec] = {
    "M20": BoltSpec("M20", 0.020, 0.0025, 0.030, 0.0125, (0.0020, 0.0015, 0.0010)),
    "M24": BoltSpec("M24", 0.024, 0.0030, 0.036, 0.0150, (0.0020, 0.0015, 0.0010)),
    "M30": BoltSpec("M30", 0.030, 0.0035, 0.046, 0.0187, (0.0030, 0.0020, 0.0015, 0.0010)),
}


@dataclass(frozen=True)
class Material:
    """Density [kg/m³] and PyBullet lateral friction coefficient of a material."""

    name: str
    density: float
    friction: float


MATERIALS: dict[str, Material] = {
    "nylon": Material("nylon", 1140.0, 0.8),
    "steel": Material("steel", 7850.0, 0.6),
    "pp": Material("pp", 905.0, 0.7),
    "brass": Material("brass", 8500.0, 0.6),
}

# Bottle with a 28 mm PCO neck and its cap.
CAP_DIAMETER_M = 0.030
CAP_HEIGHT_M = 0.016
CAP_PITCH_M = 0.0027  # the default of thread.pitch_mm for a cap
NECK_DIAMETER_M = 0.028
BOTTLE_DIAMETER_M = 0.070

# Quarter-turn faucet handle: a flat tab on a stem, gripped across its thickness.
FAUCET_TAB_SIZE_M = (0.040, 0.014, 0.030)  # length, thickness (between the pads), height
FAUCET_STEM_HEIGHT_M = 0.020
