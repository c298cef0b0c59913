"""Seeded fuzz test of the scenario loader: hostile mutants of the shipped files.

Each mutant must either load into a scenario whose values are all finite (its resolved form
serialises as strict JSON) or be refused with a :class:`ScenarioError` whose message is one line
of at most 300 characters (file name aside), within a time budget, printing no warning. Anything
else (another exception, a hang, a NumPy warning, a giant or multi-line message) is a failure;
the test lists the first few with the mutation that caused them.
"""

from __future__ import annotations

import codecs
import json
import random
import signal
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from lab.paths import SCENARIO_DIR
from lab.scenario import ScenarioError, load_scenario

SEED = 20261216
CASES = 300
#: CPU budget of one load (s); the loader's own target is well under a second. CPU time, not wall
#: time: a loaded 2-core machine (parallel test workers) stretches wall time, not the work done.
BUDGET_S = 1.0
#: A case that runs past this wall time is interrupted (SIGALRM) and counted as a hang.
HARD_STOP_S = 10
MESSAGE_MAX = 300

SHIPPED = sorted(SCENARIO_DIR.glob("*.yaml"))

HOSTILE_VALUES: list[Any] = [
    True,
    False,
    None,
    "abc",
    "",
    float("nan"),
    float("inf"),
    float("-inf"),
    1e308,
    -1e308,
    1e-308,
    1e-6,
    0,
    -1,
    10**30,
    -(10**30),
    1000,
    [],
    {},
    [1.0, 2.0],
    [float("nan"), 12.0],
    [1e308, 1e308],
    [0.0, 0.0, float("inf")],
    "x" * 5000,
    "é" * 300,
    [[[[[[1]]]]]],
    {"a": {"b": {"c": 1}}},
]


