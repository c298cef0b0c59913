"""The campaign on Ray, end to end: a small campaign on a local Ray (2 workers), interrupted
with Ctrl-C and resumed; the same campaign on 1 worker gives the same reports; a shared skill
gives the report a fresh run gives. Kept to three short faucet runs (about a minute)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lab import cli
from lab.campaign.engine import execute_run, prepare
from lab.campaign.perturb import perturb
from lab.campaign.plan import RunSpec
from lab.paths import SCENARIO_DIR
from lab.record import entity_rows
from lab.scenario import load_scenario

pytestmark = pytest.mark.slow

FAUCET = SCENARIO_DIR / "faucet_obstacle.yaml"
CAMPAIGN = {
    "name": "small",
    "seed": 1,
    "scenarios": [str(FAUCET)],
    "seeds": [90],
    "perturbations": {"grip_force_scale": {"values": [0.8]}, "obstacle_dy_mm": {"values": [15]}},
    "plan": {"kind": "grid", "sweep": "each"},
    "budget": {"max_runs": 3},
}
IGNORED = {"timings_s"}


def _comparable(report: dict) -> dict:
    out = {k: v for k, v in report.items() if k not in IGNORED}
    out["stages"] = {k: v for k, v in report["stages"].items() if k != "record"}
    prov = dict(out.get("provenance", {}))
    prov.pop("versions", None)
    out["provenance"] = prov
    return out


def _reports(d: Path) -> dict[str, dict]:
    return {p.stem: json.loads(p.read_text()) for p in sorted((d / "runs").glob("*.json"))}


def _interrupted(campaign_file: Path, out: Path) -> dict:
    """Start the campaign in a subprocess on 2 workers and press Ctrl-C after the first report."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "lab",
            "campaign",
            str(campaign_file),
            "--workers",
            "2",
            "--out",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        env=env,
        text=True,
    )
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None:
        if list((out / "runs").glob("*.json")):
            proc.send_signal(signal.SIGINT)
            break
        time.sleep(0.2)
    text, _ = proc.communicate(timeout=120)
    files = sorted((out / "runs").iterdir())
    return {
        "out": out,
        "code": proc.returncode,
        "text": text,
        "files": files,
        "mtimes": {p.name: p.stat().st_mtime_ns for p in files},
    }


def test_interrupt_resume_and_the_same_reports_on_one_worker(tmp_path: Path) -> None:
    """One test (the steps build on each other, and xdist must not split them)."""
    import yaml

    campaign_file = tmp_path / "small.yaml"
    campaign_file.write_text(yaml.safe_dump(CAMPAIGN))
    interrupted = _interrupted(campaign_file, tmp_path / "a")
    _check_interrupt(interrupted)
    _check_resume(interrupted, campaign_file)
    _check_one_worker(interrupted, campaign_file, tmp_path / "b")


def _check_interrupt(interrupted: dict) -> None:
    assert interrupted["code"] in (130, 0), interrupted["text"]
    names = [p.name for p in interrupted["files"]]
    assert not [n for n in names if n.endswith(".tmp")], names
    for p in interrupted["files"]:
        if p.suffix == ".json":
            assert json.loads(p.read_text())["schema"] == "screwlab.report/1"
    if interrupted["code"] == 130:
        summary = json.loads((interrupted["out"] / "campaign.json").read_text())
        assert summary["interrupted"] and summary["runs_not_run"]
        assert "--resume" in interrupted["text"]


def _check_resume(interrupted: dict, campaign_file: Path) -> None:
    out = interrupted["out"]
    done = {p.stem for p in interrupted["files"] if p.suffix == ".json"}
    # a report left half-written by a killed non-atomic writer must not count as done
    planned = [
        "faucet_obstacle-s90-nominal",
        "faucet_obstacle-s90-c000",
        "faucet_obstacle-s90-c001",
    ]
    todo = [r for r in planned if r not in done]
    if todo:
        (out / "runs" / f"{todo[0]}.json").write_text('{"schema": "screwlab.report/1", "pa')
    assert (
        cli.main(["campaign", str(campaign_file), "--out", str(out), "--resume", "--workers", "2"])
        == 0
    )
    summary = json.loads((out / "campaign.json").read_text())
    assert summary["runs_done"] == 3 and summary["runs_resumed"] == len(done)
    for name, m in interrupted["mtimes"].items():
        if name.endswith(".json"):
            assert (out / "runs" / name).stat().st_mtime_ns == m  # not rewritten
    assert set(_reports(out)) == set(planned)


def _check_one_worker(interrupted: dict, campaign_file: Path, tmp_path: Path) -> None:
    assert cli.main(["campaign", str(campaign_file), "--out", str(tmp_path), "--workers", "1"]) == 0
    a, b = _reports(interrupted["out"]), _reports(tmp_path)
    assert set(a) == set(b) and len(b) == 3
    for k in a:
        assert _comparable(a[k]) == _comparable(b[k]), k
    summary = json.loads((tmp_path / "campaign.json").read_text())
    assert summary["skill_reuse"]["skills_prepared"] == 1
    assert summary["skill_reuse"]["runs_on_shared_skill"] == 3
    # the nominal world and the grip-force run share one plan; the moved obstacle plans its own
    assert summary["skill_reuse"]["plans_prepared"] == 1
    assert summary["skill_reuse"]["runs_on_shared_plan"] == 2
    reused = {r["run_id"]: r["plan_reused"] for r in summary["runs"]}
    assert reused == {
        "faucet_obstacle-s90-nominal": True,
        "faucet_obstacle-s90-c000": True,
        "faucet_obstacle-s90-c001": False,
    }, reused
    block = summary["scenarios"]["faucet_obstacle"]
    assert block["runs"] == 3 and block["nominal_failure_floor"]["runs"] == 1
    assert set(block["axes"]) == {"grip_force_scale", "obstacle_dy_mm"}
    rows = entity_rows(tmp_path / "campaign.rrd")
    assert {"/summary", "/runs", "/success/grip_force_scale/all/rate"} <= set(rows)
    assert any((tmp_path / "plots").glob("success_vs_*.png"))


def test_shared_skill_gives_the_fresh_runs_report() -> None:
    """A world-only perturbation on the nominal run's prepared skill = a fresh run."""
    sc = load_scenario(FAUCET)
    moved = perturb(sc, {"obstacle_dy_mm": 15.0, "grip_force_scale": 0.8}, "moved")
    run = RunSpec("x", sc.name, FAUCET, sc.seed)
    shared, _ = execute_run(run, moved, prepare(sc), "none")
    fresh, _ = execute_run(run, moved, None, "none")
    assert (shared["demonstrations"].pop("reused"), fresh["demonstrations"].pop("reused")) == (
        True,
        False,
    )
    assert _comparable(shared) == _comparable(fresh)
    assert shared["approach"]["planning_obstacles"][0]["center_m"][1] == pytest.approx(
        sc.obstacles[0].position_m[1] + 0.015
    )
