"""The scripted demonstrator: reproducibility, geometry of the taught task, and the human-like
variation measured from the recorded poses (never read back from the script, except the
glitch ground truth for the spike-removal recall/precision)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.ndimage import median_filter
from scipy.spatial.transform import Rotation

from lab.check.twist import stroke_count
from lab.demo.demonstrator import (
    DemonstrationError,
    _grip_shifts,
    _Kinematics,
    _plan_approach,
    _plan_twist,
    _plan_twist_at,
    demonstrate,
)
from lab.learn.preprocess import remove_spikes
from lab.paths import SCENARIO_DIR
from lab.scenario import Scenario, load_scenario
from lab.sim.ik import IKSolver

SCENARIOS = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


@pytest.fixture
def small(variant):
    """A scenario with two twist demonstrations (faster)."""
    return lambda sc: variant(sc, twist_count=2)


def test_same_seed_same_demos(scenario, small):
    sc = small(scenario("bolt_m30_nylon"))
    a = demonstrate(sc, np.random.default_rng(11))
    b = demonstrate(sc, np.random.default_rng(11))
    assert a.same_data(b)
    for x, y in zip(a.all(), b.all(), strict=True):
        assert np.array_equal(x.position, y.position)
        assert np.array_equal(x.quat_xyzw, y.quat_xyzw)
        assert x.truth == y.truth


def test_other_seed_other_demos(scenario, small):
    sc = small(scenario("bolt_m30_nylon"))
    a = demonstrate(sc, np.random.default_rng(11))
    c = demonstrate(sc, np.random.default_rng(12))
    assert not a.same_data(c)
    assert not any(
        len(x) == len(y) and np.array_equal(x.position, y.position)
        for x, y in zip(a.all(), c.all(), strict=True)
    )


def test_counts_do_not_reshuffle_other_demos(scenario, variant):
    """Each demonstration has its own child generator: more twists leave the first ones as is."""
    sc = scenario("bolt_m30_nylon")
    a = demonstrate(variant(sc, twist_count=2), np.random.default_rng(5))
    b = demonstrate(variant(sc, twist_count=3), np.random.default_rng(5))
    assert a.approach[0].same_data(b.approach[0])
    assert all(x.same_data(y) for x, y in zip(a.twist, b.twist[:2], strict=True))


@pytest.mark.parametrize("name", SCENARIOS, ids=SCENARIOS)
def test_counts_lengths_and_meta(name, scenario, default_demos):
    sc = scenario(name)
    d = sc.demonstrator
    ds = default_demos(name)
    assert len(ds.approach) == d.approach_count and len(ds.twist) == d.twist_count
    for demo, (lo, hi) in [(x, d.approach_duration_s) for x in ds.approach] + [
        (x, d.twist_duration_s) for x in ds.twist
    ]:
        assert round(lo / d.sample_period_s) <= len(demo) <= round(hi / d.sample_period_s)
        assert np.allclose(np.diff(demo.t), d.sample_period_s) and demo.t[0] == 0.0
        assert demo.meta["scenario"] == sc.name and demo.meta["frame"] == "base"
        assert demo.meta["seed"] == sc.seed
        assert np.allclose(np.linalg.norm(demo.quat_xyzw, axis=1), 1.0, atol=1e-6)
    assert [x.meta["index"] for x in ds.twist] == list(range(d.twist_count))


@pytest.mark.parametrize("name", SCENARIOS, ids=SCENARIOS)
def test_taught_on_the_shifted_copy(name, scenario, default_demos):
    """Approach ends at the teaching pre-grasp, the twist starts at the teaching grasp, turns by
    turn_sign·turn_deg about the object axis and advances by the thread (within the noise)."""
    sc = scenario(name)
    d = sc.demonstrator
    ds = default_demos(name)
    off = np.asarray(d.teach_offset_m)
    # Tolerances: route deviation is zero at the ends; drift, tremor and lag are not.
    tol = d.drift_mm * 1e-3 + 3 * d.tremor_amplitude_mm[1] * 1e-3 + 1e-3
    for a in ds.approach:
        assert np.linalg.norm(a.position[0] - sc.T_base_start()[:3, 3]) < tol
        assert np.linalg.norm(a.position[-1] - (sc.T_base_pregrasp()[:3, 3] + off)) < tol
    for tw in ds.twist:
        assert np.linalg.norm(tw.position[0] - (sc.T_base_grasp()[:3, 3] + off)) < tol
        # Turned angle about the object axis: sum of the sample-to-sample rotations.
        R = Rotation.from_quat(tw.quat_xyzw)
        axis = sc.T_base_object()[:3, 2]
        turned = np.degrees(np.sum((R[1:] * R[:-1].inv()).as_rotvec() @ axis))
        strokes = _taught_strokes(sc)  # one stroke beyond a full turn
        assert turned == pytest.approx(sc.turn_sign * sc.task.turn_deg / strokes, abs=2.0)
        advance = (tw.position[-1] - tw.position[0]) @ axis
        assert advance == pytest.approx(sc.expected_advance_m / strokes, abs=tol)


def _taught_strokes(sc: Scenario) -> int:
    """:func:`stroke_count`, and one more for the shipped scenario whose wrist has no room."""
    return stroke_count(sc) + (sc.name == "bolt_m30_nylon_yawed")


def test_a_stroke_no_grip_has_room_for_is_taught_in_two(scenario, default_demos):
    """The yawed M30: no grip of the hex leaves A7 room for 300 deg, so the teacher turns in
    two 150 deg strokes (the unyawed bolt in one)."""
    sc = scenario("bolt_m30_nylon_yawed")
    assert stroke_count(sc) == 1
    axis = sc.T_base_object()[:3, 2]
    for tw in default_demos("bolt_m30_nylon_yawed").twist:
        R = Rotation.from_quat(tw.quat_xyzw)
        turned = np.degrees(np.sum((R[1:] * R[:-1].inv()).as_rotvec() @ axis))
        assert turned == pytest.approx(sc.turn_sign * 150.0, abs=2.0)


def _band_amplitude(x: np.ndarray, dt: float, band: tuple[float, float]) -> float:
    """sqrt(2)·RMS of the band-passed signal, mean over the channels (m)."""
    r = np.linspace(0.0, 1.0, len(x))[:, None]
    x = x - (x[0] + r * (x[-1] - x[0]))  # no jump at the FFT's wrap-around
    X = np.fft.rfft(x, axis=0)
    f = np.fft.rfftfreq(len(x), dt)
    X[(f < band[0]) | (f > band[1])] = 0.0
    y = np.fft.irfft(X, n=len(x), axis=0)
    return float(np.mean(np.sqrt(2.0 * np.mean(y**2, axis=0))))


def test_tremor_amplitude_in_band(scenario, variant):
    """Recorded at 100 Hz (10 Hz cannot resolve a 6-12 Hz tremor), the TCP's tremor amplitude
    lies in the configured range: the robot really carries the hand's tremor."""
    sc = variant(scenario("bolt_m30_nylon"), sample_period_s=0.01, twist_count=2, glitches=(0, 0))
    d = sc.demonstrator
    lo, hi = (a * 1e-3 for a in d.tremor_amplitude_mm)
    for demo in demonstrate(sc, np.random.default_rng(5)).all():
        amp = _band_amplitude(demo.position, 0.01, d.tremor_band_hz)
        assert 0.8 * lo <= amp <= 1.15 * hi
        assert amp / demo.truth["tremor_amplitude_m"] == pytest.approx(1.0, abs=0.2)


