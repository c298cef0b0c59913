"""Demonstration files: one file per demonstration in a directory, CSV or NPZ (format 1).

Why a documented plain format: users bring their own drag demonstrations from a real robot, so
the files must be easy to write by hand or from any logger, and loading must reject bad data at
the boundary with an error that names the file and the row.

Directory
    ``approach_00.csv``, ``approach_01.csv``, ..., ``twist_00.csv``, ... (or ``.npz``): the
    name gives the phase (``approach`` | ``twist``) and the index. Other files are ignored.
    At least one approach and two twist demonstrations are required.

CSV (``screwlab.demo/1``)
    Comment lines ``# key: value`` first, then one header row, then one row per sample::

        # format: screwlab.demo/1
        # scenario: bolt_m30_nylon
        # frame: base
        # phase: twist
        # index: 0
        # seed: 30
        # sample_period_s: 0.1
        t_s,x_m,y_m,z_m,qx,qy,qz,qw,roll_rad,pitch_rad,yaw_rad
        0.0,-0.6622,0.0449,0.3031,1.0,0.0,0.0,0.0,3.1415,0.0,0.0
        ...

    Required keys: ``format``, ``phase``, ``sample_period_s`` (s). Optional: ``scenario``,
    ``frame`` (only ``base``: the robot base frame, z up), ``seed``, ``index`` (must match the
    file name), anything else (kept as text in ``meta``).
    Required columns: ``t_s`` (s), ``x_m y_m z_m`` (TCP position, m), ``qx qy qz qw`` (TCP
    orientation, unit quaternion, scalar last). Optional convenience columns ``roll_rad
    pitch_rad yaw_rad`` (scipy extrinsic ``"xyz"``, unwrapped); when present they must agree
    with the quaternion. Numbers are written with Python's shortest exact repr, so a file
    round-trips bit for bit.

NPZ (``screwlab.demo/1``)
    Arrays ``t (n,)``, ``position (n, 3)``, ``quat_xyzw (n, 4)``, ``rpy (n, 3)`` (convenience)
    and ``header``: a 0-d string array holding the same keys as the CSV header as JSON. Loaded
    with ``allow_pickle=False``.

Checks on loading (each raises :class:`DemoFileError`, one line ``file: row N: key: got X;
expected Y``; for CSV the row is the line number in the file, for NPZ the 1-based sample
number; header problems name ``header.<key>``). Sizes first, before anything is allocated:
the file size (``MAX_FILE_BYTES``), the files per phase (``MAX_DEMOS``), the samples of a
demonstration (``MIN_SAMPLES`` to ``MAX_SAMPLES``, an NPZ member's declared shape is checked
before its data is read), its duration (samples x ``sample_period_s`` up to
``MAX_DURATION_S``), the samples of the whole set (``MAX_SET_SAMPLES``). Then the content:
missing keys or columns, numbers of the wrong type (strings, complex, booleans, pickled
objects in an NPZ), unparsable numbers, NaN/inf, time not strictly increasing, a sampling
interval more than ``PERIOD_TOLERANCE`` off the declared ``sample_period_s`` (at most
``MAX_PERIOD_S``: milliseconds are caught there), quaternions not of unit norm
(``QUAT_NORM_TOLERANCE``), positions beyond ``MAX_POSITION_M`` (millimetres written as
metres), phase or index in the header disagreeing with the file name, mixed sample periods,
and (with a scenario) a header naming another scenario, a sample period other than the
scenario's ``demonstrator.sample_period_s`` (the learner times the twist by it) or twist
demonstrations shorter than its ``learner.twist.length``. Time is shifted to start at 0.

Why these bounds: ``MIN_SAMPLES`` is the twist learner's own minimum; the upper ones keep
the learner within seconds (its GMM fit grows with the samples of the set, the approach
DMP's rollouts with the duration) while leaving five to ten times what the scripted
demonstrator makes with its defaults (about 45 approach and 10 x 93 twist samples at 0.1 s).

Writing (:func:`save_demos`) validates first, writes every file to a temporary file in the
target directory and renames it into place (``os.replace``), so no file is ever half-written
and on any error the existing files are untouched; after success, demonstration files of an
older set that the new set does not overwrite are removed, so a directory holds one set.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from scipy.spatial.transform import Rotation

from lab.demo.data import PHASES, Demonstration, DemoSet
from lab.demo.npz_reader import NpzArchive, NpzError
from lab.learner_needs import MIN_DEMO_SAMPLES
from lab.scenario import Demonstrator, Scenario

FORMAT = "screwlab.demo/1"
REQUIRED_COLUMNS = ("t_s", "x_m", "y_m", "z_m", "qx", "qy", "qz", "qw")
RPY_COLUMNS = ("roll_rad", "pitch_rad", "yaw_rad")
COLUMNS = REQUIRED_COLUMNS + RPY_COLUMNS
#: Each sampling interval must lie within this fraction of the declared sample period.
PERIOD_TOLERANCE = 0.25
#: Allowed deviation of a quaternion's norm from 1.
QUAT_NORM_TOLERANCE = 1e-3
#: Farther than this from the robot base (m) is a unit error (the iiwa 7 reaches 0.8 m).
MAX_POSITION_M = 3.0
#: The convenience angles must give the quaternion's rotation to within this (rad).
RPY_TOLERANCE_RAD = 1e-6
#: Fewest samples per demonstration: what the twist learner needs (one number for both).
MIN_SAMPLES = MIN_DEMO_SAMPLES
MIN_TWIST_DEMOS = 2


def _schema_max(name: str) -> Any:
    """The scenario schema's upper bound of ``demonstrator.<name>`` (one source of truth)."""
    bounds = [m.le for m in Demonstrator.model_fields[name].metadata if hasattr(m, "le")]
    return bounds[0]


