"""The JSON report: the keys of docs/architecture.md §Report contract are always there, JSON is
plain, writes are atomic, provenance is real."""

from __future__ import annotations

import hashlib
import json
import math
import os
import stat
from pathlib import Path

import numpy as np
import pytest

from lab import report as rep
from lab.paths import ROBOT_URDF, SCENARIO_DIR
from lab.scenario import load_scenario, parse_scenario

SCENARIO = SCENARIO_DIR / "bolt_m30_nylon.yaml"

#: Every key of the report contract (docs/architecture.md §Report contract), as dotted paths.
CONTRACT = [
    "schema",
    "scenario",
    "seed",
    "passed",
    "failures",
    "demonstrations.approach.count",
    "demonstrations.approach.lengths",
    "demonstrations.twist.count",
    "demonstrations.twist.lengths",
    "demonstrations.twist.outliers_removed",
    "approach.candidates",
    "approach.selected",
    "approach.planned_end_error_pct",
    "approach.executed_end_error_pct",
    "approach.executed_min_clearance_m",
    "twist.gmm_components",
    "twist.bic",
    "twist.target_angle_deg",
    "twist.turned_angle_deg",
    "twist.slip_deg",
    "twist.axial_advance_mm",
    "twist.expected_advance_mm",
    "twist.regrasps",
    "twist.peak_joint_torque_nm",
    "twist.peak_to_peak.raw",
    "twist.peak_to_peak.mean",
    "twist.peak_to_peak.gmr",
    "twist.variance.raw",
    "twist.variance.mean",
    "twist.variance.gmr",
    "timings_s.total",
    "timings_s.demonstrate",
    "timings_s.learn",
    "timings_s.check",
    "timings_s.execute",
    "timings_s.record",
    "recording",
]


def _get(d: dict, dotted: str) -> object:
    for k in dotted.split("."):
        d = d[k]  # KeyError is the failure
    return d


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(SCENARIO)


@pytest.mark.parametrize("key", CONTRACT, ids=CONTRACT)
def test_skeleton_has_every_contract_key(scenario, key: str) -> None:
    _get(rep.skeleton(scenario), key)


def test_skeleton_is_not_a_pass_and_holds_no_figures(scenario) -> None:
    r = rep.skeleton(scenario)
    assert r["schema"] == "screwlab.report/1"
    assert r["passed"] is False
    assert r["twist"]["turned_angle_deg"] is None
    assert r["approach"]["candidates"] == []
    assert not any(s["ran"] for s in r["stages"].values())
    # what the scenario itself says is not a measured figure, and is filled in
    assert r["twist"]["target_angle_deg"] == 300.0
    assert r["twist"]["expected_advance_mm"] == pytest.approx(-3.5 * 300 / 360)


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (np.float64(1.5), 1.5),
        (np.int64(3), 3),
        (np.bool_(True), True),
        (float("nan"), None),
        (float("inf"), None),
        (np.array([1.0, np.nan]), [1.0, None]),
        ((1, 2), [1, 2]),
        ({1: np.float32(0.5)}, {"1": 0.5}),
        (Path("a/b"), "a/b"),
    ],
    ids=[
        "np-float",
        "np-int",
        "np-bool",
        "nan",
        "inf",
        "array-with-nan",
        "tuple",
        "int-key",
        "path",
    ],
)
def test_to_jsonable(value: object, expected: object) -> None:
    out = rep.to_jsonable(value)
    assert out == expected
    json.dumps(out, allow_nan=False)


def test_write_json_atomic_round_trip_and_mode(tmp_path: Path) -> None:
    p = rep.write_json_atomic(tmp_path / "sub" / "r.json", {"a": np.float64(2.0), "b": math.nan})
    assert json.loads(p.read_text()) == {"a": 2.0, "b": None}
    mode = stat.S_IMODE(p.stat().st_mode)
    assert mode & stat.S_IRGRP, f"report should be readable by others, mode {oct(mode)}"
    assert list(p.parent.iterdir()) == [p]


