"""Pipeline wiring: stage bookkeeping, a verdict for every run whatever stage fails, and a
prepared skill that gives the same report as a run that prepares its own."""

from __future__ import annotations

import errno
import json
import os
import pickle
import tempfile
from pathlib import Path

import numpy as np
import pytest

from lab import pipeline as pl
from lab import record as rec
from lab import report as rep
from lab.demo.demonstrator import DemonstrationError
from lab.learn.potentials import METHODS
from lab.paths import SCENARIO_DIR
from lab.scenario import Scenario, load_scenario
from lab.sim.client import PhysicsError
from lab.stage_results import plan_key, skill_key

BOLT = SCENARIO_DIR / "bolt_m30_nylon.yaml"
FAUCET = SCENARIO_DIR / "faucet_obstacle.yaml"


@pytest.fixture(scope="module")
def faucet() -> Scenario:
    return load_scenario(FAUCET)


@pytest.fixture(scope="module")
def faucet_skill(faucet: Scenario) -> pl.PreparedSkill:
    return pl.prepare_skill(faucet)


def _missing(*_a: object, **_k: object) -> None:
    raise pl.StageMissing("skipped (test)")


def test_stage_bookkeeping() -> None:
    report = rep.skeleton(load_scenario(BOLT))
    events: list[tuple[str, str, str]] = []
    stages = pl._Stages("bolt_m30_nylon", report, lambda *e: events.append(e))
    with stages.run("learn"):
        pass
    with stages.run("check"):
        raise pl.StageMissing("no candidates (the learn stage did not run)")
    with stages.run("world"):
        raise pl.StageFailed("world", "the fixture is missing")
    with stages.run("execute"):
        raise RuntimeError("boom")
    with pytest.raises(KeyboardInterrupt), stages.run("verdict"):
        raise KeyboardInterrupt
    s = report["stages"]
    assert s["learn"] == {"ran": True}
    assert s["check"] == {"ran": False, "reason": "no candidates (the learn stage did not run)"}
    assert s["world"] == {"ran": False, "failed": True, "reason": "the fixture is missing"}
    assert s["execute"] == {
        "ran": False,
        "failed": True,
        "reason": "internal error (a bug): RuntimeError: boom",
        "log": "bolt_m30_nylon.log",
    }
    assert s["verdict"] == {"ran": False}
    assert stages.failures == [
        "stage world failed: the fixture is missing",
        "stage execute failed: internal error (a bug): RuntimeError: boom",
    ]
    assert stages.bugs == ["bolt_m30_nylon: execute: internal error (a bug): RuntimeError: boom"]
    assert "RuntimeError: boom" in stages.tracebacks[0]
    assert [e[1:] for e in events] == [
        ("learn", "start"),
        ("learn", "done"),
        ("check", "start"),
        ("check", "skip"),
        ("world", "start"),
        ("world", "fail"),
        ("execute", "start"),
        ("execute", "fail"),
        ("verdict", "start"),
    ]
    assert set(stages.timings) == {"learn", "check", "world", "execute", "verdict"}


def _raise(exc: BaseException):
    def stage(*_a: object, **_k: object) -> None:
        raise exc

    return stage


#: stage -> (function of lab.pipeline to break, what it raises, reason in the report, a bug?)
ERROR_PATHS = {
    "demonstrate": (
        "_demonstrations",
        DemonstrationError("faucet_obstacle", "twist", "the object is upside down"),
        "the twist demonstration cannot be made: the object is upside down",
        False,
    ),
    "learn": (
        "_learn_skill",
        ValueError("bad fit"),
        "internal error (a bug): ValueError: bad fit",
        True,
    ),
    "world": (
        "build_world",
        PhysicsError("server gone"),
        "the physics simulation failed: server gone",
        False,
    ),
    "check": ("_check", RuntimeError("x"), "internal error (a bug): RuntimeError: x", True),
    "execute": ("_execute", PhysicsError("lost"), "the physics simulation failed: lost", False),
    "verdict": ("_verdict", KeyError("k"), "internal error (a bug): KeyError: 'k'", True),
}