#: Longest sample period (s): the scenario schema's bound (a larger one is milliseconds).
MAX_PERIOD_S: float = float(_schema_max("sample_period_s"))
#: Most files per phase: the scenario schema's bound on approach_count and twist_count.
MAX_DEMOS: int = int(min(_schema_max("approach_count"), _schema_max("twist_count")))
#: Most samples per demonstration (100 s at 10 Hz; the scripted ones have 40 to 100). The
#: learner's GMM fit of ten 1000-sample twists takes about 3 s.
MAX_SAMPLES = 1000
#: Longest demonstration (s): the approach DMP's six rollouts run 4.6 times this at 1 ms
#: steps (about 3 s for a minute); the scripted approach lasts 4 to 5 s, the twist 7.5 to 9.3.
MAX_DURATION_S = 60.0
#: Most samples of a whole set: the GMM fit's cost grows with them (5000: 2 to 4 s).
MAX_SET_SAMPLES = 5000
#: Largest file (bytes): a full-length CSV with generous number widths, plus its header.
MAX_FILE_BYTES = 1024 * (MAX_SAMPLES + 64)
#: Longest NPZ JSON header (characters).
MAX_HEADER_CHARS = 65536
#: Longest value shown in an error message (characters).
SHOW_CHARS = 60
FILE_PATTERN = re.compile(r"^(approach|twist)_(\d+)\.(csv|npz)$")
#: Header keys with a type other than text.
_INT_KEYS = ("index", "seed")
_FLOAT_KEYS = ("sample_period_s",)
_TEXT_KEYS = ("format", "phase", "scenario", "frame")
#: Array name in an NPZ -> its number of columns.
_NPZ_ARRAYS = {
    "t": 1,
    "position": 3,
    "quat_xyzw": 4,
    "rpy": 3,
}

Fmt = Literal["csv", "npz"]


class DemoFileError(ValueError):
    """Bad demonstration file: ``file: row N: problem`` (row omitted when not row-specific)."""

    def __init__(self, file: str | Path, row: int | None, problem: str) -> None:
        self.file = str(file)
        self.row = row
        self.problem = problem
        where = f"{self.file}: row {row}" if row is not None else self.file
        super().__init__(f"{where}: {problem}")

    def __reduce__(self) -> tuple:
        return type(self), (self.file, self.row, self.problem)


