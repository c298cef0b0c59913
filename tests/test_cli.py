"""The ``lab`` command line: bad input gives exit 2 and one ``error:`` line (no traceback, no
run started); ``list`` and ``replay``'s argument handling. The end-to-end ``lab run`` of every
scenario is exercised once per session in ``tests/scenarios/``. No viewer is opened here."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from lab import cli
from lab.paths import SCENARIO_DIR

GOOD = str(SCENARIO_DIR / "bolt_m30_nylon.yaml")


def _bad_yaml(tmp: Path) -> str:
    p = tmp / "bad.yaml"
    p.write_text("name: [unclosed\n")
    return str(p)


def _typo(tmp: Path) -> str:
    p = tmp / "typo.yaml"
    p.write_text(
        (SCENARIO_DIR / "bolt_m30_nylon.yaml").read_text().replace("description:", "descripton:")
    )
    return str(p)


CASES = {
    "missing-file": (lambda t: ["run", str(t / "nope.yaml")], "cannot read file"),
    "malformed-yaml": (lambda t: ["run", _bad_yaml(t)], "malformed YAML"),
    "unknown-key": (lambda t: ["run", _typo(t)], "descripton: unknown key"),
    "negative-seed": (lambda t: ["run", GOOD, "--seed", "-1"], "seed"),
    "jobs-zero": (lambda t: ["run", GOOD, "--jobs", "0"], "--jobs 0"),
    "gui-many": (lambda t: ["run", GOOD, GOOD, "--gui"], "--gui"),
    "duplicate": (lambda t: ["run", GOOD, GOOD], "given twice"),
    "demos-no-dir": (lambda t: ["run", GOOD, "--demos", str(t / "none")], "no such directory"),
    "out-is-a-file": (lambda t: ["run", GOOD, "--out", str(_file(t))], "--out"),
    "replay-missing": (lambda t: ["replay", str(t / "x.rrd")], "no such recording file"),
    "replay-not-rrd": (lambda t: ["replay", str(_file(t))], "expected a Rerun .rrd file"),
    "replay-garbage": (lambda t: ["replay", str(_garbage(t))], "not a readable Rerun recording"),
    "demos-bad-scenario": (
        lambda t: ["demos", str(t / "nope.yaml"), "--out", str(t)],
        "cannot read",
    ),
}


def _file(tmp: Path) -> Path:
    p = tmp / "plain.txt"
    p.write_text("x")
    return p


def _garbage(tmp: Path) -> Path:
    p = tmp / "g.rrd"
    p.write_bytes(b"\x00garbage" * 50)
    return p


@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_bad_input_exits_2_with_one_line(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    started = []
    monkeypatch.setattr(cli, "_run_all", lambda *a, **k: started.append(a) or [])
    argv, expected = CASES[case]
    code = cli.main(argv(tmp_path))
    err = capsys.readouterr().err
    assert code == 2
    assert not started, "a run started despite bad input"
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ")
    assert expected in lines[0]
    assert "Traceback" not in err


@pytest.mark.parametrize(
    "argv",
    [["run"], ["run", GOOD, "--jobs", "two"], ["frobnicate"], ["replay"]],
    ids=["run-no-file", "jobs-not-int", "unknown-command", "replay-no-file"],
)
def test_usage_errors_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 2
    assert "Traceback" not in capsys.readouterr().err


def test_list_shows_every_scenario(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["list"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    names = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))
    assert [ln.split()[0] for ln in lines] == names
    assert all(len(ln.split()) > 1 for ln in lines), "a scenario without description"


@pytest.mark.parametrize(
    ("files", "match"),
    [
        ({"approach_00.csv": "# format: screwlab.demo/1\nt_s,x_m\n0,1\n"}, "approach_00.csv"),
        ({"twist_00.csv": "nonsense\n"}, "twist_00.csv"),
        ({}, "no approach demonstration"),
    ],
    ids=["missing-columns", "no-header", "empty-dir"],
)
def test_run_with_bad_demo_files_exits_2(
    files: dict[str, str], match: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A bad demonstration file under --demos is bad input: exit 2, one line, nothing run."""
    demos_dir = tmp_path / "demos"
    demos_dir.mkdir()
    for name, text in files.items():
        (demos_dir / name).write_text(text)
    code = cli.main(["run", GOOD, "--demos", str(demos_dir), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and match in lines[0], err
    assert not (tmp_path / "o").exists(), "a run started despite bad demonstrations"


def test_demos_dir_per_scenario(tmp_path: Path) -> None:
    from lab.scenario import load_scenario

    sc = load_scenario(GOOD)
    assert cli._demos_dir(tmp_path, sc) == tmp_path
    (tmp_path / sc.name).mkdir()
    assert cli._demos_dir(tmp_path, sc) == tmp_path / sc.name


def test_table_formats_missing_figures_as_dash(capsys: pytest.CaptureFixture[str]) -> None:
    from lab.report import skeleton
    from lab.scenario import load_scenario

    r = skeleton(load_scenario(GOOD))
    r["twist"]["turned_angle_deg"] = np.float64(300.25)
    cli._table(["bolt_m30_nylon", "other"], [r, None])
    out = capsys.readouterr().out
    assert "bolt_m30_nylon" in out and "300.25" in out and "FAIL" in out and "ERROR" in out


# -- lab run: failures, bugs, full disks and interrupts ---------------------------------------


def _quick_run(monkeypatch: pytest.MonkeyPatch, **broken: object) -> None:
    """``lab run`` in this process with the slow stages absent (the run still writes files)."""
    from lab import pipeline as pl

    def missing(*_a: object, **_k: object) -> None:
        raise pl.StageMissing("skipped (test)")

    for name in ("_demonstrations", "build_world"):
        monkeypatch.setattr(pl, name, missing)
    for name, fn in broken.items():
        monkeypatch.setattr(pl, name, fn)


def test_a_bug_in_a_stage_is_one_line_and_a_log(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def broken(*_a: object, **_k: object) -> None:
        raise ZeroDivisionError("division by zero")

    _quick_run(monkeypatch, _reachability=broken)
    assert cli.main(["run", GOOD, "--out", str(tmp_path), "--no-record"]) == 1
    err = capsys.readouterr().err
    log = tmp_path / "bolt_m30_nylon.log"
    lines = [x for x in err.splitlines() if x.startswith("bug:")]
    assert lines == [
        "bug: bolt_m30_nylon: check: internal error (a bug): ZeroDivisionError: division by zero"
        f"; traceback in {log}"
    ]
    assert "Traceback" not in err and "Traceback" in log.read_text()
    assert (tmp_path / "bolt_m30_nylon.json").exists()


def test_a_full_disk_at_the_report_is_one_line_exit_1(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import errno

    from lab import report as rep

    def full(*_a: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    _quick_run(monkeypatch)
    monkeypatch.setattr(rep, "write_text_atomic", full)
    assert cli.main(["run", GOOD, "--out", str(tmp_path), "--no-record"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err
    (line,) = [x for x in err.splitlines() if x.startswith("error:")]
    assert line.endswith("bolt_m30_nylon.json: No space left on device")
    assert list(tmp_path.iterdir()) == []


def _children(pid: int) -> set[int]:
    out: set[int] = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        text = (task / "children").read_text().split()
        out |= {int(x) for x in text}
    return out


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_an_interrupt_stops_every_job_cleanly(tmp_path: Path, sig: int, code: int) -> None:
    """Three scenarios, two workers: interrupted while the first two run, the third never
    starts, no worker outlives the command, no file is left half-written."""
    files = [SCENARIO_DIR / f"{n}.yaml" for n in ("bolt_m20_nylon", "bolt_m24_nylon", "bottle_cap")]
    cmd = [sys.executable, "-m", "lab", "run", *map(str, files), "--jobs", "2"]
    proc = subprocess.Popen(
        [*cmd, "--out", str(tmp_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, as a shell gives a command
    )
    assert proc.stderr is not None
    seen = []
    for line in proc.stderr:  # progress lines: wait until both workers are inside a run
        seen.append(line)
        if sum("demonstrate done" in x for x in seen) == 2:
            break
    workers = _children(proc.pid)
    assert len(workers) >= 2
    if sig == signal.SIGINT:
        os.killpg(proc.pid, sig)  # Ctrl-C at a terminal reaches the whole process group
    else:
        os.kill(proc.pid, sig)  # SIGTERM, as `kill PID` sends it, reaches the parent only
    t0 = time.monotonic()
    _out, err = proc.communicate(timeout=60)
    assert time.monotonic() - t0 < 15  # promptly
    assert proc.returncode == code, err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("interrupted (")
    assert len([x for x in err.splitlines() if x.startswith("interrupted")]) == 1
    assert "bottle_cap" not in "".join(seen) + err  # the queued scenario never started
    deadline = time.monotonic() + 5
    while any(_alive(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [p for p in workers if _alive(p)]
    assert [p.name for p in tmp_path.iterdir()] == []  # nothing had finished, nothing half-written


def test_a_bug_outside_the_stages_is_one_line_and_a_log(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from lab import report as rep

    def broken(*_a: object, **_k: object) -> None:
        raise AttributeError("no attribute 'sha'")

    monkeypatch.setattr(rep, "provenance", broken)
    assert cli.main(["run", GOOD, "--out", str(tmp_path), "--no-record"]) == 1
    err = capsys.readouterr().err
    log = tmp_path / "bolt_m30_nylon.log"
    assert "Traceback" not in err
    assert err.splitlines()[-1] == (
        "bug: bolt_m30_nylon.yaml: internal error: AttributeError: no attribute 'sha'; "
        f"traceback in {log}"
    )
    assert "AttributeError" in log.read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bolt_m30_nylon.log"]


def test_sigterm_to_a_single_job_run_is_clean(tmp_path: Path) -> None:
    cmd = [sys.executable, "-m", "lab", "run", GOOD, "--out", str(tmp_path)]
    env = {**os.environ, "TMPDIR": str(tmp_path / "tmp")}
    (tmp_path / "tmp").mkdir()
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, env=env)
    assert proc.stderr is not None
    for line in proc.stderr:
        if "world done" in line:  # inside the physics, with the world's temp folder in use
            break
    proc.send_signal(signal.SIGTERM)
    err = proc.stderr.read()
    assert proc.wait(timeout=30) == 143
    assert "Traceback" not in err
    assert err.strip().splitlines() == ["interrupted (SIGTERM): stopped; finished results are kept"]
    assert [p.name for p in tmp_path.iterdir()] == ["tmp"]
    assert list((tmp_path / "tmp").iterdir()) == []  # the world's temp folder went with it


def test_an_interrupt_keeps_the_finished_reports(tmp_path: Path) -> None:
    """SIGTERM after the first of three scenarios finished: its report stays, whole, and the
    rest leave nothing behind."""
    files = [
        SCENARIO_DIR / f"{n}.yaml" for n in ("faucet_obstacle", "bolt_m24_nylon", "bottle_cap")
    ]
    cmd = [sys.executable, "-m", "lab", "run", *map(str, files), "--jobs", "2", "--no-record"]
    proc = subprocess.Popen(
        [*cmd, "--out", str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert proc.stderr is not None
    finished = ""
    for line in proc.stderr:
        if "record" in line or "verdict done" in line:
            finished = line.split("]")[0].lstrip("[")
            break
    deadline = time.monotonic() + 30
    while not list(tmp_path.glob("*.json")) and time.monotonic() < deadline:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGTERM)
    _out, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    names = sorted(p.name for p in tmp_path.iterdir())
    assert f"{finished}.json" in names
    assert all(n.endswith(".json") for n in names), names  # no temp file, no orphan
    for n in names:
        assert json.loads((tmp_path / n).read_text())["scenario"] == n[:-5]


def test_show_prints_the_resolved_scenario_with_sources(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``lab show``: every leaf says where it comes from, and the output is a scenario file
    that resolves to the very same scenario."""
    from lab.scenario import load_scenario

    assert cli.main(["show", GOOD]) == 0
    out = capsys.readouterr().out
    lines = {ln.split(":")[0].strip(): ln for ln in out.splitlines() if ": " in ln}
    assert lines["friction_torque_nm"].endswith("# file")  # stated in bolt_m30_nylon.yaml
    assert lines["pitch_mm"].endswith("# default (catalogue)")  # the M30 coarse pitch
    assert lines["force_n"].endswith("# default")
    leaves = [ln for ln in out.splitlines()[1:] if not ln.rstrip().endswith(":")]
    assert all(ln.rsplit("# ", 1)[1] in ("file", "default", "default (catalogue)") for ln in leaves)
    copy = tmp_path / "resolved.yaml"
    copy.write_text(out)
    assert load_scenario(copy) == load_scenario(GOOD)


def test_show_marks_a_seed_from_the_command_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["show", GOOD, "--seed", "7"]) == 0
    (seed,) = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("seed:")]
    assert seed.startswith("seed: 7 ") and seed.endswith("# --seed")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("name: [unclosed\n", "malformed YAML"),
        (b"name: caf\xe9\n", "got byte 0xE9 at line 1"),
        ("name: x\nname: y\n", "name: got this key a second time at line 2"),
    ],
    ids=["malformed", "latin-1", "duplicate-key"],
)
def test_show_refuses_bad_input_on_one_line(
    text: str | bytes, expected: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_bytes(text if isinstance(text, bytes) else text.encode())
    assert cli.main(["show", str(bad)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {bad}: ") and expected in lines[0]
