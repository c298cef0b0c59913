"""The summary from synthetic results (no Ray, no physics): counts, intervals, the nominal
floor, bins of a one-axis-at-a-time grid and of a random plan, causes; the run store."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lab.campaign.engine import CampaignRun, RunResult
from lab.campaign.plan import plan_runs
from lab.campaign.spec import load_campaign
from lab.campaign.stats import wilson
from lab.campaign.store import RunStore
from lab.campaign.summary import build_summary
from lab.paths import SCENARIO_DIR

FAUCET = str(SCENARIO_DIR / "faucet_obstacle.yaml")


def _report(run, passed: bool, failures: list[str]) -> dict:
    return {
        "schema": "screwlab.report/1",
        "seed": run.seed,
        "passed": passed,
        "failures": failures,
        "recording": None,
        "timings_s": {"total": 1.0},
    }


def _fake(runs, fail):
    out = []
    for r in runs:
        f = fail(r)
        out.append(RunResult(r, _report(r, not f, f), "shared", "k"))
    return CampaignRun(out, wall_s=10.0, workers=2, skills_prepared=3)


def test_sweep_each_bins_and_floor(make_campaign) -> None:
    c = load_campaign(
        make_campaign(scenarios=[FAUCET], seeds=4, plan={"kind": "grid", "sweep": "each"})
    )
    runs = plan_runs(c)

    def fail(r):  # low grip slips; one nominal seed fails on the turned angle
        if r.values["grip_force_scale"] == 0.8:
            return ["slip 3.00 deg > 2.0 deg allowed"]
        if r.nominal and r.seed == runs[0].seed:
            return ["turned 80.00 deg, target 90.00 deg (off by -10 deg > ±3.0 deg allowed)"]
        return []

    s = build_summary(c, runs, _fake(runs, fail))
    b = s["scenarios"]["faucet_obstacle"]
    assert b["runs"] == len(runs) == 4 * (1 + 2 + 2)
    floor = b["nominal_failure_floor"]
    assert (floor["failures"], floor["runs"]) == (1, 4)
    assert floor["ci95"] == pytest.approx(list(wilson(1, 4)))
    grip = {x["bin"]: (x["passes"], x["runs"]) for x in b["axes"]["grip_force_scale"]}
    assert grip == {"0.8": (0, 4), "1": (3, 4), "1.2": (4, 4)}  # "1": the nominal runs only
    obst = {x["bin"]: (x["passes"], x["runs"]) for x in b["axes"]["obstacle_dy_mm"]}
    assert obst == {"-10": (4, 4), "0": (3, 4), "10": (4, 4)}
    assert b["causes"] == {"slip": 4, "turned angle": 1}
    assert s["scenarios"]["all"]["passes"] == b["passes"]
    json.dumps(s)  # plain JSON


def test_random_plan_bins_cover_the_range(make_campaign) -> None:
    c = load_campaign(
        make_campaign(
            scenarios=[FAUCET],
            seeds=2,
            plan={"kind": "random", "samples": 20},
            perturbations={"object_yaw_deg": {"range": [-10.0, 10.0], "bins": 4}},
        )
    )
    runs = plan_runs(c)
    s = build_summary(c, runs, _fake(runs, lambda r: []))
    bins = s["scenarios"]["faucet_obstacle"]["axes"]["object_yaw_deg"]
    assert sum(x["runs"] for x in bins) == len(runs)  # nominal 0 falls in a bin too
    assert [x["low"] for x in bins] == [-10.0, -5.0, 0.0, 5.0]


def test_store_writes_atomically_and_resume_checks_the_run(tmp_path: Path, make_campaign) -> None:
    c = load_campaign(make_campaign(scenarios=[FAUCET], seeds=1))
    a, b = plan_runs(c)[:2]
    store = RunStore(tmp_path)
    store.write(a, _report(a, True, []), b"rrd bytes")
    assert store.load_complete(a)["run_id"] == a.run_id
    assert store.rrd_path(a.run_id).read_bytes() == b"rrd bytes"
    assert not [p for p in store.dir.iterdir() if p.name.endswith(".tmp")]
    assert store.load_complete(b) is None
    store.json_path(b.run_id).write_text('{"schema": "screwlab.report/1", "passed": tr')
    assert store.load_complete(b) is None  # truncated: run again
    store.json_path(b.run_id).write_text(store.json_path(a.run_id).read_text())
    assert store.load_complete(b) is None  # another run's report under this name


def test_an_undemonstrable_run_is_a_failure_with_its_cause_not_a_crash(make_campaign) -> None:
    c = load_campaign(make_campaign(scenarios=[FAUCET], seeds=1))
    runs = plan_runs(c)[:2]
    res = [
        RunResult(runs[0], _report(runs[0], True, []), "own", "k"),
        RunResult(runs[1], None, "own", "k", "twist demonstration: ...", infeasible=True),
    ]
    s = build_summary(c, runs, CampaignRun(res, 1.0, 1, 0))
    assert s["runs_crashed"] == 0 and s["runs_infeasible"] == 1
    assert s["scenarios"]["all"]["causes"] == {"demonstration infeasible": 1}
    assert s["scenarios"]["all"]["passes"] == 1 and s["scenarios"]["all"]["runs"] == 2