def _show(value: Any, limit: int = SHOW_CHARS) -> str:
    """``repr`` of a value, cut to ``limit`` characters (one line: repr escapes newlines)."""
    text = value if isinstance(value, _Shown) else "null" if value is None else repr(value)
    if isinstance(value, float) and math.isfinite(value):
        text = f"{value:.6g}"
    if len(text) > limit:
        text = f"{text[: limit - 20]}... ({len(text)} chars)"
    return str(text)


class _Shown(str):
    """Text already formatted for a message (not repr'd again)."""


def _bad(path: Path, row: int | None, key: str, got: Any, expected: str) -> DemoFileError:
    """The one error form: ``key: got X; expected Y`` (X shortened)."""
    return DemoFileError(path, row, f"{key}: got {_show(got)}; expected {expected}")


# --------------------------------------------------------------------------------------------
# Writing


def file_name(phase: str, index: int, fmt: Fmt) -> str:
    return f"{phase}_{index:02d}.{fmt}"


def _header(demo: Demonstration) -> dict[str, Any]:
    head: dict[str, Any] = {"format": FORMAT, "phase": demo.phase}
    head.update(demo.meta)
    return head


def _header_value(v: Any) -> str:
    text = repr(v) if isinstance(v, float) else str(v)
    if "\n" in text:
        raise ValueError(f"metadata value {text!r} spans lines")
    return text


def _csv_text(demo: Demonstration) -> str:
    lines = [f"# {k}: {_header_value(v)}" for k, v in _header(demo).items()]
    lines.append(",".join(COLUMNS))
    table = np.hstack([demo.t[:, None], demo.position, demo.quat_xyzw, demo.rpy()])
    lines.extend(",".join(repr(x) for x in row) for row in table.tolist())
    return "\n".join(lines) + "\n"


def _write_npz(f: Any, demo: Demonstration) -> None:
    np.savez(
        f,
        t=demo.t,
        position=demo.position,
        quat_xyzw=demo.quat_xyzw,
        rpy=demo.rpy(),
        header=np.array(json.dumps(_header(demo))),
    )


def save_demos(
    demos: DemoSet, out_dir: str | Path, scenario: Scenario | None = None, fmt: Fmt = "csv"
) -> list[Path]:
    """Write one file per demonstration into ``out_dir`` (created if missing), atomically.

    ``scenario`` (optional) fills in ``meta["scenario"]`` where a demonstration lacks it and
    must agree where it has it. Returns the paths written, approach first. Raises
    :class:`DemoFileError` (nothing written) for a set the loader would refuse.
    """
    if fmt not in ("csv", "npz"):
        raise ValueError(f"fmt must be 'csv' or 'npz', got {fmt!r}")
    out = Path(out_dir)
    planned: list[tuple[Path, Demonstration]] = []
    for demo in demos.all():
        meta = dict(demo.meta)
        if scenario is not None and meta.setdefault("scenario", scenario.name) != scenario.name:
            raise ValueError(
                f"{demo.phase} demonstration {meta.get('index')} is of scenario "
                f"{meta['scenario']!r}, not {scenario.name!r}"
            )
        meta.setdefault("frame", "base")
        if "index" not in meta:
            raise ValueError(f"{demo.phase} demonstration without meta['index']")
        demo = Demonstration(demo.t, demo.position, demo.quat_xyzw, demo.phase, meta)
        path = out / file_name(demo.phase, int(meta["index"]), fmt)
        # Never write what could not be loaded back.
        _check_size(path, len(demo), demo.sample_period_s)
        _validate_arrays(path, demo.t, demo.position, demo.quat_xyzw, None, demo.sample_period_s)
        planned.append((path, demo))
    if len({p for p, _ in planned}) != len(planned):
        raise ValueError("two demonstrations of one phase share an index")
    _check_set_size(out, [(p, len(d)) for p, d in planned])
    out.mkdir(parents=True, exist_ok=True)
    temps: list[Path] = []
    try:
        for path, demo in planned:
            fd, tmp = tempfile.mkstemp(dir=out, prefix=f".{path.name}.", suffix=".tmp")
            temps.append(Path(tmp))
            with os.fdopen(fd, "w" if fmt == "csv" else "wb") as f:
                if fmt == "csv":
                    f.write(_csv_text(demo))
                else:
                    _write_npz(f, demo)
        for tmp, (path, _) in zip(temps, planned, strict=True):
            os.replace(tmp, path)
    except BaseException:
        for tmp in temps:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
        raise
    written = {p for p, _ in planned}
    for old in out.iterdir():
        if FILE_PATTERN.match(old.name) and old not in written:
            old.unlink()
    return [p for p, _ in planned]