def test_no_tremor_when_switched_off(scenario, variant):
    sc = variant(
        scenario("bolt_m30_nylon"),
        sample_period_s=0.01,
        twist_count=2,
        glitches=(0, 0),
        tremor_amplitude_mm=(0.0, 0.0),
    )
    for demo in demonstrate(sc, np.random.default_rng(5)).all():
        assert _band_amplitude(demo.position, 0.01, (6.0, 12.0)) < 0.05e-3


def _turn_speed_cv(demo) -> float:
    """Relative RMS of the turning speed over the middle 60 % of a twist (from the yaw)."""
    w = np.diff(demo.pose6()[:, 5]) / demo.sample_period_s
    n = len(w)
    mid = w[int(0.2 * n) : int(0.8 * n)]
    return float(np.std(mid) / abs(np.mean(mid)))


@pytest.mark.parametrize("sv", [0.0, 0.3, 0.6], ids=["sv0", "sv0.3", "sv0.6"])
def test_speed_variation(sv, scenario, variant):
    """Without hesitations, the measured relative RMS of the turning speed is the configured
    speed_variation (0 gives a steady turn: the variation is not a rescaled time)."""
    sc = variant(scenario("bolt_m30_nylon"), hesitations=(0, 0), speed_variation=sv)
    cv = np.mean([_turn_speed_cv(x) for x in demonstrate(sc, np.random.default_rng(3)).twist])
    if sv == 0.0:
        assert cv < 0.05
    else:
        assert 0.75 * sv <= cv <= 1.3 * sv


