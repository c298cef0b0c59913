"""Each grip of every shipped scenario, from its report: the strokes add up to the turn, each
grip turns and advances as the thread says, slips little, and a regrasp leaves the part still.

Runs come from the session's ``scenario_runs`` (``conftest.py``); the figures are read from the
report's ``execution.grips`` and ``execution.grasp_yaw``.
"""

from __future__ import annotations

import math

import pytest

from lab.check.twist import STROKE_MAX_DEG, stroke_count
from lab.models.objects import object_model
from lab.paths import SCENARIO_DIR
from lab.scenario import load_scenario

FILES = sorted(SCENARIO_DIR.glob("*.yaml"))
#: A regrasp (open, turn back, close) may turn the released part by at most this [deg].
REGRASP_DISTURBANCE_MAX_DEG = 0.5


@pytest.fixture(params=FILES, ids=[f.stem for f in FILES])
def case(request, scenario_runs):
    sc = load_scenario(request.param)
    if not sc.expect.passed:
        pytest.skip("expected to fail: its grips are not bounded")
    return sc, scenario_runs.report(sc.name)


def test_one_grip_per_regrasp_plus_one(case) -> None:
    sc, r = case
    grips = r["execution"]["grips"]
    assert len(grips) == r["twist"]["regrasps"] + 1
    assert len(grips) >= stroke_count(sc)


def test_the_grips_add_up_to_the_turn_and_the_advance(case) -> None:
    sc, r = case
    grips = r["execution"]["grips"]
    turned = sum(g["turned_deg"] for g in grips)
    assert turned == pytest.approx(
        r["twist"]["turned_angle_deg"], abs=sc.expect.turned_angle_tol_deg
    )
    advance = sum(g["advance_mm"] for g in grips)
    assert advance == pytest.approx(r["twist"]["axial_advance_mm"], abs=sc.expect.advance_tol_mm)


def test_each_grip_turns_its_share_and_advances_by_the_lead(case) -> None:
    sc, r = case
    grips = r["execution"]["grips"]
    share = sc.task.turn_deg / len(grips)
    lead_mm_per_rad = 1000.0 * object_model(sc).lead_m_per_rad(sc.thread) * sc.turn_sign
    # a tightening stops its last grip on torque, and the head stops advancing at the seat
    stops = sc.tightening is not None and sc.tightening.strategy != "angle"
    seat = math.inf if sc.tightening is None else sc.tightening.seat_angle_deg(sc.pitch_m)
    seat = math.inf if seat is None else seat
    start = 0.0
    for i, g in enumerate(grips):
        if not (stops and i == len(grips) - 1):
            assert g["turned_deg"] == pytest.approx(share, abs=sc.expect.turned_angle_tol_deg), i
        if stroke_count(sc) > 1:
            assert g["turned_deg"] <= STROKE_MAX_DEG + sc.expect.turned_angle_tol_deg
        end = start + g["turned_deg"]
        expected = math.radians(min(end, seat) - min(start, seat)) * lead_mm_per_rad
        start = end
        assert g["advance_mm"] == pytest.approx(expected, abs=sc.expect.advance_tol_mm), i
        assert 0.0 <= g["slip_deg"] <= sc.expect.slip_max_deg, i


def test_a_regrasp_leaves_the_part_still(case) -> None:
    _, r = case
    for i, g in enumerate(r["execution"]["grips"]):
        assert 0.0 <= g["regrasp_disturbance_deg"] <= REGRASP_DISTURBANCE_MAX_DEG, i


def test_the_report_says_which_grasp_yaw_was_used_and_why(case) -> None:
    sc, r = case
    yaw = r["execution"]["grasp_yaw"]
    assert yaw["stated_deg"] == sc.task.grasp_yaw_deg
    sym = math.degrees(object_model(sc).symmetry_rad)
    if sym > 0:
        k = (yaw["used_deg"] - sc.nominal_grasp_yaw_deg) / sym
        assert k == pytest.approx(round(k), abs=1e-6)  # a symmetric equivalent of it
    assert yaw["a7_room_deg"] >= 0.0
    assert "most room" in yaw["reason"]