# --------------------------------------------------------------------------------------------
# Bounds (checked before the data they bound is read)


def _check_size(path: Path, n: int, period: float) -> None:
    """Samples and duration of one demonstration within what the learner handles."""
    if n > MAX_SAMPLES:
        raise _bad(path, None, "samples", _Shown(str(n)), f"at most {MAX_SAMPLES}")
    if n < MIN_SAMPLES:
        raise _bad(
            path, None, "samples", _Shown(str(n)), f"at least {MIN_SAMPLES} (the twist learner's)"
        )
    duration = (n - 1) * period
    if duration > MAX_DURATION_S:
        raise _bad(
            path,
            None,
            "duration",
            _Shown(f"{duration:.6g} s ({n} samples x {period:g} s)"),
            f"at most {MAX_DURATION_S:g} s",
        )


def _check_set_size(where: Path, sizes: Sequence[tuple[Path, int]]) -> None:
    total = sum(n for _, n in sizes)
    if total > MAX_SET_SAMPLES:
        raise _bad(
            where,
            None,
            "samples",
            _Shown(f"{total} in {len(sizes)} files"),
            f"at most {MAX_SET_SAMPLES} in a set",
        )


def _check_file_size(path: Path) -> None:
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise _bad(
            path, None, "file", _Shown(f"an unreadable file ({exc.strerror})"), "a file"
        ) from None
    if size > MAX_FILE_BYTES:
        raise _bad(path, None, "file size", _Shown(f"{size} bytes"), f"at most {MAX_FILE_BYTES}")


# --------------------------------------------------------------------------------------------
# Header values


def _parse_header_value(
    path: Path, row: int | None, key: str, value: Any, text: bool = True
) -> Any:
    """A header value of its key's type: ``text`` (CSV) is parsed, JSON values (NPZ) must
    have the type already (``"index": "5"`` is an error, not 5)."""
    where = f"header.{key}"
    if not text and key in _INT_KEYS + _FLOAT_KEYS and isinstance(value, str):
        raise _bad(path, row, where, value, "a number, not text")
    text = isinstance(value, str)
    if key in _INT_KEYS:
        if text:
            with contextlib.suppress(ValueError):
                return int(value.strip())
        elif isinstance(value, int) and not isinstance(value, bool):
            return value
        raise _bad(path, row, where, value, "an integer")
    if key in _FLOAT_KEYS:
        v: float | None = None
        if text:
            with contextlib.suppress(ValueError):
                v = float(value)
        elif isinstance(value, int | float) and not isinstance(value, bool):
            v = float(value)
        if v is None or not math.isfinite(v) or v <= 0:
            raise _bad(path, row, where, value, "a positive number (s)")
        if v > MAX_PERIOD_S:
            raise _bad(path, row, where, value, f"at most {MAX_PERIOD_S:g} s (milliseconds?)")
        return v
    if key in _TEXT_KEYS and not text:
        raise _bad(path, row, where, value, "text")
    return value


