"""``lab demos``: write_demos_command writes a loadable set, equal to the run's demonstrations;
bad input exits 2 with one line."""

from __future__ import annotations

import numpy as np

from lab.demo.cli import write_demos_command
from lab.demo.demonstrator import demonstrate
from lab.demo.files import load_demos
from lab.paths import SCENARIO_DIR
from lab.rng import demo_rng
from lab.scenario import load_scenario


def test_writes_the_runs_demonstrations(tmp_path, capsys):
    path = SCENARIO_DIR / "faucet_obstacle.yaml"
    assert write_demos_command(path, tmp_path / "out", fmt="npz") == 0
    assert "faucet_obstacle: 1 approach" in capsys.readouterr().out
    sc = load_scenario(path)
    loaded = load_demos(tmp_path / "out", sc)
    assert loaded.same_data(demonstrate(sc, demo_rng(sc)))


def test_bad_scenario_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nseed: -1\n")
    assert write_demos_command(bad, tmp_path / "out") == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and str(bad) in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_unwritable_output_exits_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert write_demos_command(SCENARIO_DIR / "bolt_m20_nylon.yaml", blocker / "out") == 2
    assert "error: " in capsys.readouterr().err
    assert np.array_equal(blocker.read_bytes(), b"")


def test_lab_demos_checks_out_before_demonstrating(tmp_path, capsys, monkeypatch):
    """An unusable --out (a file on the path) is refused before the demonstrator runs."""
    from lab import cli
    from lab.demo import cli as demo_cli

    def never(*args, **kwargs):
        raise AssertionError("the demonstrator ran although --out is unusable")

    monkeypatch.setattr(demo_cli, "demonstrate", never)
    blocker = tmp_path / "file"
    blocker.write_text("")
    scenario = str(SCENARIO_DIR / "bolt_m20_nylon.yaml")
    for out in (blocker, blocker / "out"):
        assert cli.main(["demos", scenario, "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"error: --out {out}: got {blocker}, not a directory")
        assert err.count("\n") == 1
    assert blocker.read_bytes() == b""