def _leaves(data: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key path in a parsed document (mappings, lists and their elements)."""
    out = [path] if path else []
    if isinstance(data, dict):
        for k, v in data.items():
            out += _leaves(v, (*path, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += _leaves(v, (*path, i))
    return out


def _get_parent(data: Any, path: tuple[Any, ...]) -> Any:
    for k in path[:-1]:
        data = data[k]
    return data


def _bases() -> list[dict[str, Any]]:
    """The shipped files as written and fully resolved (so defaulted keys get mutated too)."""
    out = []
    for f in SHIPPED:
        raw = yaml.safe_load(f.read_text())
        out.append(raw)
        resolved = load_scenario(f).model_dump(mode="json")
        if resolved.get("thread") is None:
            resolved.pop("thread", None)
        out.append(resolved)
    return out


#: libyaml's dumper when installed: the mutants are many, and the pure-Python one is slow.
_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def _dump(data: Any) -> str:
    return yaml.dump(data, Dumper=_DUMPER, sort_keys=False, allow_unicode=True)


# -- mutation operators: each returns (description, file bytes) ----------------------------------


def _replace_value(rnd: random.Random, data: dict[str, Any]) -> tuple[str, bytes]:
    path = rnd.choice(_leaves(data))
    value = rnd.choice(HOSTILE_VALUES)
    _get_parent(data, path)[path[-1]] = value
    return f"{'.'.join(map(str, path))} = {repr(value)[:40]}", _dump(data).encode()


def _delete_key(rnd: random.Random, data: dict[str, Any]) -> tuple[str, bytes]:
    path = rnd.choice([p for p in _leaves(data) if isinstance(p[-1], str)])
    del _get_parent(data, path)[path[-1]]
    return f"delete {'.'.join(map(str, path))}", _dump(data).encode()


def _scale_number(rnd: random.Random, data: dict[str, Any]) -> tuple[str, bytes]:
    path = rnd.choice(_numeric_paths(data))
    factor = rnd.choice([1e6, 1e30, 1e300, 1e-6, 1e-300, -1.0, -1e6])
    parent = _get_parent(data, path)
    parent[path[-1]] = parent[path[-1]] * factor
    return f"{'.'.join(map(str, path))} *= {factor}", _dump(data).encode()


def _numeric_paths(data: dict[str, Any]) -> list[tuple[Any, ...]]:
    return [
        p
        for p in _leaves(data)
        if isinstance(_get_parent(data, p)[p[-1]], int | float)
        and not isinstance(_get_parent(data, p)[p[-1]], bool)
    ]


def _non_finite(rnd: random.Random, data: dict[str, Any]) -> tuple[str, bytes]:
    path = rnd.choice(_numeric_paths(data))
    value = rnd.choice([float("nan"), float("inf"), float("-inf")])
    _get_parent(data, path)[path[-1]] = value
    return f"{'.'.join(map(str, path))} = {value}", _dump(data).encode()


def _bool_for_number(rnd: random.Random, data: dict[str, Any]) -> tuple[str, bytes]:
    path = rnd.choice(_numeric_paths(data))
    value = rnd.choice([True, False])
    _get_parent(data, path)[path[-1]] = value
    return f"{'.'.join(map(str, path))} = {value}", _dump(data).encode()


def _long_number(rnd: random.Random, data: dict[str, Any]) -> tuple[str, bytes]:
    """A number of thousands of digits (Python refuses to convert more than 4300)."""
    path = rnd.choice(_numeric_paths(data))
    _get_parent(data, path)[path[-1]] = "PLACEHOLDER"
    digits = "9" * rnd.choice([400, 5000, 20000]) + rnd.choice(["", ".5"])
    text = _dump(data).replace("PLACEHOLDER", digits, 1)
    return f"{'.'.join(map(str, path))} = {len(digits)} digits", text.encode()


def _duplicate_line(rnd: random.Random, data: dict[str, Any]) -> tuple[str, bytes]:
    lines = _dump(data).splitlines()
    keyed = [i for i, ln in enumerate(lines) if ":" in ln and not ln.lstrip().startswith("-")]
    i = rnd.choice(keyed)
    lines.insert(i + 1, lines[i])
    return f"duplicate line {lines[i].strip()[:40]!r}", ("\n".join(lines) + "\n").encode()


def _bad_bytes(rnd: random.Random, data: dict[str, Any]) -> tuple[str, bytes]:
    text = _dump(data)
    kind = rnd.choice(["ff", "latin1", "utf16", "nul", "truncate"])
    if kind == "ff":
        raw = text.encode()
        at = rnd.randrange(len(raw))
        return "stray 0xFF byte", raw[:at] + b"\xff" + raw[at:]
    if kind == "latin1":
        data["description"] = "Schraube aus Stahl, Größe M24, à droite"
        return "Latin-1 file", _dump(data).encode("latin-1")
    if kind == "utf16":
        return "UTF-16 file", codecs.BOM_UTF16_LE + text.encode("utf-16-le")
    if kind == "nul":
        raw = text.encode()
        at = rnd.randrange(len(raw))
        return "NUL byte", raw[:at] + b"\x00" + raw[at:]
    raw = text.encode()
    return "truncated file", raw[: rnd.randrange(1, len(raw))]


def _alias_bomb(rnd: random.Random, data: dict[str, Any]) -> tuple[str, bytes]:
    levels = rnd.randint(4, 7)
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, levels):
        refs = ", ".join([f"*a{i - 1}"] * 9)
        lines.append(f"a{i}: &a{i} [{refs}]")
    key = rnd.choice(["description", "name", "seed"])
    body = {k: v for k, v in data.items() if k != key}
    bomb = "\n".join(f"x_{ln}" for ln in lines)
    text = f"{bomb}\n{key}: *a{levels - 1}\n{_dump(body)}"
    return f"alias bomb of {levels} levels in {key}", text.encode()


def _deep_nesting(rnd: random.Random, data: dict[str, Any]) -> tuple[str, bytes]:
    depth = rnd.choice([50, 500, 5000])
    key = rnd.choice(["description", "obstacles", "task"])
    body = {k: v for k, v in data.items() if k != key}
    if rnd.random() < 0.5:
        nested = "[" * depth + "1" + "]" * depth
    else:
        nested = "{a: " * depth + "1" + "}" * depth
    return f"{key} nested {depth} deep", f"{key}: {nested}\n{_dump(body)}".encode()


def _long_string(rnd: random.Random, data: dict[str, Any]) -> tuple[str, bytes]:
    key = rnd.choice(["name", "description", "unknown_key_" + "k" * 200])
    n = rnd.choice([65, 300, 100_000])
    data[key] = "a" * n
    return f"{key[:20]} = {n} chars", _dump(data).encode()


def _swap_type(rnd: random.Random, data: dict[str, Any]) -> tuple[str, bytes]:
    path = rnd.choice(_leaves(data))
    parent = _get_parent(data, path)
    old = parent[path[-1]]
    if isinstance(old, dict):
        new: Any = list(old.values())
    elif isinstance(old, list):
        new = {str(i): v for i, v in enumerate(old)}
    elif isinstance(old, bool):
        new = int(old)
    elif isinstance(old, int | float):
        new = rnd.choice([str(old), bool(old), [old], {"v": old}])
    else:
        new = rnd.choice([[old], {"v": old}, 1])
    parent[path[-1]] = new
    return f"{'.'.join(map(str, path))}: {type(old).__name__} -> {type(new).__name__}", _dump(
        data
    ).encode()


#: (operator, whether every mutant it makes must be refused)
MUTATIONS: list[tuple[Callable[[random.Random, dict[str, Any]], tuple[str, bytes]], bool]] = [
    (_replace_value, False),
    (_replace_value, False),
    (_replace_value, False),
    (_delete_key, False),
    (_scale_number, False),
    (_scale_number, False),
    (_non_finite, True),
    (_non_finite, True),
    (_bool_for_number, True),
    (_long_number, False),
    (_duplicate_line, True),
    (_bad_bytes, False),
    (_alias_bomb, True),
    (_deep_nesting, True),
    (_long_string, False),
    (_swap_type, False),
]


class _Hang(Exception):
    pass


def _on_alarm(signum: int, frame: Any) -> None:
    raise _Hang


def _problem(path: Path, must_refuse: bool = False) -> str | None:
    """None when the loader behaved; else what went wrong."""
    t0 = time.process_time()
    old = signal.signal(signal.SIGALRM, _on_alarm)
    signal.alarm(HARD_STOP_S)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            sc = load_scenario(path)
            json.dumps(sc.model_dump(), allow_nan=False)  # NaN or inf: ValueError
            for T in (sc.T_base_start(), sc.T_base_grasp(), sc.T_base_pregrasp()):
                if not all(map(lambda x: x == x and abs(x) < 1e6, T.ravel().tolist())):
                    return "loaded with a non-finite pose"
            if must_refuse:
                return "loaded, but this mutant must be refused"
    except ScenarioError as exc:
        msg = str(exc)
        if "\n" in msg:
            return f"multi-line message: {msg[:120]!r}"
        shown = msg.removeprefix(str(path))
        if len(shown) > MESSAGE_MAX:
            return f"message of {len(shown)} chars: {shown[:120]!r}"
    except _Hang:
        return f"no answer within {HARD_STOP_S} s"
    except BaseException as exc:
        return f"{type(exc).__name__}: {str(exc)[:120]}"
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    took = time.process_time() - t0
    if took > BUDGET_S:
        return f"took {took:.2f} s"
    return None


def test_hostile_mutants_load_or_are_refused_on_one_short_line(tmp_path: Path) -> None:
    rnd = random.Random(SEED)
    bases = _bases()
    failures: list[str] = []
    t0 = time.process_time()
    for i in range(CASES):
        data = json.loads(json.dumps(rnd.choice(bases)))  # a deep copy
        mutate, must_refuse = rnd.choice(MUTATIONS)
        what, raw = mutate(rnd, data)
        path = tmp_path / f"m{i:03d}.yaml"
        path.write_bytes(raw)
        problem = _problem(path, must_refuse)
        if problem:
            failures.append(f"case {i} ({what}): {problem}")
    total = time.process_time() - t0
    assert not failures, f"{len(failures)} of {CASES} mutants misbehaved:\n" + "\n".join(
        failures[:15]
    )
    assert total < 20.0, f"the fuzz run took {total:.1f} s of CPU"


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_unmutated_files_pass_the_same_checks(path: Path) -> None:
    """The oracle itself: the shipped files must pass it, or every mutant verdict is noise."""
    assert _problem(path) is None
