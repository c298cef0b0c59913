"""Campaign files: good ones load, bad ones give one line naming file, key, value, expectation
(exit 2 from the CLI, nothing run)."""

from __future__ import annotations

from pathlib import Path

import pytest

from lab import cli
from lab.campaign.command import build_scenarios
from lab.campaign.errors import CampaignError
from lab.campaign.plan import plan_runs
from lab.campaign.spec import load_campaign
from lab.paths import SCENARIO_DIR

FAUCET = str(SCENARIO_DIR / "faucet_obstacle.yaml")
BOLT = str(SCENARIO_DIR / "bolt_m30_nylon.yaml")


def test_good_file_loads(make_campaign) -> None:
    c = load_campaign(make_campaign())
    assert [sc.name for _, sc in c.scenarios] == ["faucet_obstacle", "bolt_m30_nylon"]
    assert c.spec.perturbations["obstacle_dy_mm"].grid_values() == (-10.0, 0.0, 10.0)


def test_shipped_campaigns_load_and_fit_their_budgets() -> None:
    root = Path(__file__).resolve().parents[2] / "campaigns"
    files = sorted(root.glob("*.yaml"))
    assert {f.name for f in files} >= {"nominal.yaml", "perturb.yaml"}
    for f in files:
        c = load_campaign(f)
        runs = plan_runs(c)
        build_scenarios(c, runs)  # every perturbed scenario is valid
        assert len(runs) <= c.spec.budget.max_runs


def test_the_nominal_campaign_runs_every_scenario_that_must_pass() -> None:
    """A scenario added to ``scenarios/`` joins the nominal failure floor, or it is one whose
    ``expect.passed`` is false (a success rate of a skill that must fail means nothing)."""
    from lab.paths import SCENARIO_DIR
    from lab.scenario import load_scenario

    root = Path(__file__).resolve().parents[2] / "campaigns"
    listed = {sc.name for _, sc in load_campaign(root / "nominal.yaml").scenarios}
    shipped = [load_scenario(p) for p in sorted(SCENARIO_DIR.glob("*.yaml"))]
    assert listed == {sc.name for sc in shipped if sc.expect.passed}


CASES = {
    "unknown-key": (dict(sedes=3), "sedes: unknown key"),
    "missing-budget": ("budget", "budget: required key is missing"),
    "unknown-axis": (
        dict(perturbations={"wind_mps": {"values": [1]}}),
        "perturbations.wind_mps: unknown perturbation axis 'wind_mps'",
    ),
    "range-backwards": (
        dict(perturbations={"grip_force_scale": {"range": [1.2, 0.8], "levels": 2}}),
        "perturbations.grip_force_scale: got",
    ),
    "range-and-values": (
        dict(perturbations={"grip_force_scale": {"range": [0.8, 1.2], "values": [1]}}),
        "exactly one of 'range'",
    ),
    "grid-without-levels": (
        dict(perturbations={"grip_force_scale": {"range": [0.8, 1.2]}}),
        "a range needs 'levels'",
    ),
    "random-without-samples": (dict(plan={"kind": "random"}), "needs 'samples'"),
    "bad-plan-kind": (dict(plan={"kind": "sobol"}), "plan.kind: got 'sobol'; expected 'grid' or"),
    "zero-seeds": (dict(seeds=0), "seeds"),
    "bad-name": (dict(name="My Campaign"), "name: got 'My Campaign'"),
    "no-such-scenario": (dict(scenarios=["nope.yaml"]), "scenarios[0]: got 'nope.yaml'"),
    "duplicate-scenario": (dict(scenarios=[BOLT, BOLT]), "named twice"),
    "over-budget": (dict(budget={"max_runs": 10}), "budget.max_runs: got 10; the plan has"),
    "perturbation-out-of-range": (
        dict(scenarios=[FAUCET], perturbations={"grip_force_scale": {"values": [5.0]}}),
        "makes faucet_obstacle invalid: grasp.force_n: got 300.0; expected less than or equal",
    ),
    "perturbation-out-of-reach": (
        dict(scenarios=[BOLT], perturbations={"object_dx_mm": {"values": [-600]}}),
        "makes bolt_m30_nylon invalid: object.pose: pose outside the robot's reach",
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_campaign_files(
    tmp_path: Path, make_campaign, case: str, capsys: pytest.CaptureFixture[str]
) -> None:
    over, expected = CASES[case]
    f = make_campaign(drop=(over,)) if isinstance(over, str) else make_campaign(**over)
    code = cli.main(["campaign", str(f), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1, err
    assert err[0].startswith(f"error: {f}: ")
    assert expected in err[0]
    assert not (tmp_path / "out" / "runs").exists()


def test_malformed_yaml(make_campaign) -> None:
    f = make_campaign(text="name: [unclosed\n")
    with pytest.raises(CampaignError, match="malformed YAML: line 2"):
        load_campaign(f)


def test_top_level_must_be_a_mapping(make_campaign) -> None:
    with pytest.raises(CampaignError, match="expected a mapping"):
        load_campaign(make_campaign(text="- a\n- b\n"))


def test_workers_zero(make_campaign, capsys: pytest.CaptureFixture[str]) -> None:
    f = make_campaign()
    assert cli.main(["campaign", str(f), "--workers", "0"]) == 2
    assert "--workers 0: expected at least 1" in capsys.readouterr().err
