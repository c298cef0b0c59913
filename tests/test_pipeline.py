"""Pipeline wiring: stage bookkeeping, the run's random streams, and that a run whose stages
did not all run is reported as such (never a pass, no invented figures)."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lab import pipeline as pl
from lab import record as rec
from lab import report as rep
from lab.paths import SCENARIO_DIR
from lab.scenario import load_scenario

BOLT = SCENARIO_DIR / "bolt_m30_nylon.yaml"
FAUCET = SCENARIO_DIR / "faucet_obstacle.yaml"


def _state():
    sc = load_scenario(BOLT)
    return pl._State(scenario=sc, rngs={}, report=rep.skeleton(sc))


def test_stage_bookkeeping() -> None:
    st = _state()
    events: list[tuple[str, str, str]] = []
    stages = pl._Stages(st, lambda *e: events.append(e))
    with stages.run("learn"):
        pass
    with stages.run("check"):
        raise pl.StageMissing("no candidates (the learn stage did not run)")
    with pytest.raises(RuntimeError), stages.run("execute"):
        raise RuntimeError("boom")
    assert st.report["stages"]["learn"] == {"ran": True}
    assert st.report["stages"]["check"] == {
        "ran": False,
        "reason": "no candidates (the learn stage did not run)",
    }
    assert st.report["stages"]["execute"]["ran"] is False
    assert [e[1:] for e in events] == [
        ("learn", "start"),
        ("learn", "done"),
        ("check", "start"),
        ("check", "skip"),
        ("execute", "start"),
        ("execute", "fail"),
    ]
    assert set(st.timings) == {"learn", "check", "execute"}


def test_unjudged_run_is_not_a_pass() -> None:
    st = _state()
    for s in ("demonstrate", "learn", "check", "world", "execute"):
        st.report["stages"][s] = {"ran": True}
    pl._finish_report(st)
    assert st.report["passed"] is False
    assert st.report["failures"] == ["not judged: stage(s) verdict did not run, so no verdict"]


def test_judged_run_passes_only_without_failures() -> None:
    st = _state()
    for s in rep.STAGES:
        st.report["stages"][s] = {"ran": True}
    pl._finish_report(st)
    assert st.report["passed"] is True
    st.failures.append("slip 3 deg > 2 deg allowed")
    pl._finish_report(st)
    assert st.report["passed"] is False


def test_demo_rng_is_the_demonstrators_child() -> None:
    sc = load_scenario(BOLT)
    children = np.random.default_rng(sc.seed).spawn(len(pl.RNG_ORDER))
    a = pl.demo_rng(sc).random(5)
    np.testing.assert_array_equal(a, children[pl.RNG_ORDER.index("demonstrate")].random(5))
    # the streams of the stages differ from each other
    assert not np.allclose(children[0].random(5), children[1].random(5))


def test_superquadrics_keep_rotation_and_shape() -> None:
    sc = load_scenario(FAUCET)
    (sq,) = pl.superquadrics(sc)
    ob = sc.obstacles[0]
    np.testing.assert_allclose(sq.center, ob.position_m)
    np.testing.assert_allclose(
        sq.rotation, Rotation.from_euler("z", 30, degrees=True).as_matrix(), atol=1e-12
    )
    assert float(sq.C(np.asarray(ob.position_m))) == pytest.approx(-1.0)
    # a point on the rotated first semi-axis lies on the surface
    p = np.asarray(ob.position_m) + sq.rotation[:, 0] * ob.semi_axes_m[0]
    assert float(sq.C(p)) == pytest.approx(0.0, abs=1e-9)


def test_superquadrics_grow_every_semi_axis() -> None:
    sc = load_scenario(FAUCET)
    (sq,) = pl.superquadrics(sc, grow_m=0.02)
    np.testing.assert_allclose(sq.semi_axes, np.asarray(sc.obstacles[0].semi_axes_m) + 0.02)


def _demo(t: np.ndarray, P: np.ndarray) -> SimpleNamespace:
    Q = np.tile(Rotation.from_euler("x", 180, degrees=True).as_quat(), (len(t), 1))
    rpy = np.unwrap(Rotation.from_quat(Q).as_euler("xyz"), axis=0)
    return SimpleNamespace(t=t, pose6=lambda: np.hstack([P, rpy]))


def test_approach_demo_single_is_passed_through() -> None:
    t = np.arange(45) * 0.1
    P = np.column_stack([np.linspace(0, 0.3, 45), np.zeros(45), 0.5 - 0.1 * t / t[-1]])
    tt, Y, Q, n_out = pl._approach_demo([_demo(t, P)])
    np.testing.assert_allclose(tt, t)
    np.testing.assert_allclose(Y, P, atol=1e-12)
    assert n_out == 0
    np.testing.assert_allclose(np.abs(Q[:, 0]), 1.0, atol=1e-12)


def test_approach_demo_averages_on_normalised_time() -> None:
    ta, tb = np.arange(41) * 0.1, np.arange(51) * 0.1
    Pa = np.column_stack([np.linspace(0, 0.2, 41)] * 3)
    Pb = np.column_stack([np.linspace(0, 0.4, 51)] * 3)
    t, Y, _, _ = pl._approach_demo([_demo(ta, Pa), _demo(tb, Pb)])
    assert len(t) == 46  # the median length
    assert t[-1] == pytest.approx(4.5)  # the mean duration
    np.testing.assert_allclose(Y[-1], [0.3] * 3)
    np.testing.assert_allclose(Y[:, 0], np.linspace(0, 0.3, 46), atol=1e-12)


def test_run_without_the_later_stages_reports_what_did_not_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The real world build and IK with every other stage absent: nothing is made up."""

    def missing(*_a: object, **_k: object) -> None:
        raise pl.StageMissing("skipped (test)")

    for name in ("_demonstrate", "_learn"):
        monkeypatch.setattr(pl, name, missing)
    sc = load_scenario(BOLT)
    out = pl.run_scenario(sc, scenario_file=BOLT, out_dir=tmp_path)
    r = json.loads(out.json_path.read_text())
    assert r == rep.to_jsonable(out.report)
    assert r["passed"] is False and out.passed is False
    assert r["stages"]["world"] == {"ran": True}
    assert r["stages"]["learn"] == {"ran": False, "reason": "skipped (test)"}
    assert r["twist"]["turned_angle_deg"] is None
    assert r["approach"]["executed_end_error_pct"] is None
    assert r["approach"]["candidates"] == []
    assert r["reachability"]["pregrasp"]["reachable"] is True
    assert r["recording"] == "bolt_m30_nylon.rrd"
    assert set(r["timings_s"]) == set(rep.TIMING_KEYS)
    assert r["timings_s"]["total"] >= r["timings_s"]["record"] > 0
    rows = rec.entity_rows(out.rrd_path)
    assert rows["/robot/joints/iiwa_joint_1"]["temporal"] == 1  # robot at its start posture
    assert any(k.startswith("/world/bodies/fixture") for k in rows)
    assert not any(k.startswith("/world/candidates") for k in rows)


