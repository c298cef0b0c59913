"""``lab replay``: open a recording, or two side by side, in the Rerun viewer, safely.

Why not the ``rerun`` console script: it is a Python wrapper that runs the viewer binary as its
child, so a SIGTERM to it leaves the viewer and its server running as an orphan. Here the ``lab``
process *becomes* the viewer (``os.execv`` of the binary): signals reach the process that serves,
nothing is left behind. The servers bind ``127.0.0.1`` unless ``--bind`` says otherwise (the
viewer's own default serves the recording to the whole network). A port in use is one line: the
default port moves to the next free one, a port the user asked for is bad input (exit 2).
``--web`` serves the web viewer (``--serve-web``) and prints its address rather than letting
the viewer start a browser itself (on a server that would be a stray child process).

Two recordings are compared in one viewer: their entities are copied under ``/a`` and ``/b`` of
one merged recording (coordinate frames renamed to match) with a blueprint that puts the two
layouts of :func:`lab.record.layout` side by side on one shared ``sim_time`` cursor, each built
from the layout hints its recording stores, every plot on the y range that covers both sides.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import socket
import sys
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from urllib.parse import quote

DEFAULT_BIND = "127.0.0.1"
#: The native viewer's server port and the web viewer's HTTP port (Rerun's defaults).
NATIVE_PORT = 9876
WEB_PORT = 9090
#: The gRPC port the web viewer streams the recording from.
GRPC_PORT = 9876
COMPARE_APPLICATION_ID = "screwlab-compare"
PREFIXES = ("a", "b")


class ReplayError(ValueError):
    """Bad input for ``lab replay`` (one line; the CLI exits 2)."""


def viewer_binary() -> Path:
    """The rerun-sdk's viewer binary itself (not its Python wrapper script)."""
    override = os.environ.get("RERUN_CLI_PATH")
    if override:
        return Path(override)
    spec = importlib.util.find_spec("rerun_cli")
    if spec is None or not spec.submodule_search_locations:
        raise ReplayError("the Rerun viewer is not installed (package rerun-sdk)")
    exe = Path(next(iter(spec.submodule_search_locations))) / "rerun"
    if sys.platform.startswith("win"):
        exe = exe.with_suffix(".exe")
    if not exe.exists():
        raise ReplayError(f"the Rerun viewer binary is missing: {exe}")
    return exe


def port_free(bind: str, port: int) -> bool:
    """True when a server could listen on ``bind:port`` now."""
    family = socket.AF_INET6 if ":" in bind else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((bind, port))
        except OSError:
            return False
    return True


def next_free_port(
    bind: str, port: int, *, avoid: Sequence[int] = (), tries: int = 200
) -> int | None:
    """The first free port above ``port`` (skipping ``avoid``), or None."""
    for p in range(port + 1, min(port + 1 + tries, 65536)):
        if p not in avoid and port_free(bind, p):
            return p
    return None


def choose_port(
    bind: str,
    port: int,
    *,
    explicit: bool,
    what: str,
    avoid: Sequence[int] = (),
    say: Callable[[str], None] | None = None,
) -> int:
    """``port`` when free; else the next free one (default port) or :class:`ReplayError`."""
    if not 0 < port < 65536:
        raise ReplayError(f"--port {port}: expected a port number from 1 to 65535")
    if port not in avoid and port_free(bind, port):
        return port
    nxt = next_free_port(bind, port, avoid=avoid)
    if explicit or nxt is None:
        hint = f"; the next free one is {nxt} (--port {nxt})" if nxt else "; no free port above it"
        raise ReplayError(f"--port {port}: {what} port {port} on {bind} is in use{hint}")
    (say or _stderr)(f"{what} port {port} on {bind} is in use; using {nxt}")
    return nxt


def _stderr(line: str) -> None:
    print(line, file=sys.stderr)


def has_display(env: Mapping[str, str] | None = None) -> bool:
    """Whether a native window can open (Linux needs X11 or Wayland; other systems always can)."""
    env = os.environ if env is None else env
    if not sys.platform.startswith("linux"):
        return True
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def _host(bind: str) -> str:
    if bind in ("0.0.0.0", "::", ""):
        return "127.0.0.1"
    return f"[{bind}]" if ":" in bind else bind


def web_url(bind: str, port: int, grpc_port: int) -> str:
    """The address to open in a browser for a web viewer served on ``port``."""
    host = _host(bind)
    return f"http://{host}:{port}/?url=" + quote(f"rerun+http://{host}:{grpc_port}/proxy", safe="")


def viewer_command(
    files: Sequence[str | Path],
    *,
    web: bool,
    bind: str = DEFAULT_BIND,
    port: int | None = None,
    grpc_port: int = GRPC_PORT,
) -> list[str]:
    """The viewer's command line: native (``--port``: its server) or web (``--port``: HTTP)."""
    cmd = [str(viewer_binary()), "--bind", bind]
    if web:
        cmd += ["--serve-web", "--port", str(grpc_port)]
        cmd += ["--web-viewer-port", str(WEB_PORT if port is None else port)]
    else:
        cmd += ["--port", str(NATIVE_PORT if port is None else port)]
    return cmd + [str(Path(f)) for f in files]


# -- comparing two recordings --------------------------------------------------------------------


