"""The run plan: fixed by the campaign file alone (ids, seeds, values), within budget."""

from __future__ import annotations

from lab.campaign.perturb import AXES
from lab.campaign.plan import campaign_seeds, plan_runs
from lab.campaign.spec import load_campaign
from lab.paths import SCENARIO_DIR

FAUCET = str(SCENARIO_DIR / "faucet_obstacle.yaml")
BOLT = str(SCENARIO_DIR / "bolt_m30_nylon.yaml")


def _runs(make, **over: object):
    return plan_runs(load_campaign(make(**over)))


def test_seeds_from_the_campaign_seed_are_fixed_and_distinct(make_campaign) -> None:
    c = load_campaign(make_campaign(seeds=50))
    s = campaign_seeds(c.spec)
    assert len(set(s)) == 50 and s == campaign_seeds(c.spec)
    c2 = load_campaign(make_campaign(seeds=50, seed=6))
    assert campaign_seeds(c2.spec) != s
    c3 = load_campaign(make_campaign(seeds=[1, 2]))
    assert campaign_seeds(c3.spec) == [1, 2]


def test_grid_product_and_obstacle_axes_only_where_there_are_obstacles(make_campaign) -> None:
    runs = _runs(make_campaign)
    faucet = [r for r in runs if r.scenario == "faucet_obstacle"]
    bolt = [r for r in runs if r.scenario == "bolt_m30_nylon"]
    assert len(faucet) == 3 * 3 * 3  # 3 seeds x (3 grip x 3 obstacle); nominal cell inside
    assert len(bolt) == 3 * 3  # the bolt has no obstacle: that axis is dropped
    assert all("obstacle_dy_mm" not in r.values for r in bolt)
    assert sum(r.nominal for r in faucet) == 3 and sum(r.nominal for r in bolt) == 3
    assert len({r.run_id for r in runs}) == len(runs)


def test_sweep_each_varies_one_axis_and_adds_the_nominal(make_campaign) -> None:
    runs = _runs(
        make_campaign, scenarios=[FAUCET], seeds=[1], plan={"kind": "grid", "sweep": "each"}
    )
    assert runs[0].run_id == "faucet_obstacle-s1-nominal"
    assert len(runs) == 1 + 2 + 2
    for r in runs[1:]:
        off = [a for a, v in r.values.items() if v != AXES[a].nominal]
        assert len(off) == 1


def test_random_draws_are_fixed_in_range_and_independent_of_other_scenarios(make_campaign) -> None:
    pert = {"object_yaw_deg": {"range": [-5.0, 5.0]}, "grip_force_scale": {"values": [0.5, 1.5]}}
    plan = {"kind": "random", "samples": 6}
    a = _runs(make_campaign, scenarios=[FAUCET, BOLT], perturbations=pert, plan=plan)
    b = _runs(make_campaign, scenarios=[BOLT], perturbations=pert, plan=plan)
    bolt_a = [r for r in a if r.scenario == "bolt_m30_nylon"]
    assert [(r.run_id, r.values) for r in bolt_a] == [(r.run_id, r.values) for r in b]
    vals = [r.values for r in a if not r.nominal]
    assert all(-5 <= v["object_yaw_deg"] <= 5 and v["grip_force_scale"] in (0.5, 1.5) for v in vals)
    assert len({v["object_yaw_deg"] for v in vals}) == len(vals)
    assert sum(r.nominal for r in a) == 2 * 3  # the failure floor: one per scenario and seed


def test_random_plan_without_an_applicable_axis_is_the_nominal_run(make_campaign) -> None:
    runs = _runs(
        make_campaign,
        scenarios=[BOLT],
        perturbations={"obstacle_dz_mm": {"range": [-5.0, 5.0]}},
        plan={"kind": "random", "samples": 4},
    )
    assert [r.run_id for r in runs] == [f"bolt_m30_nylon-s{r.seed}-nominal" for r in runs]
    assert len(runs) == 3 and all(r.nominal for r in runs)
