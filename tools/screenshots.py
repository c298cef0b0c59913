"""Screenshots of a recording in Rerun's web viewer, rendered by headless Chromium.

Why: a recording is read with the eyes; this shows what a user sees in a real browser at chosen
moments of ``sim_time``, without a desktop. It serves the recording(s) exactly as
``lab replay --web`` does (same process, ports, 127.0.0.1), opens the viewer in Debian's
``chromium`` (installed with apt-get when missing; the test suite never needs it), drives it
over the DevTools protocol on a pipe (standard library only), and writes one PNG per moment.

    .venv/bin/python tools/screenshots.py recordings/faucet_obstacle.rrd --out /tmp/shots
    .venv/bin/python tools/screenshots.py A.rrd B.rrd --out /tmp/shots   # side by side

Moments: ``--at 2.5 16 24.9`` (s of ``sim_time``), default the middle of the approach, the
middle of the first twist and the end of the run, read from the recording's phase events. The
page is loaded once (a software-rendered viewer takes about a minute to take in a recording);
each moment is then set by clicking the collapsed time panel's time bar at that time's place
(the bar spans the recording's ``sim_time`` range; its ends are a fixed number of points from
the window's edges), and the time the viewer shows is in the screenshot's bottom-right corner.
"""

from __future__ import annotations

import argparse
import base64
import contextlib
import itertools
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any
from urllib.parse import quote

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from lab import replay
from lab.record import check_recording


