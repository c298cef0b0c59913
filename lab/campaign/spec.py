"""Campaign file schema and loader.

A campaign file is validated once, like a scenario file: any problem raises
:class:`CampaignError` naming the file, the key path, the bad value and what was expected.
Scenario paths are relative to the campaign file's folder; every scenario is loaded (and so
validated) here too.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from lab.campaign.errors import CampaignError
from lab.campaign.perturb import AXES
from lab.scenario import Scenario, ScenarioError, load_scenario

AxisName = Literal[tuple(AXES)]  # type: ignore[valid-type]
RECORD_CHOICES = ("failures", "all", "none")


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class AxisSpec(_Model):
    """One axis: a ``range`` [low, high] (with ``levels`` for a grid) or a list of ``values``.

    ``bins`` splits a range into equal bins for the summary of a random plan; a list's values
    are its own bins, and so are a grid's levels.
    """

    range: tuple[float, float] | None = None
    values: Annotated[tuple[float, ...], Field(min_length=1)] | None = None
    levels: Annotated[int, Field(ge=2, le=101)] | None = None
    bins: Annotated[int, Field(ge=1, le=50)] = 4

    @model_validator(mode="after")
    def _one_kind(self) -> AxisSpec:
        if (self.range is None) == (self.values is None):
            raise ValueError("give exactly one of 'range' [low, high] or 'values' [...]")
        if self.range is not None and not self.range[0] < self.range[1]:
            raise ValueError(f"range [{self.range[0]}, {self.range[1]}] must have low < high")
        if self.values is not None and self.levels is not None:
            raise ValueError("'levels' goes with 'range', not with 'values'")
        if self.values is not None and len(set(self.values)) != len(self.values):
            raise ValueError("values must be distinct")
        return self

    def grid_values(self) -> tuple[float, ...]:
        """The grid's levels: the list, or ``levels`` evenly spaced points over the range."""
        if self.values is not None:
            return tuple(float(v) for v in self.values)
        assert self.range is not None and self.levels is not None
        lo, hi = self.range
        n = self.levels
        return tuple(round(lo + (hi - lo) * i / (n - 1), 12) for i in range(n))


class Plan(_Model):
    """``grid``: every cell (product of the axes' levels, or ``sweep: each`` one axis at a time,
    the others nominal) with every seed. ``random``: ``samples`` draws per scenario and seed,
    each axis uniform over its range (or one of its values). ``include_nominal`` adds the
    unperturbed run of every scenario and seed (the failure floor) when the plan has none."""

    kind: Literal["grid", "random"] = "grid"
    sweep: Literal["product", "each"] = "product"
    samples: Annotated[int, Field(ge=1, le=100000)] | None = None
    include_nominal: bool = True

    @model_validator(mode="after")
    def _samples(self) -> Plan:
        if self.kind == "random" and self.samples is None:
            raise ValueError("a random plan needs 'samples' (draws per scenario and seed)")
        if self.kind == "grid" and self.samples is not None:
            raise ValueError("'samples' is for a random plan; a grid runs every cell per seed")
        return self


class Budget(_Model):
    """``max_runs``: a plan with more runs is refused; ``max_wall_s``: no run starts after."""

    max_runs: Annotated[int, Field(ge=1)]
    max_wall_s: Annotated[float, Field(gt=0)] | None = None


class CampaignSpec(_Model):
    """One validated campaign file (``scenarios`` as written; see :class:`Campaign`)."""

    name: Annotated[str, Field(pattern=r"^[a-z0-9_]+$")]
    description: str = ""
    seed: Annotated[int, Field(ge=0)]
    scenarios: Annotated[tuple[str, ...], Field(min_length=1)]
    seeds: (
        Annotated[int, Field(ge=1, le=100000)]
        | Annotated[tuple[Annotated[int, Field(ge=0)], ...], Field(min_length=1)]
    )
    perturbations: dict[AxisName, AxisSpec] = Field(default_factory=dict)
    plan: Plan = Plan()
    budget: Budget
    record: Literal["failures", "all", "none"] = "failures"

    @model_validator(mode="after")
    def _grid_levels(self) -> CampaignSpec:
        if self.plan.kind == "grid":
            for name, ax in self.perturbations.items():
                if ax.range is not None and ax.levels is None:
                    raise ValueError(f"grid axis {name}: a range needs 'levels' (points)")
        if not isinstance(self.seeds, int) and len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds must be distinct, got {list(self.seeds)}")
        return self


