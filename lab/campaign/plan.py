"""Expand a campaign into its runs: ids, seeds and perturbation values, all from the file.

Everything here is decided on the driver before any run starts and depends only on the
campaign file (its ``seed`` above all), never on the number of workers or the order in which
runs finish. Seeds given as a count are drawn from the campaign seed; a random plan's draws
come from a generator keyed by (campaign seed, scenario name, seed, sample index), so adding a
scenario or a seed never shifts another run's values.
"""

from __future__ import annotations

import itertools
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lab.campaign.errors import CampaignError
from lab.campaign.perturb import AXES
from lab.campaign.spec import Campaign, CampaignSpec
from lab.scenario import Scenario


@dataclass(frozen=True)
class RunSpec:
    """One run of the campaign. ``values`` holds every axis that applies to its scenario."""

    run_id: str
    scenario: str
    scenario_file: Path
    seed: int
    values: dict[str, float] = field(default_factory=dict)
    nominal: bool = False


def campaign_seeds(spec: CampaignSpec) -> list[int]:
    """The scenario seeds: the list as given, or ``seeds`` distinct ones from the campaign seed."""
    if not isinstance(spec.seeds, int):
        return [int(s) for s in spec.seeds]
    words = np.random.SeedSequence(spec.seed).generate_state(spec.seeds * 2 + 8, dtype=np.uint32)
    out: list[int] = []
    for w in words:
        s = int(w) & 0x7FFFFFFF
        if s not in out:
            out.append(s)
        if len(out) == spec.seeds:
            return out
    raise AssertionError("not enough distinct seeds drawn")  # pragma: no cover


def _axes_for(spec: CampaignSpec, sc: Scenario) -> list[str]:
    """The campaign's axes that can act on this scenario (no obstacle axes without obstacles)."""
    return [name for name in spec.perturbations if AXES[name].applies_to(sc)]


def _grid_cells(spec: CampaignSpec, axes: list[str]) -> list[dict[str, float]]:
    nominal = {a: AXES[a].nominal for a in axes}
    if not axes:
        return []
    if spec.plan.sweep == "each":
        cells = []
        for a in axes:
            for v in spec.perturbations[a].grid_values():
                if v != AXES[a].nominal:
                    cells.append({**nominal, a: v})
        return cells
    levels = [spec.perturbations[a].grid_values() for a in axes]
    return [dict(zip(axes, combo, strict=True)) for combo in itertools.product(*levels)]


def _draw(spec: CampaignSpec, axes: list[str], name: str, seed: int, k: int) -> dict[str, float]:
    key = [spec.seed, zlib.crc32(name.encode()), seed, k]
    rng = np.random.default_rng(np.random.SeedSequence(key))
    out: dict[str, float] = {}
    for a in axes:  # in the file's order, one draw per axis
        ax = spec.perturbations[a]
        if ax.values is not None:
            out[a] = float(ax.values[int(rng.integers(len(ax.values)))])
        else:
            lo, hi = ax.range  # type: ignore[misc]
            out[a] = round(float(rng.uniform(lo, hi)), 6)
    return out


def plan_runs(campaign: Campaign) -> list[RunSpec]:
    """Every run in a fixed order (scenario as listed, seed, cell or sample); checks the budget."""
    spec = campaign.spec
    seeds = campaign_seeds(spec)
    runs: list[RunSpec] = []
    for file, sc in campaign.scenarios:
        axes = _axes_for(spec, sc)
        nominal = {a: AXES[a].nominal for a in axes}
        for seed in seeds:
            base = f"{sc.name}-s{seed}"
            cells: list[tuple[str, dict[str, float]]]
            if spec.plan.kind == "grid":
                cells = [(f"c{i:03d}", v) for i, v in enumerate(_grid_cells(spec, axes))]
            else:
                n = (spec.plan.samples or 0) if axes else 0  # no axis acts: the nominal run
                cells = [(f"r{k:03d}", _draw(spec, axes, sc.name, seed, k)) for k in range(n)]
            has_nominal = any(all(v[a] == nominal[a] for a in axes) for _, v in cells)
            if (spec.plan.include_nominal and not has_nominal) or not cells:
                cells.insert(0, ("nominal", dict(nominal)))
            for tag, values in cells:
                is_nom = all(values[a] == nominal[a] for a in axes)
                runs.append(RunSpec(f"{base}-{tag}", sc.name, file, seed, values, is_nom))
    if len(runs) > spec.budget.max_runs:
        raise CampaignError(
            campaign.file,
            "budget.max_runs",
            f"got {spec.budget.max_runs}; the plan has {len(runs)} runs "
            "(raise the budget or shrink the plan)",
        )
    return runs