def test_no_record_writes_no_recording(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def missing(*_a: object, **_k: object) -> None:
        raise pl.StageMissing("skipped (test)")

    for name in ("_demonstrate", "_learn", "_build_world"):
        monkeypatch.setattr(pl, name, missing)
    out = pl.run_scenario(load_scenario(BOLT), out_dir=tmp_path, record=False)
    assert out.rrd_path is None
    assert [p.name for p in tmp_path.iterdir()] == ["bolt_m30_nylon.json"]
    assert out.report["recording"] is None
    assert out.report["stages"]["record"] == {"ran": False, "reason": "--no-record"}


def test_a_failed_recording_keeps_the_report(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def missing(*_a: object, **_k: object) -> None:
        raise pl.StageMissing("skipped (test)")

    def broken(*_a: object, **_k: object) -> None:
        raise OSError("disk full")

    for name in ("_demonstrate", "_learn", "_build_world"):
        monkeypatch.setattr(pl, name, missing)
    monkeypatch.setattr(rec, "write_recording", broken)
    out = pl.run_scenario(load_scenario(BOLT), out_dir=tmp_path)
    r = json.loads(out.json_path.read_text())
    assert r["stages"]["record"] == {"ran": False, "reason": "failed: disk full"}
    assert "recording failed: OSError: disk full" in r["failures"]
    assert r["passed"] is False and r["recording"] is None
    assert "disk full" in capsys.readouterr().err