def _hesitations(demo) -> int:
    """Dips of the turning speed below 30 % of its median in the middle 70 % of a twist."""
    w = np.abs(np.convolve(np.diff(demo.pose6()[:, 5]), np.ones(3) / 3, mode="same"))
    n = len(w)
    inner = slice(int(0.15 * n), int(0.85 * n))
    low = np.zeros(n, dtype=bool)
    low[inner] = w[inner] < 0.3 * np.median(w[inner])
    return int(np.sum(np.diff(low.astype(int)) == 1))


@pytest.mark.parametrize("count", [(0, 0), (2, 2), (0, 2)], ids=["none", "two", "zero-to-two"])
def test_hesitations(count, scenario, variant):
    sc = variant(scenario("bolt_m30_nylon"), hesitations=count)
    found = [_hesitations(x) for x in demonstrate(sc, np.random.default_rng(3)).twist]
    assert all(count[0] <= k <= count[1] for k in found)
    if count == (0, 2):
        assert len(set(found)) > 1  # drawn per demonstration


def _glitch_events(demo) -> int:
    """Isolated jumps of the recorded position away from its running median (> 3 mm)."""
    P = demo.position
    off = np.linalg.norm(P - median_filter(P, size=(7, 1), mode="nearest"), axis=1) > 3e-3
    return int(np.sum(np.diff(np.r_[0, off.astype(int)]) == 1))


@pytest.mark.parametrize("name", ["bolt_m30_nylon", "bottle_cap"], ids=["bolt_m30", "cap"])
def test_glitch_counts_in_range(name, scenario, default_demos):
    """Twist demonstrations (slow enough that this running-median count sees a 5 mm jump; on
    the fast approach a glitch can be smaller than one sample's motion, so the approach is
    covered by the ground-truth tests below)."""
    lo, hi = scenario(name).demonstrator.glitches
    counts = [_glitch_events(x) for x in default_demos(name).twist]
    assert all(lo <= k <= hi for k in counts)
    assert len(set(counts)) > 1


def test_glitches_only_in_the_record(scenario, small, variant):
    """Glitches are sensor errors: without them the same demonstration is the same motion
    everywhere except at the glitched samples."""
    sc = small(scenario("bolt_m30_nylon"))
    with_g = demonstrate(sc, np.random.default_rng(8))
    without = demonstrate(variant(sc, glitches=(0, 0)), np.random.default_rng(8))
    for a, b in zip(with_g.all(), without.all(), strict=True):
        hit = list(a.truth["glitch_indices"])
        assert hit and np.array_equal(np.delete(a.position, hit, 0), np.delete(b.position, hit, 0))
        jumps = np.linalg.norm(a.position[hit] - b.position[hit], axis=1)
        assert np.all((jumps >= 5e-3 - 1e-9) & (jumps <= 15e-3 + 1e-9))
        assert np.array_equal(a.quat_xyzw, b.quat_xyzw)


@pytest.mark.parametrize("name", ["bolt_m30_nylon", "bottle_cap"], ids=["bolt_m30", "cap"])
def test_spike_removal_finds_the_glitches(name, default_demos):
    """The learner's spike removal (lab.learn.preprocess.remove_spikes) on pose6: recall and
    precision >= 0.9 over the approach and twist demonstrations of the scenario's own seed."""
    tp = fp = fn = 0
    for demo in default_demos(name).all():
        truth = set(demo.truth["glitch_indices"])
        found = set(np.flatnonzero(remove_spikes(demo.pose6()).mask).tolist())
        tp, fp, fn = tp + len(truth & found), fp + len(found - truth), fn + len(truth - found)
    assert tp / (tp + fn) >= 0.9
    assert tp / (tp + fp) >= 0.9