def ensure_chromium() -> str:
    """The chromium binary; installs Debian's ``chromium`` package when it is missing."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe:
        return exe
    print("chromium is missing: installing Debian's chromium package (apt-get)", file=sys.stderr)
    sudo = [] if os.geteuid() == 0 else ["sudo"]
    subprocess.run([*sudo, "apt-get", "update"], check=True)
    subprocess.run(
        [*sudo, "apt-get", "install", "-y", "--no-install-recommends", "chromium"],
        check=True,
        env={**os.environ, "DEBIAN_FRONTEND": "noninteractive"},
    )
    exe = shutil.which("chromium")
    if not exe:
        raise SystemExit("error: apt-get installed chromium but no chromium binary is on PATH")
    return exe


#: The collapsed time panel's time bar: its left end, its right end's distance from the right
#: edge and its height above the bottom edge, in CSS pixels (device scale factor 1).
TIME_BAR_LEFT_PX = 292
TIME_BAR_RIGHT_MARGIN_PX = 208
TIME_BAR_FROM_BOTTOM_PX = 15


def time_range(path: Path) -> tuple[float, float]:
    """The first and last ``sim_time`` (s) of anything in the recording at ``path``."""
    lo, hi = math.inf, -math.inf
    for chunk in check_recording(path).stream():
        batch = chunk.to_record_batch()
        if "sim_time" in batch.schema.names:
            t = [v.value / 1e9 for v in batch.column("sim_time") if v.is_valid]
            if t:
                lo, hi = min(lo, *t), max(hi, *t)
    if not math.isfinite(lo):
        raise SystemExit(f"error: {path}: nothing on sim_time to show at a moment")
    return lo, hi


def default_moments(path: Path) -> list[float]:
    """Mid-approach, mid first twist, end of the run (s), from the recording's phases.

    Mid-approach is where the TCP has covered half of the approach's path (the arm may stand
    still for the rest of the phase), read from the recorded TCP positions.
    """
    starts: list[tuple[float, str]] = []
    end = 0.0
    tcp_t: list[float] = []
    tcp_p: list[list[float]] = []
    for chunk in check_recording(path).stream():
        batch = chunk.to_record_batch()
        if "sim_time" in batch.schema.names:
            t = [v.value / 1e9 for v in batch.column("sim_time") if v.is_valid]
            end = max([end, *t])
            if chunk.entity_path.endswith("/phases"):
                states = [s[0] for s in batch.column("StateChange:state").to_pylist()]
                starts += list(zip(t, states, strict=True))
            if chunk.entity_path.endswith("/world/tcp/point"):
                tcp_t += t
                tcp_p += [p[0] for p in batch.column("Points3D:positions").to_pylist()]
    starts.sort()
    bounds = [s for s, _ in starts] + [end]

    def phase(prefix: str) -> tuple[float, float] | None:
        for i, (_, name) in enumerate(starts):
            if name.startswith(prefix):
                return bounds[i], bounds[i + 1]
        return None

    def middle(prefix: str, fallback: float) -> float:
        span = phase(prefix)
        return 0.5 * (span[0] + span[1]) if span else fallback

    def half_travelled(span: tuple[float, float] | None, fallback: float) -> float:
        if span is None or len(tcp_t) < 2:
            return fallback
        pts = sorted((t, p) for t, p in zip(tcp_t, tcp_p, strict=True) if span[0] <= t <= span[1])
        if len(pts) < 2:
            return fallback
        travelled = [0.0]
        for (_, a), (_, b) in itertools.pairwise(pts):
            travelled.append(travelled[-1] + math.dist(a, b))
        if travelled[-1] <= 0:
            return fallback
        return next(t for (t, _), d in zip(pts, travelled, strict=True) if d >= travelled[-1] / 2)

    approach = middle("approach", 0.25 * end)
    return [
        half_travelled(phase("approach"), approach),
        middle("twist", 0.6 * end),
        max(0.0, end - 0.05),
    ]


class DevTools:
    """The Chrome DevTools protocol over ``--remote-debugging-pipe`` (fds 3 and 4)."""

    def __init__(self, chromium: str, width: int, height: int) -> None:
        to_child_r, self._w = os.pipe()
        self._r, from_child_w = os.pipe()

        def fds() -> None:
            os.dup2(to_child_r, 3)
            os.dup2(from_child_w, 4)

        self.proc = subprocess.Popen(
            [
                chromium,
                "--headless=new",
                "--no-sandbox",
                "--remote-debugging-pipe",
                "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader",
                "--hide-scrollbars",
                f"--window-size={width},{height}",
                "about:blank",
            ],
            preexec_fn=fds,
            close_fds=False,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(to_child_r)
        os.close(from_child_w)
        self._buf = b""
        self._id = 0
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.call("Target.attachToTarget", targetId=target, flatten=True)[
            "sessionId"
        ]
        self.call(
            "Emulation.setDeviceMetricsOverride",
            width=width,
            height=height,
            deviceScaleFactor=1,
            mobile=False,
            session=True,
        )

    def call(self, method: str, session: bool = False, **params: Any) -> dict[str, Any]:
        self._id += 1
        msg: dict[str, Any] = {"id": self._id, "method": method, "params": params}
        if session:
            msg["sessionId"] = self.session
        os.write(self._w, json.dumps(msg).encode() + b"\0")
        while True:
            while b"\0" not in self._buf:
                data = os.read(self._r, 1 << 20)
                if not data:
                    raise RuntimeError(f"chromium closed the DevTools pipe during {method}")
                self._buf += data
            raw, self._buf = self._buf.split(b"\0", 1)
            reply = json.loads(raw)
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})

    def open(self, url: str, wait_s: float) -> None:
        self.call("Page.navigate", url=url, session=True)
        time.sleep(wait_s)

    def click(self, x: float, y: float) -> None:
        for kind in ("mouseMoved", "mousePressed", "mouseReleased"):
            self.call(
                "Input.dispatchMouseEvent",
                type=kind,
                x=x,
                y=y,
                button="left" if kind != "mouseMoved" else "none",
                clickCount=1 if kind != "mouseMoved" else 0,
                session=True,
            )
            time.sleep(0.3)

    def shot(self, out: Path) -> None:
        data = self.call("Page.captureScreenshot", format="png", session=True)["data"]
        out.write_bytes(base64.b64decode(data))

    def close(self) -> None:
        with contextlib.suppress(RuntimeError, OSError):
            self.call("Browser.close")
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._w)
        os.close(self._r)


def _tab_blueprint(path: Path, tab: str, out: Path) -> Path:
    """A copy of the recording's layout with another tab in front (a ``.rbl`` beside it)."""
    from lab import record

    root = record.layout("", record.hints_in(path), active_tab=tab)
    rbl = out / f"{path.stem}-{tab.replace(' ', '_')}.rbl"
    record.panels(root).save(record.APPLICATION_ID, rbl)
    return rbl


