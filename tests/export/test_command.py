"""``lab export`` end to end on a bolt: the certificate's figures, the played file's verdict,
``lab run --trajectory`` on the exported CSV, and every refusal of bad input (one line, exit 2)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lab import cli
from lab.check.limits import LIMIT_TOLERANCE
from lab.export.replan import Source, mismatch
from lab.paths import SCENARIO_DIR
from lab.report import sha256_file
from lab.scenario import load_scenario

BOLT = SCENARIO_DIR / "bolt_m30_nylon.yaml"


def test_the_exported_bolt_trajectory_passes_when_played(exported) -> None:
    """The file read back and played in physics passes the verdict, inside the limits."""
    cert = exported.certificate()
    assert exported.returncode == 0
    sim = cert["simulated"]
    assert sim["passed"], sim["failures"]
    assert abs(sim["turned_angle_deg"] - 300.0) <= 3.0
    assert sim["slip_deg"] <= 2.0
    fraction = cert["limits"]["speed_fraction"]
    for kind in ("velocity", "acceleration"):
        peaks = cert["peak_ratio"][kind]
        assert max(peaks.values()) <= fraction * (1 + LIMIT_TOLERANCE), (kind, peaks)
    assert max(cert["peak_ratio"]["acceleration"].values()) >= 0.95 * fraction  # time-optimal
    assert cert["refusals"] == []
    assert cert["clearance"]["approach_to_setup"]["min_m"] >= 0.01
    assert 0.0 < cert["spline_overshoot"]["tcp_mm"] < 2.0
    for name, digest in cert["files_sha256"].items():
        assert sha256_file(exported.out / name) == digest


def test_the_exported_csv_plays_and_passes_with_lab_run(exported, tmp_path: Path, capsys) -> None:
    code = cli.main(["run", str(BOLT), "--trajectory", str(exported.csv), "--out", str(tmp_path)])
    report = json.loads((tmp_path / "bolt_m30_nylon.playback.json").read_text())
    assert code == 0, report["failures"]
    assert report["passed"]
    assert report["stages"]["demonstrate"]["ran"] is False
    assert report["stages"]["learn"]["ran"] is False
    assert report["trajectory"]["file"] == exported.csv.name
    assert report["twist"]["regrasps"] == 0


def test_a_report_the_replan_does_not_reproduce_is_named(exported) -> None:
    """The re-plan's candidate rows against a report: the same rows pass, one changed figure or
    another selection is named with the key and both values."""
    rp = exported.replanned()
    sc = load_scenario(BOLT)
    rows = rp["candidates"]
    report = {
        "approach": {"selected": rp["method"], "candidates": rows},
        "twist": {"regrasps": rp["regrasps"]},
    }
    src = Source(sc, Path("r.json"), report, "0" * 64)
    assert mismatch(src, rows, rp["method"], rp["regrasps"]) is None
    changed = [dict(r) for r in rows]
    changed[0]["error_m"] = changed[0]["error_m"] + 1e-6
    report["approach"]["candidates"] = changed
    why = mismatch(src, rows, rp["method"], rp["regrasps"])
    assert why is not None and f"[{rows[0]['method']}].error_m" in why
    report["approach"] = {"selected": "steering", "candidates": rows}
    why = mismatch(src, rows, rp["method"], rp["regrasps"])
    assert why is not None and "approach.selected" in why


def _report(tmp: Path, **changes: object) -> Path:
    """A report of the bolt scenario as a run writes its provenance (figures left out)."""
    from lab.report import provenance, skeleton

    sc = load_scenario(BOLT)
    data = skeleton(sc)
    data["provenance"] = provenance(sc, BOLT)
    data["passed"] = True
    data.update(changes)
    p = tmp / "report.json"
    p.write_text(json.dumps(data))
    return p


def _refused(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    code = cli.main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, err
    assert len(err) == 1 and err[0].startswith("error: "), err
    return err[0]


def test_bad_input_is_one_line_and_exit_2(exported, tmp_path: Path, capsys) -> None:
    out = str(tmp_path / "out")
    line = _refused(
        ["export", str(tmp_path / "nope.json"), "--format", "csv", "--out", out], capsys
    )
    assert "no such file" in line
    notes = tmp_path / "notes.txt"
    notes.write_text("hello")
    line = _refused(["export", str(notes), "--format", "csv", "--out", out], capsys)
    assert "expected REPORT.json or SCENARIO.yaml" in line
    line = _refused(["export", str(BOLT), "--format", "csv", "--rate", "0", "--out", out], capsys)
    assert "--rate" in line
    failed = _report(tmp_path, passed=False, failures=["slip 5.00 deg > 2.0 deg allowed"])
    line = _refused(["export", str(failed), "--format", "csv", "--out", out], capsys)
    assert "passed: got False" in line and "slip" in line
    robot = _report(tmp_path)
    data = json.loads(robot.read_text())
    data["provenance"]["urdf_sha256"] = {"iiwa7_gripper.urdf": "0" * 64}
    robot.write_text(json.dumps(data))
    line = _refused(["export", str(robot), "--format", "csv", "--out", out], capsys)
    assert "urdf_sha256" in line
    # lab run --trajectory: a missing file, a file of no known kind, another scenario's file
    run = ["run", str(BOLT), "--out", out, "--trajectory"]
    line = _refused([*run, str(tmp_path / "nope.csv")], capsys)
    assert "no such file" in line
    line = _refused([*run, str(notes)], capsys)
    assert "unknown file type" in line
    other = str(SCENARIO_DIR / "bolt_m24_nylon.yaml")
    line = _refused(["run", other, "--out", out, "--trajectory", str(exported.csv)], capsys)
    assert "expected 'bolt_m24_nylon'" in line
    bad = tmp_path / "bolt_m30_nylon.trajectory.json"
    bad.write_text(exported.json.read_text()[:1000])
    line = _refused([*run, str(bad)], capsys)
    assert "invalid text" in line