def _check_header(path: Path, header: dict[str, Any], phase: str, index: int) -> None:
    required = {
        "format": repr(FORMAT),
        "phase": f"{phase!r} (the file name's phase)",
        "sample_period_s": "a positive number (s)",
    }
    for key, expected in required.items():
        if key not in header:
            raise _bad(path, None, f"header.{key}", _Shown("nothing"), expected)
    if header["format"] != FORMAT:
        raise _bad(path, None, "header.format", header["format"], repr(FORMAT))
    if header["phase"] != phase:
        expected = f"{phase!r} (the file name's phase)"
        raise _bad(path, None, "header.phase", header["phase"], expected)
    if "index" in header and header["index"] != index:
        raise _bad(path, None, "header.index", header["index"], f"{index} (the file name's index)")
    if header.get("frame", "base") != "base":
        raise _bad(path, None, "header.frame", header["frame"], "'base' (the robot base frame)")


# --------------------------------------------------------------------------------------------
# CSV


def _csv_lines(path: Path) -> list[str]:
    _check_file_size(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise _bad(
            path, None, "file", _Shown(f"an unreadable file ({exc.strerror})"), "a file"
        ) from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise _bad(
            path,
            None,
            "file",
            _Shown(f"a byte {data[exc.start]:#04x} at offset {exc.start}"),
            "UTF-8 text",
        ) from None
    return [s.rstrip("\r") for s in text.split("\n")]


def _read_csv(path: Path) -> tuple[dict[str, Any], np.ndarray, dict[str, int], list[int]]:
    """Header dict, (n, k) table, column -> index, and the file line number of each row."""
    lines = _csv_lines(path)
    header: dict[str, Any] = {}
    i = 0
    while i < len(lines) and (lines[i].startswith("#") or not lines[i].strip()):
        text = lines[i].lstrip("#").strip()
        if text:
            key, sep, value = text.partition(":")
            key = key.strip()
            if not sep or not key:
                raise _bad(path, i + 1, "header", lines[i], "a '# key: value' line")
            if key in header:
                raise _bad(path, i + 1, f"header.{key}", value.strip(), "each key once")
            header[key] = _parse_header_value(path, i + 1, key, value.strip())
        i += 1
    if i == len(lines):
        raise _bad(path, None, "columns", _Shown("no header row"), ",".join(COLUMNS))
    names = [c.strip() for c in lines[i].split(",")]
    columns: dict[str, int] = {}
    for k, c in enumerate(names):
        if c in columns:
            raise _bad(path, i + 1, "columns", c, "each column once")
        columns[c] = k
    missing = [c for c in REQUIRED_COLUMNS if c not in columns]
    if missing:
        raise _bad(path, i + 1, "columns", lines[i], f"{','.join(missing)} among them")
    data = [j for j in range(i + 1, len(lines)) if lines[j].strip()]
    period = header.get("sample_period_s")
    _check_size(path, len(data), period if isinstance(period, float) else 0.0)
    rows: list[list[float]] = []
    for j in data:
        cells = lines[j].split(",")
        if len(cells) != len(names):
            got = _Shown(f"{len(cells)} values")
            raise _bad(path, j + 1, "row", got, f"{len(names)} ({','.join(names)})")
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            k = next(k for k, c in enumerate(cells) if not _is_float(c))
            raise _bad(path, j + 1, names[k], cells[k].strip(), "a number") from None
    table = np.array(rows, dtype=float).reshape(len(rows), len(names))
    return header, table, columns, [j + 1 for j in data]


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


# --------------------------------------------------------------------------------------------
# NPZ


def _npz_header(path: Path, z: NpzArchive) -> dict[str, Any]:
    head = z.header("header")
    if head.dtype.kind not in "US" or head.shape != ():
        got = _Shown(f"dtype {head.dtype}, shape {head.shape}")
        raise _bad(path, None, "header", got, "a 0-d string array (JSON)")
    limit = MAX_HEADER_CHARS * (4 if head.dtype.kind == "U" else 1)
    raw = z.read("header", max_bytes=limit)
    try:
        text = raw.item() if raw.dtype.kind == "U" else raw.item().decode("utf-8")
        doc = json.loads(text)
    except (ValueError, RecursionError) as exc:
        why = "nested too deep" if isinstance(exc, RecursionError) else str(exc)[:40]
        raise _bad(
            path, None, "header", _Shown(f"invalid JSON ({why})"), "a JSON mapping"
        ) from None
    if not isinstance(doc, dict):
        raise _bad(path, None, "header", _Shown(f"a JSON {type(doc).__name__}"), "a JSON mapping")
    return {k: _parse_header_value(path, None, k, v, text=False) for k, v in doc.items()}


def _npz_shapes(path: Path, z: NpzArchive, names: Sequence[str], period: float) -> int:
    """The sample count, after checking every array's declared dtype and shape."""
    t = z.header("t")
    if len(t.shape) != 1:
        raise _bad(path, None, "t", _Shown(f"shape {t.shape}"), "(n,): one time per sample")
    n = t.shape[0]
    _check_size(path, n, period)
    for name in names:
        head = t if name == "t" else z.header(name)
        if head.dtype.kind not in "fiu" or head.dtype.itemsize > 16:
            got = _Shown(f"dtype {head.dtype}")
            raise _bad(path, None, name, got, "real numbers (float or integer)")
        shape = (n,) if name == "t" else (n, _NPZ_ARRAYS[name])
        if head.shape != shape:
            got = _Shown(f"shape {head.shape}")
            raise _bad(path, None, name, got, f"{shape} (n = {n} samples, as t)")
    return n


def _read_npz(
    path: Path, phase: str, index: int
) -> tuple[dict[str, Any], np.ndarray, np.ndarray, np.ndarray, Any]:
    _check_file_size(path)
    try:
        with NpzArchive(path) as z:
            missing = [k for k in ("t", "position", "quat_xyzw", "header") if k not in z.names]
            if missing:
                raise _bad(
                    path,
                    None,
                    "arrays",
                    _Shown(", ".join(z.names) or "none"),
                    f"{', '.join(missing)} among them",
                )
            header = _npz_header(path, z)
            _check_header(path, header, phase, index)
            names = [k for k in _NPZ_ARRAYS if k in z.names]
            n = _npz_shapes(path, z, names, header["sample_period_s"])
            arrays = {k: z.read(k, max_bytes=16 * n * _NPZ_ARRAYS[k]).astype(float) for k in names}
    except NpzError as exc:
        raise _bad(path, None, exc.key, _Shown(exc.got), exc.expected) from None
    except OSError as exc:
        raise _bad(
            path, None, "file", _Shown(f"an unreadable file ({exc.strerror})"), "a file"
        ) from None
    t = arrays["t"]
    return header, t, arrays["position"], arrays["quat_xyzw"], arrays.get("rpy")


# --------------------------------------------------------------------------------------------
# Validation shared by both formats and by saving


def _validate_arrays(
    path: Path,
    t: np.ndarray,
    position: np.ndarray,
    quat: np.ndarray,
    rpy: np.ndarray | None,
    period: float,
    rows: Sequence[int] | None = None,
) -> None:
    """The per-sample checks; ``rows[i]`` is how sample i is named in an error."""
    with np.errstate(all="ignore"):
        _validate(path, t, position, quat, rpy, period, rows)


def _validate(
    path: Path,
    t: np.ndarray,
    position: np.ndarray,
    quat: np.ndarray,
    rpy: np.ndarray | None,
    period: float,
    rows: Sequence[int] | None,
) -> None:
    """The checks in order, the first failing one raises (naming file, row and column)."""

    def row(i: int) -> int:
        return rows[i] if rows is not None else i + 1

    _check_finite(path, row, t, position, quat, rpy)
    _check_times(path, row, t, period)
    _check_positions(path, row, position)
    _check_quaternions(path, row, quat)
    if rpy is not None:
        _check_rpy(path, row, quat, rpy)


def _check_finite(
    path: Path,
    row: Callable[[int], int],
    t: np.ndarray,
    position: np.ndarray,
    quat: np.ndarray,
    rpy: np.ndarray | None,
) -> None:
    """Every value a finite number."""
    names = COLUMNS if rpy is not None else REQUIRED_COLUMNS
    table = np.hstack([t[:, None], position, quat] + ([rpy] if rpy is not None else []))
    finite = np.isfinite(table)
    if not finite.all():
        i, k = (int(v[0]) for v in np.nonzero(~finite))
        raise _bad(path, row(i), names[k], float(table[i, k]), "a finite number")


def _check_times(path: Path, row: Callable[[int], int], t: np.ndarray, period: float) -> None:
    """Increasing times, ``period`` apart within the tolerance."""
    dt = np.diff(t)
    if (dt <= 0).any():
        i = int(np.argmax(dt <= 0)) + 1
        got = _Shown(f"{float(t[i])!r} s after {float(t[i - 1])!r} s")
        raise _bad(path, row(i), "t_s", got, "increasing times")
    off = np.abs(dt - period) > PERIOD_TOLERANCE * period
    if off.any():
        i = int(np.argmax(off)) + 1
        raise _bad(
            path,
            row(i),
            "t_s",
            _Shown(f"a sampling interval of {dt[i - 1]:.4g} s"),
            f"sample_period_s {period:g} s within {PERIOD_TOLERANCE:.0%} (milliseconds?)",
        )


def _check_positions(path: Path, row: Callable[[int], int], position: np.ndarray) -> None:
    """Positions within reach of the base (metres, not millimetres)."""
    dist = np.linalg.norm(position, axis=1)
    far = ~(dist <= MAX_POSITION_M)
    if far.any():
        i = int(np.argmax(far))
        raise _bad(
            path,
            row(i),
            "x_m,y_m,z_m",
            _Shown(f"a point {dist[i]:.4g} m from the base"),
            f"at most {MAX_POSITION_M:g} m: positions in metres, not millimetres",
        )


def _check_quaternions(path: Path, row: Callable[[int], int], quat: np.ndarray) -> None:
    """Unit quaternions within the tolerance."""
    norm = np.linalg.norm(quat, axis=1)
    nonunit = ~(np.abs(norm - 1.0) <= QUAT_NORM_TOLERANCE)
    if nonunit.any():
        i = int(np.argmax(nonunit))
        raise _bad(
            path,
            row(i),
            "qx,qy,qz,qw",
            _Shown(f"norm {norm[i]:.6g}"),
            f"a unit quaternion, xyzw (norm 1 within {QUAT_NORM_TOLERANCE:g})",
        )


def _check_rpy(path: Path, row: Callable[[int], int], quat: np.ndarray, rpy: np.ndarray) -> None:
    """The optional roll/pitch/yaw columns agree with the quaternion."""
    diff = (Rotation.from_euler("xyz", rpy) * Rotation.from_quat(quat).inv()).magnitude()
    wrong = ~(diff <= RPY_TOLERANCE_RAD)
    if wrong.any():
        i = int(np.argmax(wrong))
        raise _bad(
            path,
            row(i),
            "roll_rad,pitch_rad,yaw_rad",
            _Shown(f"angles {diff[i]:.3g} rad off the quaternion"),
            f"agreement within {RPY_TOLERANCE_RAD:g} rad (scipy extrinsic 'xyz'), "
            "or drop these columns",
        )


# --------------------------------------------------------------------------------------------
# Loading


def load_demo_file(path: str | Path) -> Demonstration:
    """Load and validate one ``approach_NN`` / ``twist_NN`` file (``.csv`` or ``.npz``)."""
    path = Path(path)
    m = FILE_PATTERN.match(path.name)
    if m is None:
        raise _bad(path, None, "file name", path.name, "approach_NN.csv|npz or twist_NN.csv|npz")
    phase, index, ext = m.group(1), int(m.group(2)), m.group(3)
    rows: list[int] | None
    if ext == "csv":
        header, table, col, rows = _read_csv(path)
        _check_header(path, header, phase, index)
        t = table[:, col["t_s"]]
        position = table[:, [col["x_m"], col["y_m"], col["z_m"]]]
        quat = table[:, [col["qx"], col["qy"], col["qz"], col["qw"]]]
        have_rpy = all(c in col for c in RPY_COLUMNS)
        rpy = table[:, [col[c] for c in RPY_COLUMNS]] if have_rpy else None
    else:
        header, t, position, quat, rpy = _read_npz(path, phase, index)
        rows = None
    period = float(header["sample_period_s"])
    _check_size(path, len(t), period)
    _validate_arrays(path, t, position, quat, rpy, period, rows)
    meta = {k: v for k, v in header.items() if k not in ("format", "phase")}
    meta.setdefault("frame", "base")
    meta.setdefault("index", index)
    return Demonstration(t=t - t[0], position=position, quat_xyzw=quat, phase=phase, meta=meta)


def _demo_files(d: Path) -> dict[tuple[str, int], Path]:
    """The set's files by (phase, index), counted before any is opened."""
    found: dict[tuple[str, int], Path] = {}
    for f in sorted(d.iterdir()):
        m = FILE_PATTERN.match(f.name)
        if m is None:
            continue
        key = (m.group(1), int(m.group(2)))
        if key in found:
            raise _bad(
                f,
                None,
                "file",
                _Shown(f"a second {key[0]} {key[1]} next to {found[key].name}"),
                "one file per phase and index",
            )
        found[key] = f
    for phase in PHASES:
        count = sum(1 for p, _ in found if p == phase)
        if count > MAX_DEMOS:
            raise _bad(d, None, f"{phase} files", _Shown(str(count)), f"at most {MAX_DEMOS}")
    return found


def load_demos(path_dir: str | Path, scenario: Scenario | None = None) -> DemoSet:
    """Load, validate and order a directory of demonstration files.

    Raises :class:`DemoFileError` for any bad file or an incomplete set (no approach, fewer
    than ``MIN_TWIST_DEMOS`` twist demonstrations, mixed sample periods, a scenario mismatch).
    """
    d = Path(path_dir)
    if not d.is_dir():
        raise _bad(d, None, "directory", _Shown("no directory"), "a directory of demonstrations")
    found = _demo_files(d)
    demos: dict[tuple[str, int], Demonstration] = {}
    first: tuple[Path, float] | None = None
    for key, f in sorted(found.items()):  # a bad file is named before a set's gaps
        demo = demos[key] = load_demo_file(f)
        _check_against_set(f, demo, first, scenario)
        if first is None:
            first = (f, demo.sample_period_s)
        _check_set_size(d, [(found[k], len(v)) for k, v in demos.items()])
    if not any(p == "approach" for p, _ in found):
        got = _Shown("no approach demonstration file")
        raise _bad(d, None, "approach", got, "approach_00.csv or approach_00.npz")
    n_twist = sum(1 for p, _ in found if p == "twist")
    if n_twist < MIN_TWIST_DEMOS:
        raise _bad(d, None, "twist files", _Shown(str(n_twist)), f"at least {MIN_TWIST_DEMOS}")
    approach = tuple(v for (p, _), v in demos.items() if p == "approach")
    twist = tuple(v for (p, _), v in demos.items() if p == "twist")
    return DemoSet(approach=approach, twist=twist)


def _check_against_set(
    f: Path, demo: Demonstration, first: tuple[Path, float] | None, scenario: Scenario | None
) -> None:
    """What one file must share with the set and the scenario it is loaded for."""
    period = demo.sample_period_s
    if scenario is not None:
        name = demo.meta.get("scenario")
        if name is not None and name != scenario.name:
            raise _bad(f, None, "header.scenario", name, f"{scenario.name!r} (the scenario run)")
        expected = scenario.demonstrator.sample_period_s
        if period != expected:
            raise _bad(
                f,
                None,
                "header.sample_period_s",
                period,
                f"{expected:g} s, the scenario's demonstrator.sample_period_s (it times the twist)",
            )
    if first is not None and period != first[1]:
        raise _bad(f, None, "header.sample_period_s", period, f"{first[1]:g} s as {first[0].name}")
    if scenario is None:
        return
    length = scenario.learner.twist.length
    if demo.phase == "twist" and length is not None and len(demo) < length:
        raise _bad(
            f,
            None,
            "samples",
            _Shown(str(len(demo))),
            f"at least {length}, the scenario's learner.twist.length",
        )
