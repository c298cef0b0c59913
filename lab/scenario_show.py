"""``lab show``: a scenario fully resolved, as YAML, with the source of every value.

A scenario file states only what differs from the defaults, so what a run will use is not in the
file. This prints all of it: every leaf carries a trailing comment, ``# file`` when the file
states it, ``# default`` when the schema (or, for a pitch, the catalogue) supplies it, and
``# --seed`` for a seed given on the command line. The output is itself a valid scenario file
that resolves to the same scenario.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from lab.scenario import parse_scenario, read_scenario_data

#: Source comments start at this column when the line is shorter.
COMMENT_COLUMN = 48


def _flow(value: Any) -> str:
    """One value in YAML flow style on one line (``[a, b]``, ``0.06``, ``'text: x'``)."""
    text = yaml.safe_dump(
        value, default_flow_style=True, width=10**9, allow_unicode=True, sort_keys=False
    )
    return text.removesuffix("\n").removesuffix("\n...").strip()


def _stated(raw: Any, path: tuple[Any, ...]) -> bool:
    cur = raw
    for key in path:
        if (isinstance(cur, dict) and key in cur) or (
            isinstance(cur, list) and isinstance(key, int) and key < len(cur)
        ):
            cur = cur[key]
        else:
            return False
    return True


def _source(raw: Any, path: tuple[Any, ...], seed: int | None) -> str:
    if path == ("seed",) and seed is not None:
        return "--seed"
    if _stated(raw, path):
        return "file"
    if path == ("thread", "pitch_mm"):
        return "default (catalogue)"
    return "default"


def _leaf(line: str, source: str) -> str:
    return f"{line.ljust(COMMENT_COLUMN - 1)} # {source}"


def _emit(
    value: dict[str, Any], raw: Any, path: tuple[Any, ...], indent: int, seed: int | None
) -> list[str]:
    pad = " " * indent
    lines: list[str] = []
    for key, v in value.items():
        here = (*path, key)
        if isinstance(v, dict) and v:
            lines.append(f"{pad}{key}:")
            lines += _emit(v, raw, here, indent + 2, seed)
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            lines.append(f"{pad}{key}:")
            for i, item in enumerate(v):
                block = _emit(item, raw, (*here, i), indent + 2, seed)
                block[0] = f"{pad}- {block[0][indent + 2 :]}"
                lines += block
        else:
            lines.append(_leaf(f"{pad}{key}: {_flow(v)}", _source(raw, here, seed)))
    return lines


def resolved_yaml(file: str | Path, seed: int | None = None) -> str:
    """The resolved scenario of ``file`` as commented YAML; raises ``ScenarioError``."""
    raw = read_scenario_data(file, seed)
    scenario = parse_scenario(raw, file)
    resolved = scenario.model_dump(mode="json")
    head = [
        f"# {Path(file).name} resolved: '# file' is stated in the file, '# default' comes from "
        "the schema",
    ]
    return "\n".join(head + _emit(resolved, raw, (), 0, seed)) + "\n"