def _prefixed_frames(batch, prefix: str):  # type: ignore[no-untyped-def]
    """``batch`` with every coordinate-frame name moved under ``prefix`` (entity frames too)."""
    import pyarrow as pa

    cols = []
    changed = False
    for f, col in zip(batch.schema, batch.columns, strict=True):
        meta = f.metadata or {}
        if meta.get(b"rerun:component_type") == b"rerun.components.TransformFrameId":
            values = [
                (f"tf#/{prefix}" + v[4:].rstrip("/") if v.startswith("tf#/") else f"{prefix}/{v}")
                if v is not None
                else None
                for v in col.values.to_pylist()
            ]
            col = pa.ListArray.from_arrays(
                col.offsets, pa.array(values, type=col.values.type), mask=col.is_null()
            )
            changed = True
        cols.append(col)
    return pa.RecordBatch.from_arrays(cols, schema=batch.schema) if changed else batch


def _prefixed_chunks(path: Path, prefix: str):  # type: ignore[no-untyped-def]
    from rerun.chunk import Chunk, RrdReader

    for chunk in RrdReader(path).stream():
        entity = chunk.entity_path
        if entity == "/__properties":
            continue  # one recording's name and start time; the merged file has its own
        target = f"/{prefix}" + ("" if entity == "/" else entity)
        batch = chunk.to_record_batch()
        new = _prefixed_frames(batch, prefix)
        if new is batch:
            yield chunk.with_entity_path(target)
        else:
            yield from (c.with_entity_path(target) for c in Chunk.from_record_batch(new))


def _title(path: Path) -> str:
    from lab.record import check_recording

    for rec in check_recording(path).recordings():
        name = getattr(rec, "recording_name", None) or getattr(rec, "name", None)
        if isinstance(name, str) and name:
            return name
    return path.stem


def compare_file(a: str | Path, b: str | Path, out_dir: str | Path | None = None) -> Path:
    """One recording with ``a`` under ``/a`` and ``b`` under ``/b``, beside a blueprint file.

    Returns the merged ``.rrd``; its blueprint is the same path with suffix ``.rbl``. Both are
    written atomically into ``out_dir`` (default: a per-user temporary directory), under a name
    taken from the two inputs' paths and sizes, so replaying the same pair again reuses them.
    """
    import rerun.blueprint as rrb
    from rerun.chunk import LazyChunkStream

    from lab import record

    pa_, pb_ = Path(a).resolve(), Path(b).resolve()
    key = hashlib.sha256(
        "|".join(f"{p}:{p.stat().st_size}:{p.stat().st_mtime_ns}" for p in (pa_, pb_)).encode()
    ).hexdigest()[:16]
    out = Path(out_dir) if out_dir is not None else _compare_dir()
    out.mkdir(parents=True, exist_ok=True)
    rrd, rbl = out / f"compare-{key}.rrd", out / f"compare-{key}.rbl"
    tmp_rrd = rrd.with_name(f".{rrd.name}.{os.getpid()}.tmp")
    tmp_rbl = rbl.with_name(f".{rbl.name}.{os.getpid()}.tmp")
    try:
        stream = LazyChunkStream.merge(
            *(
                LazyChunkStream.from_iter(_prefixed_chunks(p, pre))
                for p, pre in zip((pa_, pb_), PREFIXES, strict=True)
            )
        )
        stream.write_rrd(tmp_rrd, application_id=COMPARE_APPLICATION_ID, recording_id=key)
        ha, hb = record.hints_in(pa_), record.hints_in(pb_)
        sides = [
            record.layout(
                f"/{pre}", mine.sharing_ranges(theirs), title=f"{pre.upper()} {_title(p)}"
            )
            for p, pre, mine, theirs in ((pa_, "a", ha, hb), (pb_, "b", hb, ha))
        ]
        record.panels(rrb.Horizontal(*sides)).save(COMPARE_APPLICATION_ID, tmp_rbl)
        os.replace(tmp_rrd, rrd)
        os.replace(tmp_rbl, rbl)
    finally:
        for t in (tmp_rrd, tmp_rbl):
            if t.exists():
                t.unlink()
    return rrd


def _compare_dir() -> Path:
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    return Path(tempfile.gettempdir()) / f"screwlab-compare-{uid}"


# -- the command -----------------------------------------------------------------------------------


def replay(
    files: Sequence[str | Path],
    *,
    web: bool = False,
    bind: str = DEFAULT_BIND,
    port: int | None = None,
    env: Mapping[str, str] | None = None,
    exec_viewer: Callable[[str, list[str]], object] | None = None,
) -> int:
    """Check the recordings, then replace this process by the viewer (returns only in tests).

    One file is opened as it is; two are merged (:func:`compare_file`) and shown side by side.
    """
    from lab.record import check_recording

    if not 1 <= len(files) <= 2:
        raise ReplayError(f"expected one recording, or two to compare; got {len(files)}")
    for f in files:
        check_recording(f)
    if not web and not has_display(env):
        raise ReplayError(
            "no display for the native viewer (DISPLAY and WAYLAND_DISPLAY are unset); "
            "serve it to a browser instead: lab replay "
            + " ".join(str(f) for f in files)
            + " --web"
        )
    shown: list[Path] = [Path(f) for f in files]
    if len(files) == 2:
        merged = compare_file(files[0], files[1])
        shown = [merged, merged.with_suffix(".rbl")]
    explicit = port is not None
    if web:
        http = choose_port(bind, port or WEB_PORT, explicit=explicit, what="web viewer")
        grpc = choose_port(bind, GRPC_PORT, explicit=False, what="gRPC", avoid=[http])
        cmd = viewer_command(shown, web=True, bind=bind, port=http, grpc_port=grpc)
        print(f"serving {', '.join(map(str, files))}: open {web_url(bind, http, grpc)}", flush=True)
    else:
        native = choose_port(bind, port or NATIVE_PORT, explicit=explicit, what="viewer")
        cmd = viewer_command(shown, web=False, bind=bind, port=native)
    sys.stdout.flush()
    sys.stderr.flush()
    (exec_viewer or os.execv)(cmd[0], cmd)
    return 0
