"""check_candidates end to end on stand-in candidates (duck-typed lab.learn Candidate)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lab.check import check_candidates, select_candidate
from lab.check.limits import SPEED_FRACTION
from lab.paths import SCENARIO_DIR
from lab.scenario import Obstacle, load_scenario


@dataclass(frozen=True)
class StandIn:
    """A duck-typed stand-in for lab.learn.approach.Candidate (only what the checker reads)."""

    method: str
    t: np.ndarray
    Y: np.ndarray
    error_m: float = 0.0
    max_error_m: float = 0.0
    end_error_pct: float = 0.0


def straight(p0: np.ndarray, p1: np.ndarray, duration: float, n: int = 400) -> tuple:
    """A minimum-jerk straight line from p0 to p1: t (n,) s, Y (n, 3) m."""
    t = np.linspace(0.0, duration, n)
    s = t / duration
    mj = 10 * s**3 - 15 * s**4 + 6 * s**5
    return t, p0 + mj[:, None] * (p1 - p0)


def _down(scenario) -> np.ndarray:
    return Rotation.from_matrix(scenario.T_base_start()[:3, :3]).as_quat()


def _detour(scenario, lift: float, duration: float = 4.5, name: str = "detour") -> StandIn:
    p0, p1 = scenario.T_base_start()[:3, 3], scenario.T_base_pregrasp()[:3, 3]
    t, Y = straight(p0, p1, duration)
    s = (Y - p0) @ (p1 - p0) / np.dot(p1 - p0, p1 - p0)
    Y = Y.copy()
    Y[:, 2] += lift * np.sin(np.pi * s)
    return StandIn(name, t, Y, error_m=lift / 2, max_error_m=lift)


def test_straight_path_through_the_lamp_is_flagged_and_a_detour_selected(faucet, ik) -> None:
    cands = {"none": _detour(faucet, 0.0, name="none"), "high": _detour(faucet, 0.12, name="high")}
    checks = check_candidates(faucet, cands, _down(faucet), ik)
    none, high = checks["none"], checks["high"]
    assert not none.collision_free and not none.feasible
    assert none.min_clearance_obstacle == "lamp" and none.min_clearance_m < 0.0
    assert any("obstacle 'lamp'" in r for r in none.reasons)
    assert high.feasible, high.reasons
    assert high.min_clearance_m >= faucet.checks.clearance_margin_m
    assert high.reachable and high.ik_max_residual_m < faucet.checks.ik_tolerance_m
    assert high.q.shape == (faucet.checks.waypoints, 7) and high.t.shape == (200,)
    sel = select_candidate(checks)
    assert sel.method == "high" and sel.ties == []


def test_an_obstacle_on_every_route_gives_no_feasible_candidate(faucet, ik) -> None:
    pre = faucet.T_base_pregrasp()[:3, 3]
    wall = Obstacle(
        name="wall", shape="ellipsoid", position_m=(pre[0], pre[1], pre[2] + 0.05),
        semi_axes_m=(0.2, 0.2, 0.12),
    )  # fmt: skip
    blocked = faucet.model_copy(update={"obstacles": (wall,)})
    cands = {m: _detour(blocked, lift, name=m) for m, lift in [("none", 0.0), ("high", 0.15)]}
    checks = check_candidates(blocked, cands, _down(blocked), ik)
    assert not any(c.feasible for c in checks.values())
    sel = select_candidate(checks)
    assert sel.method is None
    assert sel.reasons[0] == "no feasible candidate"
    assert all("obstacle 'wall'" in r for r in sel.reasons[1:])


def test_a_too_fast_path_is_slowed_down_to_fit_and_rechecked(ik) -> None:
    """A path faster than the data sheet is retimed (uniformly in time), not rejected."""
    sc = load_scenario(SCENARIO_DIR / "bolt_m20_nylon.yaml")
    cands = {"none": _detour(sc, 0.0, duration=0.25, name="none")}
    (chk,) = check_candidates(sc, cands, _down(sc), ik).values()
    assert chk.collision_free and chk.within_limits and chk.reachable
    assert chk.within_speed_limits and chk.feasible, chk.reasons
    assert chk.retimed_by > 1.0
    assert chk.peak_speed_ratio == pytest.approx(SPEED_FRACTION, rel=1e-6)
    assert chk.t[-1] - chk.t[0] == pytest.approx(0.25 * chk.retimed_by)
    assert chk.summary()["retimed_by"] == chk.retimed_by
    slow = {"none": _detour(sc, 0.0, duration=20.0, name="none")}
    (unhurried,) = check_candidates(sc, slow, _down(sc), ik).values()
    assert unhurried.retimed_by == 1.0 and unhurried.t[-1] == pytest.approx(20.0)


def test_a_candidate_that_stops_short_of_its_goal_is_not_feasible(faucet, ik) -> None:
    """The field that stops the DMP 11.9 % short of the pre-grasp (faucet seeds 1, 4, 9) made
    the executor descend from 44 mm off: such a candidate is not feasible and not selected."""
    high = _detour(faucet, 0.12, name="high")
    short = StandIn("short", high.t, high.Y, error_m=0.0, end_error_pct=11.9)
    checks = check_candidates(faucet, {"high": high, "short": short}, _down(faucet), ik)
    assert checks["high"].feasible and checks["high"].reaches_goal
    bad = checks["short"]
    assert not bad.feasible and not bad.reaches_goal
    assert bad.collision_free and bad.within_limits  # only the end error fails it
    assert any(r.startswith("does not reach its goal") and "11.90 %" in r for r in bad.reasons)
    sel = select_candidate(checks)
    assert sel.method == "high"  # though "short" has the smaller error
    assert any(r.startswith("rejected short: does not reach its goal") for r in sel.reasons)


def test_orientations_per_method_q_start_and_a_held_object(faucet, ik) -> None:
    cand = _detour(faucet, 0.12, name="high")
    n = len(cand.t)
    quats = {"high": np.tile(_down(faucet), (n, 1))}
    first = check_candidates(faucet, {"high": cand}, quats, ik)["high"]
    again = check_candidates(faucet, {"high": cand}, quats, ik, q_start=first.q[0])["high"]
    assert np.allclose(again.q, first.q, atol=1e-6)  # same branch from the same start
    # A tab between the fingers is shielded by them; a 30 cm rod hanging below the TCP is not.
    for length, closest in ((0.03, first.min_clearance_link), (0.30, "tab")):
        held = {"name": "tab", "shape": "box", "size": (0.04, 0.014, length),
                "T_tcp_object": np.eye(4)}  # fmt: skip
        carried = check_candidates(faucet, {"high": cand}, quats, ik, held_object=held)["high"]
        assert carried.min_clearance_link == closest
    assert first.feasible and first.min_clearance_link != "tab"
    assert carried.min_clearance_m < 0.0 and not carried.feasible  # the rod hits the lamp
    assert any("tab" in r and "lamp" in r for r in carried.reasons)


@pytest.mark.parametrize(
    ("orientations", "message"),
    [
        (np.zeros(4), "orientations for 'none' contain a zero quaternion"),
        (np.ones((3, 3)), r"orientations for 'none' must be \(4,\) or \(n, 4\) xyzw, got \(3, 3\)"),
        ({"other": np.array([1.0, 0, 0, 0])}, r"no entry for 'none' \(got \['other'\]\)"),
    ],
    ids=["zero_quaternion", "wrong_shape", "missing_method"],
)
def test_bad_orientations_are_named(faucet, ik, orientations, message) -> None:
    with pytest.raises(ValueError, match=message):
        check_candidates(faucet, {"none": _detour(faucet, 0.0, name="none")}, orientations, ik)


def test_a_path_infeasible_on_the_start_branch_is_retried_on_another(ik) -> None:
    """Sweeping the azimuth through 180° needs A1 past 170° reaching forwards, but not
    reaching backwards: the checker must find the other branch rather than reject the path."""
    sc = load_scenario(SCENARIO_DIR / "bolt_m20_nylon.yaml")
    t = np.linspace(0.0, 6.0, 400)
    s = t / t[-1]
    az = np.radians(150.0 + 45.0 * (10 * s**3 - 15 * s**4 + 6 * s**5))
    Y = np.column_stack([0.6 * np.cos(az), 0.6 * np.sin(az), np.full_like(az, 0.42)])
    forward = ik.solve(Y[0], _down(sc), seed=np.array([2.6, 0.5, 0.0, -1.4, 0.0, 1.2, 0.0]))
    assert forward.ok() and np.degrees(forward.q[0]) > 120.0
    (chk,) = check_candidates(sc, {"none": StandIn("none", t, Y)}, _down(sc), ik,
                              q_start=forward.q).values()  # fmt: skip
    assert chk.feasible, chk.reasons
    assert chk.start_branch > 0
    assert np.all(np.abs(np.degrees(chk.q[:, 0])) < 168.0)


@dataclass(frozen=True)
class _Variants:
    """Stand-in for lab.learn.approach.DetourVariants: one detour per side, or none."""

    by_side: dict

    def rollout(self, side: str):
        return self.by_side.get(side)


def _with_variants(c: StandIn, **by_side: StandIn):
    @dataclass(frozen=True)
    class WithVariants(StandIn):
        variants: _Variants | None = None
        planner: dict | None = None

    return WithVariants(c.method, c.t, c.Y, c.error_m, c.max_error_m, c.end_error_pct,
                        variants=_Variants(by_side), planner={"detour": None})  # fmt: skip


def _sided(c: StandIn, side: str, method: str) -> StandIn:
    @dataclass(frozen=True)
    class Sided(StandIn):
        planner: dict | None = None

    return Sided(method, c.t, c.Y, c.error_m, c.max_error_m, c.end_error_pct, {"detour": side})


def test_an_infeasible_candidate_is_replaced_by_its_first_feasible_detour(faucet, ik) -> None:
    through = _detour(faucet, 0.0, name="volume_dynamic")
    high = _detour(faucet, 0.12, name="volume_dynamic")
    cands = {
        "volume_dynamic": _with_variants(
            through, left=_sided(through, "left", "volume_dynamic"),
            right=_sided(high, "right", "volume_dynamic"),
        )
    }  # fmt: skip
    checks = check_candidates(faucet, cands, _down(faucet), ik)
    c = checks["volume_dynamic"]
    assert c.feasible and c.planner["detour"] == "right", c.reasons
    assert c.candidate.Y is high.Y and c.error_m == high.error_m
    assert c.planner["null_space_pushes"] >= 0
    # Without detours the candidate as planned is judged, and says why it fails.
    plain = check_candidates(faucet, cands, _down(faucet), ik, detours=False)["volume_dynamic"]
    assert not plain.feasible and plain.planner["detour"] is None


def test_failed_detours_add_their_reasons_and_unselectable_ones_are_not_checked(faucet, ik):
    through = _detour(faucet, 0.0, name="volume_static")
    worse = StandIn("volume_static", through.t, through.Y, error_m=1.0, max_error_m=1.0)
    cands = {
        "high": _detour(faucet, 0.12, name="high"),
        "volume_static": _with_variants(
            through, left=_sided(through, "left", "volume_static"),
            right=_sided(worse, "right", "volume_static"),
        ),
    }  # fmt: skip
    c = check_candidates(faucet, cands, _down(faucet), ik)["volume_static"]
    assert not c.feasible
    note = c.reasons[-1]
    assert note.startswith("detour variants infeasible too (left: ")
    assert "obstacle 'lamp'" in note
    assert "right: not checked, its mean error 1000.0 mm is not below the feasible" in note
