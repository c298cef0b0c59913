"""``lab replay``: it binds 127.0.0.1, handles a busy port and a missing display in one line,
becomes the viewer (so a SIGTERM leaves nothing behind), and compares two recordings in one
merged file with a side-by-side blueprint. Only the signal test starts a real viewer (a server,
no window); the others replace ``os.execv`` and read what would have run."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from lab import cli, replay
from lab import record as rec

DISPLAY = {"DISPLAY": ":0"}


@pytest.fixture(scope="module")
def rrd(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A small recording with the robot moving and one plot."""
    tmp = tmp_path_factory.mktemp("rrd")
    t = np.arange(20) * 0.1
    q = np.zeros((20, 7))
    q[:, 0] = np.linspace(0.0, 0.5, 20)
    arm = tuple(f"iiwa_joint_{i}" for i in range(1, 8))
    data = rec.RecordingData(
        scenario="s",
        seed=1,
        verdict_md="# s: PASS\n",
        provenance_md="# provenance\n",
        robot=rec.JointMotion(t, arm, q),
        plots=(rec.Plot("twist/slip", (rec.Line("slip", t, np.zeros(20)),)),),
        phases=(rec.Phase(0.0, "approach"),),
    )
    return rec.write_recording(tmp / "s.rrd", data)


@pytest.fixture
def listening() -> Iterator[int]:
    """A port some other program listens on (127.0.0.1)."""
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen()
    try:
        yield s.getsockname()[1]
    finally:
        s.close()


class _Exec:
    def __init__(self) -> None:
        self.calls: list[list[str]] = []

    def __call__(self, exe: str, argv: list[str]) -> None:
        assert exe == argv[0]
        self.calls.append(argv)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_the_viewer_binary_is_run_not_its_wrapper_script() -> None:
    exe = replay.viewer_binary()
    assert exe.is_file() and exe.parent.name == "rerun_cli"
    with exe.open("rb") as f:
        assert f.read(2) != b"#!", "a script would run the viewer as its child"


