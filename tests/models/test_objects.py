"""Object kinds: each class owns its facts, and the facts match the catalogue and the URDF."""

from __future__ import annotations

import math

import pytest

from lab import catalog
from lab.models.objects import (
    Bolt,
    BottleCap,
    Faucet,
    ObjectModel,
    hex_prism_mesh,
    model_for,
    object_kinds,
    object_model,
)
from lab.paths import SCENARIO_DIR, URDF_DIR
from lab.scenario import load_scenario

FILES = sorted(SCENARIO_DIR.glob("*.yaml"))


def _identity_clamp(name: str, values: tuple[float, ...]) -> list[float]:
    return list(values)


def test_every_shipped_scenario_finds_its_model() -> None:
    kinds = {load_scenario(f).object.kind for f in FILES}
    assert kinds == set(object_kinds()) == {"bolt", "bottle_cap", "faucet"}
    for f in FILES:
        sc = load_scenario(f)
        assert object_model(sc).kind == sc.object.kind


def test_unknown_kind_is_named() -> None:
    class Spec:
        kind = "valve"

    with pytest.raises(ValueError, match="unknown object kind 'valve'; expected one of bolt"):
        model_for(Spec())


@pytest.mark.parametrize("size", sorted(catalog.BOLTS))
def test_bolt_facts_come_from_the_iso_table(size: str) -> None:
    sc = load_scenario(SCENARIO_DIR / "bolt_m30_nylon.yaml")
    obj = sc.object.model_copy(update={"size": size})
    m = model_for(obj)
    spec = catalog.BOLTS[size]
    assert isinstance(m, Bolt)
    assert m.grip_width_m == spec.across_flats
    assert m.part_height_m == spec.head_height
    # the open pads must clear the hexagon's corners, not its flats
    v, _ = hex_prism_mesh(spec.across_flats, spec.head_height)
    assert m.part_radius_m == pytest.approx(max(math.hypot(x, y) for x, y, _ in v))
    assert m.symmetry_rad == pytest.approx(math.radians(60))
    assert m.pitch_problem(spec.pitch * 1000) is None
    problem = m.pitch_problem(spec.pitch * 1000 + 0.5)
    assert problem is not None and f"{spec.pitch * 1000:g} mm pitch" in problem


def test_grip_symmetries_and_end_stops() -> None:
    cap = object_model(load_scenario(SCENARIO_DIR / "bottle_cap.yaml"))
    faucet = object_model(load_scenario(SCENARIO_DIR / "faucet_obstacle.yaml"))
    assert isinstance(cap, BottleCap) and isinstance(faucet, Faucet)
    assert cap.symmetry_rad == 0.0 and faucet.symmetry_rad == pytest.approx(math.pi)
    assert cap.end_stop_deg is None and cap.stop_range_rad(1.0) is None
    assert faucet.end_stop_deg == 90.0
    assert faucet.stop_range_rad(1.0) == (0.0, pytest.approx(math.pi / 2))
    assert faucet.stop_range_rad(-1.0) == (pytest.approx(-math.pi / 2), 0.0)
    assert cap.part_radius_m == catalog.CAP_DIAMETER_M / 2
    assert faucet.grip_width_m == catalog.FAUCET_TAB_SIZE_M[1]


def test_lead_follows_pitch_hand_and_kind() -> None:
    sc = load_scenario(SCENARIO_DIR / "bolt_m24_nylon.yaml")
    m = object_model(sc)
    right = m.lead_m_per_rad(sc.thread)
    assert right == pytest.approx(sc.thread.pitch_mm / 1000 / (2 * math.pi))
    left = sc.thread.model_copy(update={"hand": "left"})
    assert m.lead_m_per_rad(left) == pytest.approx(-right)
    faucet = load_scenario(SCENARIO_DIR / "faucet_obstacle.yaml")
    assert object_model(faucet).lead_m_per_rad(None) == 0.0
    assert object_model(faucet).friction_torque_nm(None) == faucet.object.friction_torque_nm
    with pytest.raises(ValueError, match="needs a 'thread' block"):
        m.friction_torque_nm(None)


@pytest.mark.parametrize("path", FILES, ids=[f.stem for f in FILES])
def test_grip_height_keeps_the_finger_tips_clear(path) -> None:
    sc = load_scenario(path)
    m = object_model(sc)
    h = m.grip_height_m(sc.expected_advance_m)
    assert h == sc.grip_height_m
    tips = h - catalog.TCP_ABOVE_FINGER_TIPS_M
    part_bottom = h - m.part_height_m / 2
    # the lower of finger tips and part bottom clears the fixture after the full advance
    lowest = min(tips, part_bottom) - abs(sc.expected_advance_m)
    assert lowest >= catalog.FINGER_TIP_CLEARANCE_M - 1e-12
    assert part_bottom >= m.min_grip_bottom_m - 1e-12


@pytest.mark.parametrize("path", FILES, ids=[f.stem for f in FILES])
def test_body_fills_every_placeholder_of_its_template(path) -> None:
    """The kind's values plus the simulator's common ones are exactly the template's names."""
    from string import Template

    sc = load_scenario(path)
    m = object_model(sc)
    body = m.body(sc.grip_height_m, 1000.0, _identity_clamp, sc.turn_sign)
    text = (URDF_DIR / body.template).read_text()
    names = {mt.group("braced") for mt in Template.pattern.finditer(text) if mt.group("braced")}
    common = {"material", "rgba", "carriage_mass", "carriage_i", "axial_force"}
    assert names == set(body.values) | common
    assert body.part == m.part_name
    assert m.part_name in {s.link for s in body.shapes}
    assert f'name="{m.part_name}"' in text
    parts, depth = m.fixture()
    assert parts[0].name == "fixture" and depth > 0


def test_a_new_kind_is_one_subclass() -> None:
    class Knob(BottleCap):
        kind = "knob_for_test"

    try:

        class Spec:
            kind = "knob_for_test"

        assert isinstance(model_for(Spec()), Knob)
    finally:
        del ObjectModel._registry["knob_for_test"]
