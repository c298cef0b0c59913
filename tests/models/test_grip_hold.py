"""The friction + form model of two flat pads on a part (lab/models/grip_hold.py)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import pytest

from lab import catalog
from lab.models.grip_hold import (
    PAD_WIDTH_M,
    coulomb_torque_nm,
    holding_torque_nm,
    pad_friction,
)
from lab.models.robot import robot_description
from lab.paths import SCENARIO_DIR
from lab.scenario import load_scenario


def test_pad_width_is_the_finger_collision_box() -> None:
    root = ET.parse(robot_description().urdf).getroot()
    for name in ("finger_left", "finger_right"):
        box = root.find(f"link[@name='{name}']/collision/geometry/box")
        assert box is not None
        assert float(box.get("size").split()[0]) == PAD_WIDTH_M


def test_a_round_cap_holds_its_coulomb_bound() -> None:
    sc = load_scenario(SCENARIO_DIR / "bottle_cap.yaml")
    mu = 1.2 * catalog.MATERIALS[sc.object.material].friction
    expected = 2 * mu * 20.0 * catalog.CAP_DIAMETER_M / 2
    assert coulomb_torque_nm(sc, 20.0) == pytest.approx(expected)
    assert holding_torque_nm(sc, 20.0) == pytest.approx(expected)


def test_a_hex_holds_friction_plus_its_corners_lever() -> None:
    """M24 (s = 36 mm, faces 20.8 mm, inside the 24 mm pads): F (mu s + s / sqrt 3)."""
    sc = load_scenario(SCENARIO_DIR / "bolt_m24_steel.yaml")
    s, mu = 0.036, pad_friction(sc)
    assert mu == pytest.approx(0.72)
    assert holding_torque_nm(sc, 20.0) == pytest.approx(20.0 * s * (mu + 1 / math.sqrt(3)))
    assert holding_torque_nm(sc, 20.0) / coulomb_torque_nm(sc, 20.0) == pytest.approx(
        1 + 1 / (math.sqrt(3) * mu)
    )


def test_a_face_longer_than_the_pad_tips_about_the_pad_edge() -> None:
    """M30 faces (26.6 mm) and the faucet tab (40 mm) outreach the 24 mm pads."""
    m30 = load_scenario(SCENARIO_DIR / "bolt_m30_nylon.yaml")
    tab = load_scenario(SCENARIO_DIR / "faucet_to_stop.yaml")
    for sc in (m30, tab):
        form = holding_torque_nm(sc, 50.0) - coulomb_torque_nm(sc, 50.0)
        assert form == pytest.approx(50.0 * PAD_WIDTH_M)