def test_pose6_unwrapped_for_tool_down(default_demos):
    """Tool-down roll sits near ±π: pose6 must not jump by 2π between samples."""
    for demo in default_demos("bolt_m30_nylon").all():
        p6 = demo.pose6()
        assert np.max(np.abs(np.diff(p6[:, 3:], axis=0))) < 0.5
        assert np.allclose(np.abs(p6[0, 3]), np.pi, atol=0.1)


def test_too_large_a_turn_is_reported(scenario, small, monkeypatch):
    """A stroke beyond what the wrist can turn is named (taught in one motion on purpose, and
    the teacher allowed no stroke more)."""
    monkeypatch.setattr("lab.check.twist.ONE_MOTION_MAX_DEG", 1e9)
    monkeypatch.setattr("lab.demo.demonstrator.MORE_STROKES", 0)
    sc = scenario("bottle_cap")
    sc = sc.model_copy(update={"task": sc.task.model_copy(update={"turn_deg": 600.0})})
    with pytest.raises(DemonstrationError, match="bottle_cap: twist"):
        demonstrate(small(sc), np.random.default_rng(0))


def test_a_long_turn_is_taught_as_one_stroke(scenario, small):
    sc = scenario("bottle_cap")
    sc = sc.model_copy(update={"task": sc.task.model_copy(update={"turn_deg": 600.0})})
    assert stroke_count(sc) == 3
    demos = demonstrate(small(sc), np.random.default_rng(0))
    axis = sc.T_base_object()[:3, 2]
    for tw in demos.twist:
        R = Rotation.from_quat(tw.quat_xyzw)
        turned = np.degrees(np.sum((R[1:] * R[:-1].inv()).as_rotvec() @ axis))
        assert turned == pytest.approx(sc.turn_sign * 200.0, abs=2.0)


def test_the_teacher_grips_at_a_symmetric_equivalent_that_fits() -> None:
    """A stated yaw whose own grip leaves A7 no room for the turn is taught from an equivalent
    (the hex every 60 deg), as the executor grips; the stated grip is tried first."""
    sc = load_scenario(SCENARIO_DIR / "bolt_m20_nylon.yaml")
    data = sc.model_dump()
    data["task"]["grasp_yaw_deg"] = 60.0
    sc60 = Scenario.model_validate(data)
    shifts = _grip_shifts(sc60)
    assert shifts[0] == 0.0 and len(shifts) == 6
    assert all(abs(s / (math.pi / 3) - round(s / (math.pi / 3))) < 1e-9 for s in shifts)
    ik = IKSolver()
    try:
        kin = _Kinematics(ik)
        with pytest.raises(DemonstrationError):
            _plan_twist_at(kin, ik, sc60, 0.0, 1)
        nominal = _plan_twist(kin, ik, sc60)
        assert np.min(kin.margin(nominal.q)) >= 0.0
    finally:
        ik.close()


@pytest.mark.parametrize("rpy", [(25.0, 0.0, 0.0), (17.678, -17.678, 0.0), (0.0, -25.0, 0.0)])
def test_a_fixture_tilted_round_past_a1s_seam_is_approached_from_the_other_branch(rpy) -> None:
    """bolt_m20_tilted tilted 25 deg (about x, about -y, or between): reached forwards from the
    IK start posture, the pre-grasp needs A1 2-9 deg past its 170 deg; the teacher approaches
    from another branch (the flipped shoulder) and every joint stays inside its limits."""
    sc = load_scenario(SCENARIO_DIR / "bolt_m20_tilted.yaml")
    data = sc.model_dump()
    data["object"]["pose"]["rpy_deg"] = list(rpy)
    tilted = Scenario.model_validate(data)
    ik = IKSolver()
    try:
        kin = _Kinematics(ik)
        nominal = _plan_approach(kin, ik, tilted)
        assert np.min(kin.margin(nominal.q)) >= 0.0
    finally:
        ik.close()