@pytest.mark.parametrize("web", [False, True], ids=["native", "web"])
def test_binds_localhost_by_default(rrd: Path, web: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("NATIVE_PORT", "WEB_PORT", "GRPC_PORT"):  # never collide with a real viewer
        monkeypatch.setattr(replay, name, _free_port())
    ex = _Exec()
    assert replay.replay([rrd], web=web, env=DISPLAY, exec_viewer=ex) == 0
    (cmd,) = ex.calls
    assert cmd[cmd.index("--bind") + 1] == "127.0.0.1"
    assert cmd[-1] == str(rrd)
    assert ("--serve-web" in cmd) is web
    if web:
        assert cmd[cmd.index("--web-viewer-port") + 1] == str(replay.WEB_PORT)
        assert cmd[cmd.index("--port") + 1] == str(replay.GRPC_PORT)
    else:
        assert cmd[cmd.index("--port") + 1] == str(replay.NATIVE_PORT)


def test_bind_and_port_are_passed_on(rrd: Path) -> None:
    ex = _Exec()
    port = _free_port()
    replay.replay([rrd], bind="127.0.0.1", port=port, env=DISPLAY, exec_viewer=ex)
    assert ex.calls[0][ex.calls[0].index("--port") + 1] == str(port)


def test_busy_default_port_moves_to_the_next_free_one(
    rrd: Path, listening: int, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(replay, "NATIVE_PORT", listening)
    ex = _Exec()
    replay.replay([rrd], env=DISPLAY, exec_viewer=ex)
    port = int(ex.calls[0][ex.calls[0].index("--port") + 1])
    assert port > listening and replay.port_free("127.0.0.1", port)
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"viewer port {listening} on 127.0.0.1 is in use; using {port}"]


def test_busy_port_asked_for_is_one_line_and_exit_2(
    rrd: Path, listening: int, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(os, "execv", lambda *a: pytest.fail("the viewer must not start"))
    assert cli.main(["replay", str(rrd), "--port", str(listening)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("error: --port ") and "in use" in line and "next free one is" in line


def test_no_display_suggests_web(
    rrd: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    if not sys.platform.startswith("linux"):
        pytest.skip("only Linux needs X11 or Wayland")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(os, "execv", lambda *a: pytest.fail("the viewer must not start"))
    assert cli.main(["replay", str(rrd)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("error: no display") and line.endswith("--web")


def test_bad_file_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "x.rrd"
    bad.write_bytes(b"not a recording" * 20)
    assert cli.main(["replay", str(bad), "--web"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("error: ") and "x.rrd" in line


def test_two_recordings_are_merged_side_by_side(rrd: Path, tmp_path: Path) -> None:
    merged = replay.compare_file(rrd, rrd, tmp_path)
    entities = rec.entity_rows(merged)
    for side in replay.PREFIXES:
        assert entities[f"/{side}/robot/joints/iiwa_joint_1"]["temporal"] == 20
        assert entities[f"/{side}/series/twist/slip/slip"]["temporal"] == 20
    assert not any(e.startswith(("/robot", "/series")) for e in entities)
    frames = set()
    for c in RrdReader(merged).stream():
        b = c.to_record_batch()
        for n in ("Transform3D:parent_frame", "Transform3D:child_frame", "CoordinateFrame:frame"):
            if n in b.schema.names:
                frames.update(v[0] for v in b.column(n).to_pylist() if v)
    assert frames and all(f.startswith(("a/", "b/", "tf#/a", "tf#/b")) for f in frames), frames
    # the blueprint beside it: both layouts, each scene rooted at its prefix
    reader = RrdReader(merged.with_suffix(".rbl"))
    origins = []
    for c in reader.stream(store=reader.blueprints()[0]):
        b = c.to_record_batch()
        if "ViewBlueprint:space_origin" in b.schema.names:
            kinds = b.column("ViewBlueprint:class_identifier").to_pylist()
            origins += [
                o[0]
                for o, k in zip(
                    b.column("ViewBlueprint:space_origin").to_pylist(), kinds, strict=True
                )
                if k[0] == "3D"
            ]
    assert sorted(origins) == ["/a", "/b"]


def test_two_recordings_from_one_command(rrd: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(replay, "WEB_PORT", _free_port())
    monkeypatch.setattr(replay, "GRPC_PORT", _free_port())
    ex = _Exec()
    replay.replay([rrd, rrd], web=True, exec_viewer=ex)
    merged, blueprint = Path(ex.calls[0][-2]), Path(ex.calls[0][-1])
    assert merged.suffix == ".rrd" and blueprint == merged.with_suffix(".rbl")
    assert merged.is_file() and blueprint.is_file()


def test_sigterm_stops_the_viewer_and_nothing_is_left(rrd: Path) -> None:
    """The lab process becomes the server: SIGTERM to it frees the ports, no orphan remains."""
    http = _free_port()
    env = {**os.environ, "RERUN_ANALYTICS": "0"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "lab", "replay", str(rrd), "--web", "--port", str(http)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        env=env,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60
        while replay.port_free("127.0.0.1", http) and time.monotonic() < deadline:
            assert proc.poll() is None, proc.stdout.read().decode() if proc.stdout else ""
            time.sleep(0.2)
        assert not replay.port_free("127.0.0.1", http), "the web viewer never listened"
        exe = Path(os.readlink(f"/proc/{proc.pid}/exe")) if Path("/proc").is_dir() else None
        if exe is not None:
            assert exe.name == "rerun", f"pid {proc.pid} is {exe}, not the viewer"
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=20)
        deadline = time.monotonic() + 10
        while not replay.port_free("127.0.0.1", http) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert replay.port_free("127.0.0.1", http), "something still serves the web viewer"
        with pytest.raises(ProcessLookupError):
            os.killpg(proc.pid, 0)  # no process of its group survived
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def test_a_comparison_puts_both_sides_of_a_plot_on_one_range(rrd: Path, tmp_path: Path) -> None:
    """Side by side, the same plot must read on the same scale: each side's y range covers both
    recordings' values (here slip 0 deg on one side, up to 5 deg on the other)."""
    t = np.arange(20) * 0.1
    other = rec.write_recording(
        tmp_path / "o.rrd",
        rec.RecordingData(
            scenario="s",
            seed=2,
            verdict_md="# s: FAIL\n",
            provenance_md="# provenance\n",
            plots=(rec.Plot("twist/slip", (rec.Line("slip", t, np.linspace(0.0, 5.0, 20)),)),),
        ),
    )
    merged = replay.compare_file(rrd, other, tmp_path)
    reader = RrdReader(merged.with_suffix(".rbl"))
    origin_of, ranges = {}, {}
    for c in reader.stream(store=reader.blueprints()[0]):
        parts = c.entity_path.strip("/").split("/")
        b = c.to_record_batch()
        if len(parts) == 2 and "ViewBlueprint:space_origin" in b.schema.names:
            origin_of[parts[1]] = b.column("ViewBlueprint:space_origin").to_pylist()[-1][0]
        if len(parts) == 3 and "ScalarAxis:range" in b.schema.names:
            ranges[parts[1]] = b.column("ScalarAxis:range").to_pylist()[-1][0]
    by_origin = {origin_of[k]: r for k, r in ranges.items()}
    a, b = by_origin["/a/series/twist/slip"], by_origin["/b/series/twist/slip"]
    assert a == b and a[0] < 0.0 and a[1] > 5.0