def _serve(
    files: list[Path], port: int, extra: list[Path]
) -> tuple[subprocess.Popen[bytes], int, int]:
    """The viewer as ``lab replay --web`` runs it, as a child (its pid is the server's)."""
    http = replay.choose_port(replay.DEFAULT_BIND, port, explicit=False, what="web viewer")
    grpc = replay.choose_port(
        replay.DEFAULT_BIND, replay.GRPC_PORT, explicit=False, what="gRPC", avoid=[http]
    )
    shown = files
    if len(files) == 2:
        merged = replay.compare_file(files[0], files[1])
        shown = [merged, merged.with_suffix(".rbl")]
    cmd = replay.viewer_command([*shown, *extra], web=True, port=http, grpc_port=grpc)
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 30
    while replay.port_free(replay.DEFAULT_BIND, http) and time.monotonic() < deadline:
        time.sleep(0.2)
    return proc, http, grpc


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", type=Path, nargs="+", metavar="FILE.rrd", help="one or two")
    ap.add_argument("--out", type=Path, default=Path("screenshots"))
    ap.add_argument("--at", type=float, nargs="+", metavar="S", help="moments (s of sim_time)")
    ap.add_argument("--size", default="1800x1000", help="window size WxH [1800x1000]")
    ap.add_argument("--wait", type=float, default=150.0, help="s to let the page load [150]")
    ap.add_argument("--settle", type=float, default=10.0, help="s to render a moment [10]")
    ap.add_argument("--port", type=int, default=9190, help="web viewer port [9190]")
    ap.add_argument("--tab", help="show this tab of the layout (e.g. 'learned twist')")
    args = ap.parse_args(argv)
    if not 1 <= len(args.files) <= 2:
        ap.error("give one recording, or two to compare")
    for f in args.files:
        check_recording(f)
    moments = args.at or default_moments(args.files[0])
    width, height = (int(v) for v in args.size.lower().split("x"))
    chromium = ensure_chromium()
    args.out.mkdir(parents=True, exist_ok=True)
    extra = []
    if args.tab:
        if len(args.files) != 1:
            ap.error("--tab works with one recording")
        extra = [_tab_blueprint(args.files[0], args.tab, args.out)]
    server, http, grpc = _serve(list(args.files), args.port, extra)
    browser = None
    try:
        browser = DevTools(chromium, width, height)
        stem = "-vs-".join(f.stem for f in args.files)
        if args.tab:
            stem += "-" + args.tab.replace(" ", "_")
        ranges = [time_range(f) for f in args.files]
        t0, t1 = min(r[0] for r in ranges), max(r[1] for r in ranges)
        url = f"http://127.0.0.1:{http}/?url=" + quote(
            f"rerun+http://127.0.0.1:{grpc}/proxy", safe=""
        )
        browser.open(url, args.wait)
        left, right = TIME_BAR_LEFT_PX, width - TIME_BAR_RIGHT_MARGIN_PX
        for t in moments:
            frac = min(1.0, max(0.0, (t - t0) / (t1 - t0))) if t1 > t0 else 0.0
            browser.click(left + frac * (right - left), height - TIME_BAR_FROM_BOTTOM_PX)
            time.sleep(args.settle)
            out = args.out / f"{stem}-t{t:07.3f}s.png"
            browser.shot(out)
            print(out)
    finally:
        if browser is not None:
            browser.close()
        server.send_signal(signal.SIGTERM)
        try:
            server.wait(timeout=10)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
