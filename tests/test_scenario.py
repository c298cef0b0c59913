"""The scenario loader: the shipped files load; bad input names file, key, value, expectation."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from lab.paths import SCENARIO_DIR
from lab.scenario import ScenarioError, load_scenario, parse_scenario, read_scenario_data

SCENARIOS = sorted(SCENARIO_DIR.glob("*.yaml"))
#: The teaching case fully resolved, so that every key exists to be edited.
BASE = load_scenario(SCENARIO_DIR / "bolt_m30_nylon.yaml").model_dump(mode="json")


def test_the_shipped_scenarios_exist() -> None:
    names = {p.stem for p in SCENARIOS}
    assert {
        "bolt_m20_nylon",
        "bolt_m20_steel",
        "bolt_m24_nylon",
        "bolt_m24_steel",
        "bolt_m30_nylon",
        "bottle_cap",
        "faucet_obstacle",
        "bolt_m24_weak_grip",  # the one that must fail
    } <= names


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_scenario_loads_and_is_named_after_its_file(path: Path) -> None:
    sc = load_scenario(path)
    assert sc.name == path.stem
    # The pre-grasp sits above the grasp along the object's axis.
    d = sc.T_base_pregrasp()[:3, 3] - sc.T_base_grasp()[:3, 3]
    assert np.allclose(d, sc.T_base_object()[:3, 2] * sc.task.pregrasp_height_m)


def test_teaching_case_matches_the_paper() -> None:
    sc = load_scenario(SCENARIO_DIR / "bolt_m30_nylon.yaml")
    assert sc.task.turn_deg == 300
    assert sc.expected_advance_m == pytest.approx(-0.0035 * 300 / 360)
    assert sc.learner.potentials.volume_dynamic.eta == 0.5  # Table 2
    assert sc.demonstrator.twist_count == 10


def test_seed_override() -> None:
    assert load_scenario(SCENARIO_DIR / "bolt_m30_nylon.yaml", seed=7).seed == 7


def _set(data: dict, path: str, value: object) -> dict:
    out = copy.deepcopy(data)
    keys = path.split(".")
    cur = out
    for k in keys[:-1]:
        cur = cur[int(k)] if isinstance(cur, list) else cur[k]
    if value is _DELETE:
        del cur[keys[-1]]
    else:
        cur[keys[-1]] = value
    return out


_DELETE = object()
OBSTACLE = {
    "name": "box",
    "shape": "ellipsoid",
    "position_m": [-0.5, 0.2, 0.4],
    "semi_axes_m": [0.05, 0.05, 0.05],
}

# (id, edit, expected key path in the message, expected words in the message)
BAD = [
    ("missing-key", lambda d: _set(d, "seed", _DELETE), "seed", "required key is missing"),
    ("unknown-key", lambda d: {**d, "tread": d["thread"]}, "tread", "unknown key"),
    ("nested-typo", lambda d: _set(d, "grasp.forse_n", 50), "grasp.forse_n", "unknown key"),
    ("wrong-type", lambda d: _set(d, "seed", "abc"), "seed", "'abc'"),
    ("pitch-zero", lambda d: _set(d, "thread.pitch_mm", 0), "thread.pitch_mm", "got 0; expected"),
    ("pitch-negative", lambda d: _set(d, "thread.pitch_mm", -3.5), "thread.pitch_mm", "-3.5"),
    ("turn-zero", lambda d: _set(d, "task.turn_deg", 0), "task.turn_deg", "greater than 0"),
    (
        "semi-axis-zero",
        lambda d: {**d, "obstacles": [{**OBSTACLE, "semi_axes_m": [0.05, 0.0, 0.05]}]},
        "obstacles[0].semi_axes_m[1]",
        "got 0.0; expected greater than or equal to 0.005",
    ),
    ("grip-too-weak", lambda d: _set(d, "grasp.force_n", 10), "grasp.force_n", "20"),
    ("grip-too-strong", lambda d: _set(d, "grasp.force_n", 300), "grasp.force_n", "235"),
    (
        "out-of-reach",
        lambda d: _set(d, "object.pose.position_m", [-1.2, 0.1, 0.3]),
        "object.pose",
        "outside the robot's reach",
    ),
    (
        "start-out-of-reach",
        lambda d: _set(d, "task.start.position_m", [0.0, 1.5, 0.5]),
        "task.start.position_m",
        "outside the robot's reach",
    ),
    ("unknown-kind", lambda d: _set(d, "object.kind", "screw"), "object.kind", "'screw'"),
    ("unknown-size", lambda d: _set(d, "object.size", "M36"), "object.size", "'M36'"),
    ("bad-material", lambda d: _set(d, "object.material", "wood"), "object.material", "'wood'"),
    (
        "bolt-without-thread",
        lambda d: _set(d, "thread", _DELETE),
        "thread",
        "expected a 'thread' block",
    ),
    (
        "obstacle-unknown-shape",
        lambda d: {**d, "obstacles": [{**OBSTACLE, "shape": "torus"}]},
        "obstacles[0].shape",
        "'torus'",
    ),
    (
        "range-reversed",
        lambda d: _set(d, "demonstrator.twist_duration_s", [9.3, 7.5]),
        "demonstrator.twist_duration_s",
        "low <= high",
    ),
    ("bad-direction", lambda d: _set(d, "task.direction", "left"), "task.direction", "'left'"),
]


@pytest.mark.parametrize(("edit", "key", "words"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_input_names_file_key_and_expectation(tmp_path: Path, edit, key: str, words: str):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(edit(BASE)))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: {key}" if key else str(path)), msg
    assert words in msg, msg
    assert "\n" not in msg


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("name: x\n  seed: [1, 2\n", "got malformed YAML at line"),
        ("- just\n- a list\n", "expected a mapping at the top level"),
        ("", "expected a mapping at the top level"),
    ],
    ids=["malformed", "list", "empty"],
)
def test_unparsable_files(tmp_path: Path, text: str, words: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=words):
        load_scenario(path)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="cannot read file"):
        load_scenario(tmp_path / "nope.yaml")


def test_faucet_cannot_be_told_to_pass_its_stop(tmp_path: Path) -> None:
    data = yaml.safe_load((SCENARIO_DIR / "faucet_obstacle.yaml").read_text())
    data["task"]["turn_deg"] = 120
    path = tmp_path / "f.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError, match="passes the end stop"):
        load_scenario(path)


# -- scenario files say only what differs ---------------------------------------------------------


def _key_paths(data: object, path: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    """Every mapping key of a document (lists are values: their elements are not keys)."""
    out: list[tuple[str, ...]] = []
    if isinstance(data, dict):
        for k, v in data.items():
            out += [(*path, k), *_key_paths(v, (*path, k))]
    return out


def _restated_defaults(raw: dict, file: Path) -> list[str]:
    """Keys whose removal leaves the resolved scenario as it is: they restate a default."""
    full = parse_scenario(raw, file).model_dump()
    restated = []
    for keys in _key_paths(raw):
        trimmed = copy.deepcopy(raw)
        cur = trimmed
        for k in keys[:-1]:
            cur = cur[k]
        del cur[keys[-1]]
        try:
            if parse_scenario(trimmed, file).model_dump() == full:
                restated.append(".".join(keys))
        except ScenarioError:
            pass  # a required key, or one whose default would not fit this scenario
    return restated


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_shipped_scenario_states_no_default(path: Path) -> None:
    assert _restated_defaults(read_scenario_data(path), path) == []


def test_a_restated_default_is_found() -> None:
    """The check above can fail: restating the default grip force and the coarse pitch is seen."""
    path = SCENARIO_DIR / "bolt_m30_nylon.yaml"
    raw = read_scenario_data(path)
    raw["grasp"] = {"force_n": 100.0}
    raw["thread"] = {**raw["thread"], "pitch_mm": 3.5}
    assert set(_restated_defaults(raw, path)) == {"grasp", "grasp.force_n", "thread.pitch_mm"}


# -- pitch from the catalogue -------------------------------------------------------------------


@pytest.mark.parametrize(("size", "coarse"), [("M20", 2.5), ("M24", 3.0), ("M30", 3.5)])
def test_bolt_pitch_defaults_to_the_iso_coarse_pitch(size: str, coarse: float) -> None:
    data = _set(_set(BASE, "object.size", size), "thread.pitch_mm", _DELETE)
    assert parse_scenario(data).thread.pitch_mm == coarse


def test_cap_pitch_defaults_to_the_catalogue() -> None:
    data = read_scenario_data(SCENARIO_DIR / "bottle_cap.yaml")
    assert "pitch_mm" not in data["thread"]
    assert parse_scenario(data).pitch_m == pytest.approx(0.0027)


def test_a_fine_pitch_is_accepted() -> None:
    sc = parse_scenario(_set(BASE, "thread.pitch_mm", 2))  # M30x2, ISO 261 fine
    assert sc.expected_advance_m == pytest.approx(-0.002 * 300 / 360)


def test_a_pitch_outside_iso_261_names_the_allowed_values(tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(_set(BASE, "thread.pitch_mm", 2.5)))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value) == (
        f"{path}: thread.pitch_mm: got 2.5; expected an ISO 261 pitch of M30: 3.5, 3, 2, 1.5, 1 "
        "(coarse first)"
    )


# -- hostile files: one short line naming file, key path, value and expectation ----------------


def _yaml(edit) -> bytes:
    return yaml.safe_dump(edit(copy.deepcopy(BASE)), sort_keys=False).encode()


GOOD_TEXT = (SCENARIO_DIR / "bolt_m30_nylon.yaml").read_text()
NAN = float("nan")
_BOMB = 'a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]\n' + "".join(
    f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 9)
)
FAUCET = read_scenario_data(SCENARIO_DIR / "faucet_obstacle.yaml")

# (id, file bytes, key path ('' for the whole file), words in the message)
HOSTILE = [
    (
        "latin-1",
        GOOD_TEXT.replace("nylon hex", "Nylon-Schraube, Größe").encode("latin-1"),
        "",
        "got byte 0xF6 at line 5",
    ),
    ("utf-16", "\ufeff".encode("utf-16-le") + GOOD_TEXT.encode("utf-16-le"), "", "UTF-16"),
    ("stray-ff", GOOD_TEXT.encode().replace(b"seed: 30", b"seed: 3\xff0"), "", "byte 0xFF"),
    ("nul-byte", GOOD_TEXT.encode().replace(b"seed: 30", b"seed: 3\x000"), "", "malformed YAML"),
    (
        "duplicate-key",
        GOOD_TEXT.replace("  turn_deg: 300\n", "  turn_deg: 300\n  turn_deg: 30\n").encode(),
        "task.turn_deg",
        "second time",
    ),
    ("bool-for-number", _yaml(lambda d: _set(d, "grasp.force_n", True)), "grasp.force_n", "True"),
    ("text-for-number", _yaml(lambda d: _set(d, "seed", "30")), "seed", "expected an integer"),
    (
        "nan-position",
        _yaml(lambda d: _set(d, "object.pose.position_m", [NAN, 0.0, 0.3])),
        "object.pose.position_m[0]",
        "finite number",
    ),
    ("nan-yaw", _yaml(lambda d: _set(d, "task.start.yaw_deg", NAN)), "task.start.yaw_deg", "nan"),
    (
        "nan-band",
        _yaml(lambda d: _set(d, "demonstrator.tremor_band_hz", [NAN, 12.0])),
        "demonstrator.tremor_band_hz[0]",
        "finite",
    ),
    (
        "inf-offset",
        _yaml(lambda d: _set(d, "demonstrator.teach_offset_m", [0.0, float("inf"), 0.0])),
        "demonstrator.teach_offset_m[1]",
        "finite",
    ),
    (
        "huge-duration",
        _yaml(lambda d: _set(d, "demonstrator.approach_duration_s", [4.0, 1e308])),
        "demonstrator.approach_duration_s[1]",
        "less than or equal to 30",
    ),
    (
        "glitch-count",
        _yaml(lambda d: _set(d, "demonstrator.glitches", [1, 10**30])),
        "demonstrator.glitches[1]",
        "less than or equal to 10",
    ),
    (
        "glitches-do-not-fit",
        _yaml(lambda d: _set(d, "demonstrator.glitches", [1, 10])),
        "demonstrator.glitches[1]",
        "expected at most",
    ),
    (
        "exponent-1000",
        _yaml(
            lambda d: {
                **d,
                "obstacles": [{**OBSTACLE, "shape": "superquadric", "exponents": [1000, 2, 2]}],
            }
        ),
        "obstacles[0].exponents[0]",
        "less than or equal to 10",
    ),
    ("dmp-K", _yaml(lambda d: _set(d, "learner.dmp.K", 1e308)), "learner.dmp.K", "1e+308"),
    (
        "sample-period",
        _yaml(lambda d: _set(d, "demonstrator.sample_period_s", 1e-6)),
        "demonstrator.sample_period_s",
        "greater than or equal to 0.02",
    ),
    (
        "too-many-samples",
        _yaml(
            lambda d: _set(
                _set(d, "demonstrator.sample_period_s", 0.02),
                "demonstrator.twist_duration_s",
                [7.5, 25.0],
            )
        ),
        "demonstrator.twist_duration_s[1]",
        "at most 1000 samples",
    ),
    (
        "twist-length",
        _yaml(lambda d: _set(d, "learner.twist.length", 500)),
        "learner.twist.length",
        "at most 75",
    ),
    (
        "endless-rollout",
        _yaml(
            lambda d: _set(
                _set(d, "learner.dmp", {**d["learner"]["dmp"], "alpha_x": 0.5, "dt": 0.0005}),
                "demonstrator.approach_duration_s",
                [30.0, 30.0],
            )
        ),
        "learner.dmp.dt",
        "at most 200000 steps",
    ),
    (
        "beta-below-1",
        _yaml(lambda d: _set(d, "learner.potentials.volume_dynamic.beta", 0.5)),
        "learner.potentials.volume_dynamic.beta",
        "greater than or equal to 1",
    ),
    ("huge-integer", GOOD_TEXT.replace("seed: 30", "seed: " + "9" * 5000).encode(), "seed", "5000"),
    ("long-name", _yaml(lambda d: _set(d, "name", "a" * 300)), "name", "(302 chars)"),
    ("alias-bomb", (_BOMB + "description: *a8\n").encode(), "", "with the aliases expanded"),
    ("deep-nesting", ("description: " + "[" * 5000 + "]" * 5000 + "\n").encode(), "", "deeper"),
    ("recursive-alias", b"description: &a [*a]\n", "", "inside its own anchor"),
    ("huge-file", b"# " + b"x" * 70_000 + b"\n", "", "more than 65536 bytes"),
    (
        "faucet-past-stop",
        yaml.safe_dump(_set(FAUCET, "task.turn_deg", 120)).encode(),
        "task.turn_deg",
        "got 120; expected at most object.end_stop_deg 90",
    ),
    (
        "thread-on-faucet",
        yaml.safe_dump({**FAUCET, "thread": {"friction_torque_nm": 0.1}}).encode(),
        "thread",
        "a faucet turns without a thread",
    ),
    (
        "duplicate-obstacle-names",
        yaml.safe_dump({**FAUCET, "obstacles": FAUCET["obstacles"] * 2}).encode(),
        "obstacles[1].name",
        "got 'lamp' again; expected a name not used by obstacles[0]",
    ),
    (
        "ellipsoid-exponents",
        _yaml(lambda d: {**d, "obstacles": [{**OBSTACLE, "exponents": [2, 2, 2]}]}),
        "obstacles[0].exponents",
        "expected [1, 1, 1] for an ellipsoid",
    ),
]


@pytest.mark.parametrize(
    ("raw", "key", "words"), [h[1:] for h in HOSTILE], ids=[h[0] for h in HOSTILE]
)
def test_hostile_file_is_one_short_line_within_a_second(
    tmp_path: Path, raw: bytes, key: str, words: str
) -> None:
    import time
    import warnings

    path = tmp_path / "hostile.yaml"
    path.write_bytes(raw)
    t0 = time.process_time()  # CPU: a loaded machine stretches wall time
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a NumPy warning printed before the line fails here
        with pytest.raises(ScenarioError) as info:
            load_scenario(path)
    assert time.process_time() - t0 < 1.0
    msg = str(info.value)
    assert msg.startswith(f"{path}: {key}: " if key else f"{path}: got "), msg
    assert words in msg, msg
    assert "\n" not in msg and len(msg) - len(str(path)) <= 300, msg
    if key:
        assert ": got " in msg and "; expected " in msg, msg


def test_yaml_1_2_floats_are_numbers(tmp_path: Path) -> None:
    """``1e-4`` is a float (YAML 1.1 readers take it for text), so strict numbers accept it."""
    path = tmp_path / "f.yaml"
    path.write_text(GOOD_TEXT + "checks:\n  ik_tolerance_m: 1e-4\n")
    assert load_scenario(path).checks.ik_tolerance_m == 1e-4


def _models(model: type, seen: set[type] | None = None) -> set[type]:
    """Every schema class reachable from ``model`` through its fields' annotations."""
    import typing

    from pydantic import BaseModel

    seen = set() if seen is None else seen
    if model in seen:
        return seen
    seen.add(model)

    def walk(tp: object) -> None:
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            _models(tp, seen)
        for arg in typing.get_args(tp):
            walk(arg)

    for f in model.model_fields.values():
        walk(f.annotation)
    return seen


