"""The scenario's ``tightening`` block: what it accepts, and bad input named by key path."""

from __future__ import annotations

import copy

import pytest

from lab.models.robot import robot_description
from lab.paths import SCENARIO_DIR
from lab.scenario import ScenarioError, load_scenario, parse_scenario
from lab.tightening import A7_MAX_TORQUE_NM, joint_geometry, nut_factor, seated_advance_m

#: The M20 steel bolt resolved (friction torque 0.6 N m, 300 deg), to add a tightening to.
BASE = load_scenario(SCENARIO_DIR / "bolt_m20_steel.yaml").model_dump(mode="json")
TORQUE = {"strategy": "torque", "target_torque_nm": 4.0, "joint": "hard", "seat_deg": 200}


def _with(tightening: dict, **top: object) -> dict:
    data = copy.deepcopy(BASE)
    data["tightening"] = tightening
    for path, value in top.items():
        block, key = path.split("__")
        data[block][key] = value
    return data


def _error(data: dict) -> ScenarioError:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data, "t.yaml")
    return err.value


def test_no_tightening_block_is_todays_angle_turn() -> None:
    sc = parse_scenario(copy.deepcopy(BASE), "t.yaml")
    assert sc.tightening is None
    assert seated_advance_m(sc) == sc.expected_advance_m


def test_a_torque_tightening_resolves_its_figures() -> None:
    sc = parse_scenario(_with(TORQUE), "t.yaml")
    t = sc.tightening
    assert t.rate_nm_per_deg() == pytest.approx(0.9 * 4.0 / 30.0)  # hard: 10->100 % in 30 deg
    assert t.torque_window() == pytest.approx((3.6, 4.4))
    assert seated_advance_m(sc) == pytest.approx(-0.0025 * 200 / 360)
    k, geo = t.k_and_geometry(sc)
    assert 0.15 < k < 0.22 and geo.diameter == 0.020  # dry steel, about 0.2


def test_seat_as_an_advance_is_the_same_seat() -> None:
    by_adv = {**TORQUE, "seat_deg": None, "seat_advance_mm": 2.5 * 200 / 360}
    sc = parse_scenario(_with(by_adv), "t.yaml")
    assert sc.tightening.seat_angle_deg(sc.pitch_m) == pytest.approx(200.0)


def test_a_soft_class_needs_324_deg_from_10_to_100_percent() -> None:
    t = {**TORQUE, "joint": "soft", "seat_deg": 20, "target_torque_nm": 0.8, "snug_torque_nm": 0.7}
    sc = parse_scenario(_with(t, task__turn_deg=360), "t.yaml")
    assert 0.9 * 0.8 / sc.tightening.rate_nm_per_deg() == pytest.approx(324.0)


def test_nut_factor_from_the_frictions_grows_with_them() -> None:
    geo = joint_geometry("bolt", "M20", 0.0025)
    assert nut_factor(geo, 0.10, 0.10) < nut_factor(geo, 0.14, 0.14) < nut_factor(geo, 0.2, 0.2)


def test_the_a7_bound_is_the_data_sheet() -> None:
    assert robot_description().max_torque[6] == A7_MAX_TORQUE_NM


@pytest.mark.parametrize(
    ("tightening", "top", "path", "words"),
    [
        ({**TORQUE, "target_torque_nm": 50}, {}, "tightening.target_torque_nm", "A7"),
        ({**TORQUE, "seat_deg": None}, {}, "tightening.seat_deg", "seat_advance_mm"),
        ({**TORQUE, "joint_rate_nm_per_deg": 0.1}, {}, "tightening.joint_rate_nm_per_deg", "one"),
        ({**TORQUE, "seat_advance_mm": 1.0}, {}, "tightening.seat_advance_mm", "one of"),
        ({**TORQUE, "joint": None}, {}, "tightening.joint", "hard | soft"),
        ({**TORQUE, "strategy": "torque_angle"}, {}, "tightening.torque_window_nm", "torque_angle"),
        ({**TORQUE, "snug_torque_nm": 4.0}, {}, "tightening.snug_torque_nm", "less than"),
        ({**TORQUE, "snug_torque_nm": 0.5}, {}, "tightening.snug_torque_nm", "running torque"),
        ({**TORQUE, "torque_window_nm": [4.4, 3.6]}, {}, "tightening.torque_window_nm", "low <"),
        ({**TORQUE, "seat_deg": 280}, {}, "task.turn_deg", "outlast"),
        ({**TORQUE, "seat_deg": 320}, {}, "tightening.seat_deg", "within the learned turn"),
        (TORQUE, {"task__direction": "ccw"}, "task.direction", "drives the thread in"),
        ({"strategy": "torque", "target_torque_nm": 0}, {}, "tightening.target_torque_nm", "0"),
        ({"strategy": "screw"}, {}, "tightening.strategy", "torque_angle"),
        ({**TORQUE, "target_torque_nm": "4"}, {}, "tightening.target_torque_nm", "a number"),
        ({**TORQUE, "stiffness": "hard"}, {}, "tightening.stiffness", "unknown key"),
    ],
)
def test_bad_tightening_names_the_key(tightening: dict, top: dict, path: str, words: str) -> None:
    err = _error(_with(tightening, **top))
    assert err.path == path, str(err)
    assert words in err.problem, str(err)
    assert str(err).startswith(f"t.yaml: {path}: ")


def test_a_faucet_has_nothing_to_tighten() -> None:
    data = load_scenario(SCENARIO_DIR / "faucet_to_stop.yaml").model_dump(mode="json")
    data["tightening"] = {"strategy": "angle"}
    err = _error(data)
    assert err.path == "tightening" and "faucet" in err.problem