def test_write_json_atomic_keeps_the_old_file_when_writing_fails(tmp_path: Path) -> None:
    p = rep.write_json_atomic(tmp_path / "r.json", {"version": 1})
    before = p.read_bytes()
    with pytest.raises(TypeError):
        rep.write_json_atomic(p, {"bad": object()})
    assert p.read_bytes() == before
    assert [x.name for x in tmp_path.iterdir()] == ["r.json"], "a temp file was left behind"


def test_provenance_hashes_and_resolved_scenario(scenario) -> None:
    prov = rep.provenance(scenario, SCENARIO)
    want = hashlib.sha256(ROBOT_URDF.read_bytes()).hexdigest()
    assert prov["urdf_sha256"][ROBOT_URDF.name] == want
    assert prov["scenario_source"] == {
        "file": "scenarios/bolt_m30_nylon.yaml",
        "sha256": hashlib.sha256(SCENARIO.read_bytes()).hexdigest(),
    }
    assert prov["versions"]["pybullet"] == "3.2.7"
    assert prov["package_version"]
    # the resolved scenario rebuilds the very same scenario
    assert parse_scenario(prov["scenario_resolved"]) == scenario


def test_report_holds_no_absolute_path_or_clock(scenario, tmp_path: Path) -> None:
    r = rep.skeleton(scenario)
    r["provenance"] = rep.provenance(scenario, SCENARIO.resolve())
    text = rep.dumps(r)
    if str(Path.home()) != "/":
        assert str(Path.home()) not in text
    assert os.fspath(SCENARIO.resolve().parent) not in text


def _all_ran(r: dict) -> None:
    for s in rep.STAGES:
        r["stages"][s] = {"ran": True}


def test_an_unjudged_run_is_not_a_pass(scenario) -> None:
    r = rep.skeleton(scenario)
    _all_ran(r)
    r["stages"]["verdict"] = {"ran": False, "reason": "x"}
    r["stages"]["execute"] = {"ran": False, "reason": "x"}
    rep.finish(r, [])
    assert r["passed"] is False
    assert r["failures"] == ["not judged: stage(s) execute, verdict did not run, so no verdict"]
    rep.finish(r, ["stage record failed: disk full"])  # finishing again repeats nothing
    assert r["failures"] == [
        "stage record failed: disk full",
        "not judged: stage(s) execute, verdict did not run, so no verdict",
    ]


def test_a_judged_run_passes_only_without_failures(scenario) -> None:
    r = rep.skeleton(scenario)
    _all_ran(r)
    rep.finish(r, [])
    assert r["passed"] is True and r["failures"] == []
    rep.finish(r, ["slip 3 deg > 2 deg allowed"])
    assert r["passed"] is False and r["failures"] == ["slip 3 deg > 2 deg allowed"]


def test_timings_have_every_key(scenario) -> None:
    r = rep.skeleton(scenario)
    rep.fill_timings(r, {"total": 2.0, "learn": 1.0, "world": 0.5, "execute_phases": {"a": 1}})
    assert r["timings_s"] == {
        **dict.fromkeys(rep.TIMING_KEYS, 0.0),
        "total": 2.0,
        "learn": 1.0,
        "execute_phases": {"a": 1},
    }


def test_without_timings_ignores_only_timings(scenario) -> None:
    a, b = rep.skeleton(scenario), rep.skeleton(scenario)
    b["timings_s"]["total"] = 99.0
    assert rep.without_timings(a) == rep.without_timings(b)
    b["seed"] = 1
    assert rep.without_timings(a) != rep.without_timings(b)


@pytest.mark.parametrize("passed", [True, False], ids=["pass", "fail"])
def test_verdict_markdown(scenario, passed: bool) -> None:
    r = rep.skeleton(scenario)
    r["passed"] = passed
    r["failures"] = [] if passed else ["slip 3.00 deg > 2.0 deg allowed"]
    r["twist"]["turned_angle_deg"] = 299.5
    md = rep.verdict_markdown(r)
    assert md.startswith(f"# bolt_m30_nylon: {'PASS' if passed else 'FAIL'}")
    assert "299.50 deg" in md
    assert ("slip 3.00 deg" in md) is (not passed)
    assert "did not run" in md  # the skeleton's stages never ran
