"""Per-scenario regression tests: each scenario file, run end to end, meets its ``expect`` block.

The figures are checked here again from the report, independently of ``lab.verdict`` (two paths,
one answer). The runs happen once per session (see ``conftest.py``); a missing figure is a
failure.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from rerun.chunk import RrdReader

from lab import record as rec
from lab import report as rep
from lab.learn.potentials import METHODS
from lab.paths import SCENARIO_DIR
from lab.scenario import load_scenario
from lab.tightening import seated_advance_m

SCENARIO_FILES = sorted(SCENARIO_DIR.glob("*.yaml"))

IDS = [f.stem for f in SCENARIO_FILES]


@pytest.fixture(params=SCENARIO_FILES, ids=IDS)
def case(request, scenario_runs):
    sc = load_scenario(request.param)
    return sc, scenario_runs.report(sc.name)


def test_report_file_is_complete(case) -> None:
    sc, r = case
    assert r["schema"] == rep.SCHEMA
    assert r["scenario"] == sc.name and r["seed"] == sc.seed
    assert set(rep.TIMING_KEYS) <= set(r["timings_s"]) <= {*rep.TIMING_KEYS, "execute_phases"}
    assert r["provenance"]["scenario_resolved"]["name"] == sc.name
    skeleton = rep.skeleton(sc)
    for section in ("demonstrations", "approach", "twist"):
        assert set(skeleton[section]) <= set(r[section]), section


def test_every_stage_ran(case) -> None:
    """Every stage runs, except the physics of a scenario whose plan must be refused (a blocked
    route): then only ``execute`` is left out, with the refusal as its reason."""
    sc, r = case
    not_run = {k: v.get("reason") for k, v in r["stages"].items() if not v["ran"]}
    if sc.expect.passed is False and r["approach"]["selected"] is None:
        assert not_run == {"execute": "not executed: no feasible approach candidate"}
        return
    assert not not_run


def test_verdict_matches_expectation(case) -> None:
    sc, r = case
    assert r["passed"] is sc.expect.passed, r["failures"]


def test_key_figures_meet_the_expect_block(case) -> None:
    sc, r = case
    ex, a, tw = sc.expect, r["approach"], r["twist"]
    if not ex.passed:
        pytest.skip("this scenario is expected to fail; its figures are not bounded")
    if sc.tightening is None or sc.tightening.strategy == "angle":  # a torque stop sets the angle
        assert abs(tw["turned_angle_deg"] - sc.task.turn_deg) <= ex.turned_angle_tol_deg
    assert abs(tw["axial_advance_mm"] - seated_advance_m(sc) * 1e3) <= ex.advance_tol_mm
    assert tw["slip_deg"] <= ex.slip_max_deg
    assert a["executed_end_error_pct"] <= ex.end_error_max_pct
    if sc.obstacles:
        margin = sc.checks.clearance_margin_m if ex.min_clearance_m is None else ex.min_clearance_m
        assert a["executed_min_clearance_m"] >= margin
    if ex.selected_method is not None:
        assert a["selected"] == ex.selected_method
    if ex.regrasps is not None:
        assert tw["regrasps"] == ex.regrasps
    selected = [c for c in a["candidates"] if c["selected"]]
    assert len(selected) == 1 and selected[0]["feasible"] and selected[0]["method"] == a["selected"]
    if ex.plain_dmp_collides:
        (plain,) = [c for c in a["candidates"] if c["method"] == "none"]
        assert plain["collision_free"] is False and plain["feasible"] is False


def test_candidates_are_the_six_methods(case) -> None:
    _, r = case
    assert [c["method"] for c in r["approach"]["candidates"]] == list(METHODS)


def test_recording_holds_what_the_report_says(case, scenario_runs) -> None:
    """Read the real recording back: a recording that silently lost data fails here."""
    sc, r = case
    path = scenario_runs.recording(sc.name)
    assert r["recording"] == path.name
    rows = rec.entity_rows(path)
    texts = {
        c.entity_path: c.to_record_batch().to_pydict()["TextDocument:text"][0][0]
        for c in RrdReader(path).stream()
        if c.entity_path in ("/verdict", "/provenance")
    }
    # the JSON's verdict, its candidates' plan times restated on sim_time
    assert "at t = " not in texts["/verdict"]
    times = re.compile(r"at (?:t =|sim_time|plan time) -?[0-9.]+ s(?: if executed)?")
    assert times.sub("at T", texts["/verdict"]) == times.sub("at T", rep.verdict_markdown(r))
    assert f"seed {sc.seed}" in texts["/provenance"]
    assert any(k.startswith("/iiwa7_r800_2f85/visual_geometries") for k in rows)
    if r["stages"]["world"]["ran"]:
        assert any(k.startswith("/world/bodies/") for k in rows)
    if r["stages"]["learn"]["ran"]:
        for m in METHODS:
            assert rows[f"/world/candidates/{m}"]["static"] == 1
        for c in RrdReader(path).stream():
            if c.entity_path == "/world/demos/twist/raw":
                strips = c.to_record_batch().to_pydict()["LineStrips3D:strips"][0]
                assert len(strips) == r["demonstrations"]["twist"]["count"]
    ex = r.get("execution") or {}
    if r["stages"]["execute"]["ran"]:
        k = ex["trace_samples"]
        for j in range(1, 8):
            assert rows[f"/robot/joints/iiwa_joint_{j}"]["temporal"] == k
        series = ["twist/turned_angle/turned", "twist/advance/advance", "twist/slip/slip"]
        if sc.obstacles:
            series.append("clearance/clearance")
        for line in series:
            assert rows[f"/series/{line}"]["temporal"] == k, line


def test_cli_exit_code_and_table(scenario_runs) -> None:
    reports = [scenario_runs.report(f.stem) for f in SCENARIO_FILES]
    assert scenario_runs.returncode == (0 if all(r["passed"] for r in reports) else 1), (
        scenario_runs.stderr[-3000:]
    )
    assert "Traceback" not in scenario_runs.stderr
    for r in reports:
        assert r["scenario"] in scenario_runs.stdout
        assert ("PASS" if r["passed"] else "FAIL") in scenario_runs.stdout


def test_same_scenario_and_seed_give_the_same_report(scenario_runs) -> None:
    name = scenario_runs.repeat_name
    first = scenario_runs.report(name)
    second = json.loads((scenario_runs.repeat_out / f"{name}.json").read_text())
    assert scenario_runs.repeat_returncode in (0, 1)
    assert not (scenario_runs.repeat_out / f"{name}.rrd").exists()  # --no-record
    a, b = rep.without_timings(first), rep.without_timings(second)
    # the second run was not recorded; everything else must be identical
    for x in (a, b):
        x.pop("recording")
        x["stages"].pop("record")
    assert a == b


def test_demo_files_reproduce_the_scripted_run(scenario_runs) -> None:
    """``lab demos`` writes the run's own demonstrations; ``lab run --demos`` on them gives the
    same report as the scripted run (the files round-trip exactly)."""
    assert scenario_runs.demos_returncode == 0, scenario_runs.demos_stderr
    assert scenario_runs.from_files_returncode in (0, 1), scenario_runs.from_files_stderr
    name = scenario_runs.repeat_name
    scripted = rep.without_timings(scenario_runs.report(name))
    loaded = rep.without_timings(
        json.loads((scenario_runs.from_files_out / f"{name}.json").read_text())
    )
    assert loaded["demonstrations"]["source"].startswith("files: ")
    for x in (scripted, loaded):
        x.pop("recording")
        x["stages"].pop("record")
        x["demonstrations"].pop("source")
    assert loaded == scripted


def _columns(chunk) -> dict[str, list]:
    """A chunk's component columns as lists (the time column is skipped: its nanosecond
    durations do not convert to ``datetime.timedelta``)."""
    rb = chunk.to_record_batch()
    return {n: rb.column(n).to_pylist() for n in rb.schema.names if ":" in n}


def _frames(path) -> tuple[dict[str, tuple], dict[str, tuple]]:
    """Static transforms by child frame, and each joint's columns (times, T list)."""
    from scipy.spatial.transform import Rotation

    def T_of(tr, q):
        T = np.eye(4)
        T[:3, :3] = Rotation.from_quat(q).as_matrix()
        T[:3, 3] = tr
        return T

    static, dynamic = {}, {}
    for c in RrdReader(path).stream():
        d = _columns(c)
        if c.entity_path == "/tf_static":
            for ch, pa, tr, q in zip(
                d["Transform3D:child_frame"],
                d["Transform3D:parent_frame"],
                d["Transform3D:translation"],
                d["Transform3D:quaternion"],
                strict=True,
            ):
                static[ch[0]] = (pa[0], T_of(tr[0], q[0]))
        elif c.entity_path.startswith("/robot/joints/") and not c.is_static:
            child = d["Transform3D:child_frame"][0][0]
            Ts = [
                T_of(tr[0], q[0])
                for tr, q in zip(
                    d["Transform3D:translation"], d["Transform3D:quaternion"], strict=True
                )
            ]
            dynamic[child] = (d["Transform3D:parent_frame"][0][0], Ts)
    return static, dynamic


def test_recorded_robot_reaches_the_recorded_tcp(case, scenario_runs) -> None:
    """Two paths, one answer: the URDF chain composed from the recorded joint transforms puts
    the TCP where the recorded TCP point is (a recording with a wrong joint fails)."""
    sc, r = case
    if not r["stages"]["execute"]["ran"]:
        pytest.skip("nothing was executed")
    path = scenario_runs.recording(sc.name)
    static, dynamic = _frames(path)
    tcp = None
    for c in RrdReader(path).stream():
        if c.entity_path == "/world/tcp/point" and not c.is_static:
            tcp = np.array([p[0] for p in _columns(c)["Points3D:positions"]])
    k = len(tcp)
    for i in np.linspace(0, k - 1, 7).astype(int):
        frame, T = "tcp", np.eye(4)
        while frame != "iiwa_link_0":
            parent, Tf = (
                (dynamic[frame][0], dynamic[frame][1][i]) if frame in dynamic else static[frame]
            )
            T = Tf @ T
            frame = parent
        np.testing.assert_allclose(T[:3, 3], tcp[i], atol=1e-4, err_msg=f"sample {i}")