@pytest.mark.parametrize("stage", list(ERROR_PATHS))
def test_every_stage_failure_ends_in_a_report(
    stage: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    faucet: Scenario,
    faucet_skill: pl.PreparedSkill,
) -> None:
    """A stage that raises: report written, not a pass, that stage named with the reason, the
    later stages "did not run", a bug's traceback in the log beside it, the recording kept."""
    name, exc, reason, bug = ERROR_PATHS[stage]
    monkeypatch.setattr(pl, name, _raise(exc))
    if stage in ("check", "execute", "verdict"):
        monkeypatch.setattr(pl, "_execute", _raise(exc) if stage == "execute" else _missing)
    prepared = faucet_skill if stage not in ("demonstrate", "learn") else None
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))  # where the world keeps its files
    out = pl.run_scenario(faucet, out_dir=tmp_path / "out", prepared=prepared)
    assert list(scratch.iterdir()) == []  # no temp folder outlives the run
    r = json.loads(out.json_path.read_text())
    assert r == out.report and r["passed"] is False
    assert r["stages"][stage]["failed"] is True
    assert r["stages"][stage]["reason"] == reason
    assert f"stage {stage} failed: {reason}" in r["failures"]
    assert r["failures"][-1].startswith("not judged: stage(s) ")
    assert stage in r["failures"][-1]
    assert r["stages"]["record"] == {"ran": True}
    assert out.rrd_path is not None and out.rrd_path.exists()
    if bug:
        assert r["stages"][stage]["log"] == "faucet_obstacle.log"
        assert out.log_path == tmp_path / "out" / "faucet_obstacle.log"
        assert type(exc).__name__ in out.log_path.read_text()
        assert out.bugs == [f"faucet_obstacle: {stage}: {reason}"]
    else:
        assert "log" not in r["stages"][stage] and out.log_path is None and not out.bugs
    if stage == "execute":  # the recording up to that point: planned, not executed
        rows = rec.entity_rows(out.rrd_path)
        assert rows["/robot/joints/iiwa_joint_1"]["temporal"] == 1  # standing at the start
        assert any(k.startswith("/world/bodies/") for k in rows)
        assert all(rows[f"/world/candidates/{m}"]["static"] == 1 for m in METHODS)
        assert "/world/tcp/point" not in rows
    # the world does not need the skill, so it is built whatever happened before
    later = [s for s in rep.STAGES[rep.STAGES.index(stage) + 1 : -1] if s != "world"]
    assert all(r["stages"][s]["ran"] is False for s in later), r["stages"]


class _OsWith:
    """The ``os`` module as one module sees it, with some functions replaced."""

    def __init__(self, **replaced: object) -> None:
        self.__dict__.update(replaced)

    def __getattr__(self, name: str) -> object:
        return getattr(os, name)


