"""The scenario loader: the shipped files load; bad input names file, key, value, expectation."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml

from lab.paths import SCENARIO_DIR
from lab.scenario import ScenarioError, load_scenario

SCENARIOS = sorted(SCENARIO_DIR.glob("*.yaml"))
#: The teaching case fully resolved, so that every key exists to be edited.
BASE = load_scenario(SCENARIO_DIR / "bolt_m30_nylon.yaml").model_dump(mode="json")


def test_the_seven_scenarios_exist() -> None:
    names = {p.stem for p in SCENARIOS}
    assert {
        "bolt_m20_nylon",
        "bolt_m20_steel",
        "bolt_m24_nylon",
        "bolt_m24_steel",
        "bolt_m30_nylon",
        "bottle_cap",
        "faucet_obstacle",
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
        ("name: x\n  seed: [1, 2\n", "malformed YAML: line"),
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
