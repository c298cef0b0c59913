"""The pads press what they are commanded and the grip holds friction plus form, in physics.

Each case closes on a part with its force per pad, turns it 90 deg with the hand (pads and part
turning together: what once left stale contact normals in Bullet's persistent manifold, locking
the part at up to 15 times its Coulomb bound with up to 750 N on the pads; docs/traps.md),
then loads it with a torque rising at its predicted holding torque per second until it slips.

Tolerances. Pad force: the squeeze's velocity motor saturates at F, and a contact solve of 200
iterations shares the normal impulse among the manifold's points to a few per cent (measured
20.0-20.6 N at 20 N, 62.0 N at 60 N on the M30); 5 % leaves room and is far below the old
excess. Holding torque: the
model is quasi-static and rigid, the test's load rises at the prediction per second and the
pads must lag 2 deg before it counts, so the measure lands a little above it (measured 1.02 for
the M24 and the cap); below 0.9 the grip would be weaker than friction, above 1.25 something
other than friction and form holds it.
"""

from __future__ import annotations

import pytest

from lab.execution.grip_probe import probe_grip
from lab.sim.ik import IKSolver

from .conftest import scenario


@pytest.mark.parametrize(
    ("name", "force"),
    [("bolt_m24_steel", 20.0), ("bolt_m30_nylon", 60.0), ("bottle_cap", 20.0)],
    ids=["hex-m24-20N", "hex-m30-60N-faces-outreach-the-pads", "cap-20N"],
)
def test_pads_press_the_commanded_force_and_hold_friction_plus_form(
    ik: IKSolver, name: str, force: float
) -> None:
    p = probe_grip(scenario(name, grasp={"force_n": force}), ik)
    assert p.pad_normal_closed_n == pytest.approx((force, force), rel=0.01)
    assert p.finger_motor_peak_n <= force * (1 + 1e-6)
    assert p.pad_normal_peak_n == pytest.approx(force, rel=0.05)
    assert p.normal_off_axis_peak_deg < 5.0
    assert p.held_nm is not None, "held past 20 times the prediction"
    assert 0.9 * p.friction_form_nm < p.held_nm < 1.25 * p.friction_form_nm