def test_a_full_disk_at_the_recording_keeps_the_report(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def full(*_a: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    for name in ("_demonstrations", "build_world"):
        monkeypatch.setattr(pl, name, _missing)
    monkeypatch.setattr(rec, "os", _OsWith(replace=full))  # the rename ending the real write
    out = pl.run_scenario(load_scenario(BOLT), out_dir=tmp_path)
    r = json.loads(out.json_path.read_text())
    reason = "cannot write bolt_m30_nylon.rrd: No space left on device"
    assert r["stages"]["record"] == {"ran": False, "failed": True, "reason": reason}
    assert f"stage record failed: {reason}" in r["failures"]
    assert r["passed"] is False and r["recording"] is None and out.rrd_path is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bolt_m30_nylon.json"]  # no temp file
    assert capsys.readouterr().err == ""


def test_a_full_disk_at_the_report_is_one_error_and_no_orphan(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def full(*_a: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    for name in ("_demonstrations", "build_world"):
        monkeypatch.setattr(pl, name, _missing)
    monkeypatch.setattr(rep, "os", _OsWith(fsync=full))
    with pytest.raises(pl.OutputError, match=r"cannot write .*bolt_m30_nylon\.json: No space left"):
        pl.run_scenario(load_scenario(BOLT), out_dir=tmp_path)
    assert list(tmp_path.iterdir()) == []  # neither the report's temp file nor the recording


def test_no_record_writes_no_recording(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("_demonstrations", "build_world"):
        monkeypatch.setattr(pl, name, _missing)
    out = pl.run_scenario(load_scenario(BOLT), out_dir=tmp_path, record=False)
    assert out.rrd_path is None
    assert [p.name for p in tmp_path.iterdir()] == ["bolt_m30_nylon.json"]
    assert out.report["recording"] is None
    assert out.report["stages"]["record"] == {"ran": False, "reason": "--no-record"}


def test_prepared_skill_pickles_and_gives_the_same_report(
    faucet: Scenario, faucet_skill: pl.PreparedSkill
) -> None:
    skill = pickle.loads(pickle.dumps(faucet_skill))
    own = pl.run_scenario(faucet, out_dir=None, record=False).report
    reused = pl.run_scenario(faucet, out_dir=None, record=False, prepared=skill).report
    assert own["demonstrations"]["reused"] is False
    assert reused["demonstrations"]["reused"] is True
    reused["demonstrations"]["reused"] = False
    assert rep.without_timings(reused) == rep.without_timings(own)
    assert own["passed"] is True


def test_a_prepared_skill_serves_another_world_but_not_another_task(
    faucet: Scenario, faucet_skill: pl.PreparedSkill
) -> None:
    other_world = faucet.model_copy(
        update={"obstacles": (), "grasp": faucet.grasp.model_copy(update={"force_n": 150.0})}
    )
    assert skill_key(other_world) == faucet_skill.key
    other_task = faucet.model_copy(update={"seed": faucet.seed + 1})
    assert skill_key(other_task) != faucet_skill.key
    with pytest.raises(ValueError, match="prepared skill is for another task"):
        pl.run_scenario(other_task, out_dir=None, prepared=faucet_skill)


def _physics_only_variant(faucet: Scenario) -> Scenario:
    """The faucet with another grip force and valve friction: the same world geometry."""
    obj = faucet.object.model_copy(
        update={"friction_torque_nm": 1.5 * faucet.object.friction_torque_nm}
    )
    grasp = faucet.grasp.model_copy(update={"force_n": 0.8 * faucet.grasp.force_n})
    return faucet.model_copy(update={"object": obj, "grasp": grasp})


def test_a_prepared_plan_gives_the_report_the_run_would_compute(
    faucet: Scenario, faucet_skill: pl.PreparedSkill
) -> None:
    variant = _physics_only_variant(faucet)
    assert plan_key(variant) == plan_key(faucet) and skill_key(variant) == faucet_skill.key
    with_plan = pickle.loads(pickle.dumps(pl.prepare_plans(faucet_skill, [faucet])))
    assert set(with_plan.plans) == {plan_key(faucet)} and not faucet_skill.plans
    own = pl.run_scenario(variant, out_dir=None, record=False, prepared=faucet_skill).report
    shared = pl.run_scenario(variant, out_dir=None, record=False, prepared=with_plan).report
    assert own["approach"]["plan_reused"] is False
    assert shared["approach"]["plan_reused"] is True
    shared["approach"]["plan_reused"] = False
    assert rep.without_timings(shared) == rep.without_timings(own)
    assert shared["stages"]["execute"]["ran"] is True


def test_a_prepared_plan_serves_its_world_only(
    faucet: Scenario, faucet_skill: pl.PreparedSkill
) -> None:
    moved = faucet.model_copy(
        update={
            "obstacles": tuple(
                o.model_copy(
                    update={
                        "position_m": (o.position_m[0], o.position_m[1] + 0.02, o.position_m[2])
                    }
                )
                for o in faucet.obstacles
            )
        }
    )
    assert skill_key(moved) == faucet_skill.key and plan_key(moved) != plan_key(faucet)
    with_plan = pl.prepare_plans(faucet_skill, [faucet])
    report = pl.run_scenario(moved, out_dir=None, record=False, prepared=with_plan).report
    assert report["approach"]["plan_reused"] is False  # planned and checked for its own world
    other_task = faucet.model_copy(update={"seed": faucet.seed + 1})
    with pytest.raises(ValueError, match="prepared for another task"):
        pl.prepare_plans(faucet_skill, [other_task])


def test_a_stated_plan_expectation_that_does_not_hold_fails_the_run(
    faucet: Scenario, faucet_skill: pl.PreparedSkill, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The faucet pinned to another method, and expecting the plain path to be free: both
    named, although every executed figure is within bounds."""
    wrong = faucet.model_copy(
        update={
            "expect": faucet.expect.model_copy(
                update={"selected_method": "steering", "plain_dmp_collides": False}
            )
        }
    )
    r = pl.run_scenario(wrong, out_dir=None, record=False, prepared=faucet_skill).report
    assert r["passed"] is False
    assert r["approach"]["selected"] == "volume_dynamic"
    assert r["failures"] == [
        "selected approach volume_dynamic, but the scenario expects steering "
        "(expect.selected_method)",
        "the plain DMP path (method none) collides, but the scenario expects it to be "
        "collision-free (expect.plain_dmp_collides)",
    ]


def test_prepare_skill_names_an_undemonstrable_task(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(
        pl, "demonstrate", _raise(DemonstrationError("bolt", "approach", "teach offset too far"))
    )
    with pytest.raises(pl.StageFailed) as info:
        pl.prepare_skill(load_scenario(BOLT))
    assert info.value.stage == "demonstrate"
    assert info.value.reason == "the approach demonstration cannot be made: teach offset too far"


def test_the_twist_channel_is_the_turning_axis(faucet_skill: pl.PreparedSkill) -> None:
    mean = faucet_skill.twist.mean
    turned = np.abs(mean[-1, 3:6] - mean[0, 3:6])
    assert turned[faucet_skill.twist_channel - 3] == turned.max() > np.radians(45)


def test_an_unreachable_pose_names_the_joints_past_their_limits() -> None:
    from types import SimpleNamespace

    from lab.models.robot import robot_description
    from lab.pipeline import _unreachable

    q = np.zeros(7)
    q[3] = robot_description().upper[3] + 0.1
    res = SimpleNamespace(position_error_m=0.0, orientation_error_rad=0.0, within_limits=False, q=q)
    text = _unreachable("pregrasp", res)
    assert text.startswith("IK: pregrasp pose not reachable (residual 0.000 mm")
    assert "A4 " in text and "outside [" in text and "A1" not in text
    res.within_limits = True
    res.position_error_m = 0.003
    assert _unreachable("grasp", res).endswith("3.000 mm, 0.000 deg)")