class Campaign:
    """A campaign file with its scenarios loaded: what the planner needs."""

    def __init__(self, file: Path, spec: CampaignSpec, scenarios: list[tuple[Path, Scenario]]):
        self.file = file
        self.spec = spec
        self.scenarios = scenarios


def _format_loc(loc: tuple[Any, ...]) -> str:
    out = ""
    for item in loc:
        if isinstance(item, int):
            out += f"[{item}]"
        elif item in ("[key]",) or str(item).startswith(("function-", "int", "tuple")):
            continue  # pydantic's union / key markers, not keys the user wrote
        else:
            out += ("." if out else "") + str(item)
    return out


def _lookup(data: Any, loc: tuple[Any, ...]) -> tuple[bool, Any]:
    cur = data
    for item in loc:
        if (isinstance(cur, dict) and item in cur) or (
            isinstance(cur, list) and isinstance(item, int) and item < len(cur)
        ):
            cur = cur[item]
        elif item == "[key]":
            return True, loc[-2] if len(loc) >= 2 else None
        else:
            continue
    return True, cur


def _error(file: Path, data: Any, exc: ValidationError) -> CampaignError:
    err = exc.errors(include_url=False)[0]
    loc = tuple(err["loc"])
    path = _format_loc(loc)
    kind = err["type"]
    if kind == "missing":
        return CampaignError(file, path, "required key is missing")
    if kind == "extra_forbidden":
        return CampaignError(file, path, "unknown key (a typo?)")
    if "[key]" in loc and kind == "literal_error":
        bad = loc[loc.index("[key]") - 1]
        return CampaignError(
            file,
            path,
            f"unknown perturbation axis {bad!r}; expected one of {', '.join(AXES)}",
        )
    found, value = _lookup(data, loc)
    shown = repr(value) if found else repr(err.get("input"))
    msg = err["msg"].removeprefix("Value error, ")
    if msg.startswith("Input should be "):
        return CampaignError(
            file, path, f"got {shown}; expected {msg.removeprefix('Input should be ')}"
        )
    return CampaignError(file, path, f"got {shown}; {msg[0].lower() + msg[1:]}")


def parse_campaign(data: Any, file: str | Path = "<campaign>") -> CampaignSpec:
    """Validate already-parsed YAML data; raises :class:`CampaignError`."""
    file = Path(file)
    if not isinstance(data, dict):
        raise CampaignError(
            file, "", f"expected a mapping at the top level, got {type(data).__name__}"
        )
    try:
        return CampaignSpec.model_validate(data)
    except ValidationError as exc:
        raise _error(file, data, exc) from exc


def load_campaign(path: str | Path) -> Campaign:
    """Read and validate a campaign file and every scenario it names."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise CampaignError(path, "", f"cannot read file ({exc.strerror})") from exc
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise CampaignError(path, "", f"malformed YAML: {where}{problem}") from exc
    spec = parse_campaign(data, path)
    scenarios: list[tuple[Path, Scenario]] = []
    for i, rel in enumerate(spec.scenarios):
        f = Path(rel) if Path(rel).is_absolute() else path.parent / rel
        if not f.is_file():
            raise CampaignError(
                path, f"scenarios[{i}]", f"got {rel!r}; expected a scenario file (no such file {f})"
            )
        try:
            scenarios.append((f, load_scenario(f)))
        except ScenarioError as exc:
            raise CampaignError(path, f"scenarios[{i}]", f"invalid scenario: {exc}") from exc
    names = [sc.name for _, sc in scenarios]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise CampaignError(path, "scenarios", f"scenario {', '.join(dup)} named twice")
    return Campaign(path, spec, scenarios)
