"""What two parallel flat pads, each pressing ``F``, hold on a part about its axis.

Quasi-static, rigid pads held still by the arm, force-limited finger motors (they give way
outwards at ``F``). The part's flat faces lie against the pads, ``w`` apart. To turn it, either
its faces slide along the pads (friction) or, where the face in contact is flat, the part must
also spread the pads apart against the motors (form). At the first instant of a turn by ``dφ``
the face tips about its outermost contact point, at ``c`` from the face's centre, ``c`` being the
smaller of the face's half-length and the pad's half-width (what ends first): each pad is pushed
out by ``c dφ`` against ``F``, and the contact slides by ``w/2 dφ`` against ``μ F``. Virtual work
over both pads gives

    τ_hold = F (μ w + 2 c)        (friction μ F w, the Coulomb bound 2 μ F r with r = w/2)

so the form factor over Coulomb is ``1 + 2 c / (μ w)``. A round part (``c = 0``) holds its
Coulomb bound. Hex head, across flats ``s``: ``w = s``, face half-length ``s / (2√3)``. Faucet
tab: ``w`` its thickness, face half-length half its length (wider than the pads). ``w`` and the
face are the object model's (``grip_width_m``, ``face_half_length_m``). See
docs/traps.md (stale contact normals) for how the simulation meets this.
"""

from __future__ import annotations

from lab import catalog
from lab.models.objects import object_model
from lab.scenario import Scenario
from lab.tightening import PAD_FRICTION

#: Width of a pad's contact face across the finger's travel, x of the finger collision box in
#: ``urdf/iiwa7_gripper.urdf`` [m] (tests check the two agree).
PAD_WIDTH_M = 0.024


def pad_friction(scenario: Scenario) -> float:
    """Pad-part friction coefficient: pad's times part's (PyBullet's combination rule)."""
    return PAD_FRICTION * catalog.MATERIALS[scenario.object.material].friction


def coulomb_torque_nm(scenario: Scenario, force_n: float) -> float:
    """Friction alone, ``2 μ F r`` = ``μ F w`` [N m]."""
    return pad_friction(scenario) * force_n * object_model(scenario).grip_width_m


def holding_torque_nm(scenario: Scenario, force_n: float) -> float:
    """Friction plus form, ``F (μ w + 2 min(c, pad half-width))`` [N m]."""
    c = min(object_model(scenario).face_half_length_m, PAD_WIDTH_M / 2.0)
    return coulomb_torque_nm(scenario, force_n) + 2.0 * force_n * c