def test_every_schema_key_is_documented() -> None:
    """The reference documentation of every key lives in the schema (``lab show`` and the
    README point there), with its unit or range where it has one."""
    from lab.scenario import Scenario

    models = _models(Scenario)
    assert len(models) >= 20
    undocumented = [
        f"{m.__name__}.{name}"
        for m in models
        for name, f in m.model_fields.items()
        if not (f.description and len(f.description) > 10)
    ]
    assert undocumented == []


@pytest.mark.parametrize("rpy", [(0, 0, 0), (10, -20, 30), (-170, 45, 95), (90, 0, -45)])
def test_reach_check_uses_the_same_poses_as_the_stages(rpy: tuple[float, float, float]) -> None:
    """The loader's SciPy-free reach check sees the pre-grasp and start the stages use."""
    from lab.scenario import Scenario, _reach_checks

    sc = Scenario.model_validate(_set(BASE, "object.pose.rpy_deg", list(rpy)))  # reach aside
    (_, p, z), (_, ps, zs) = _reach_checks(sc)
    T, Ts = sc.T_base_pregrasp(), sc.T_base_start()
    np.testing.assert_allclose(p, T[:3, 3], atol=1e-12)
    np.testing.assert_allclose(z, T[:3, 2], atol=1e-12)
    np.testing.assert_allclose(ps, Ts[:3, 3], atol=1e-12)
    np.testing.assert_allclose(zs, Ts[:3, 2], atol=1e-12)


def test_refusing_a_file_imports_no_scipy(tmp_path: Path) -> None:
    """Bad input is answered within a second: the CLI's scenario path does not import SciPy
    (its import alone takes about a second on a loaded machine)."""
    import subprocess
    import sys

    bad = tmp_path / "bad.yaml"
    bad.write_text(GOOD_TEXT.replace("seed: 30", "seed: -1"))
    code = (
        "import sys\nfrom lab import cli\n"
        f"rc = cli.main(['run', {str(bad)!r}])\n"
        "assert rc == 2, rc\nassert 'scipy' not in sys.modules, 'scipy imported'\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("error: ")
