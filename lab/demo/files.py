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

Checks on loading (each raises :class:`DemoFileError` naming file and row; for CSV the row is
the line number in the file, for NPZ the 1-based sample number): missing keys or columns,
unparsable numbers, NaN/inf, time not strictly increasing, a sampling interval more than
``PERIOD_TOLERANCE`` off the declared ``sample_period_s``, quaternions not of unit norm
(``QUAT_NORM_TOLERANCE``), positions beyond ``MAX_POSITION_M`` (millimetres written as metres),
fewer than ``MIN_SAMPLES`` samples, phase or index in the header disagreeing with the file
name, mixed sample periods, and (with a scenario) a header naming another scenario.
Time is shifted to start at 0.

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
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from scipy.spatial.transform import Rotation

from lab.demo.data import PHASES, Demonstration, DemoSet
from lab.scenario import Scenario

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
MIN_SAMPLES = 5
MIN_TWIST_DEMOS = 2
FILE_PATTERN = re.compile(r"^(approach|twist)_(\d+)\.(csv|npz)$")
#: Header keys with a type other than text.
_INT_KEYS = ("index", "seed")
_FLOAT_KEYS = ("sample_period_s",)

Fmt = Literal["csv", "npz"]


class DemoFileError(ValueError):
    """Bad demonstration file: ``file: row N: problem`` (row omitted when not row-specific)."""

    def __init__(self, file: str | Path, row: int | None, problem: str) -> None:
        self.file = str(file)
        self.row = row
        self.problem = problem
        where = f"{self.file}: row {row}" if row is not None else self.file
        super().__init__(f"{where}: {problem}")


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
    must agree where it has it. Returns the paths written, approach first.
    """
    if fmt not in ("csv", "npz"):
        raise ValueError(f"fmt must be 'csv' or 'npz', got {fmt!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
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
        _validate_arrays(path, demo.t, demo.position, demo.quat_xyzw, None, demo.sample_period_s)
        planned.append((path, demo))
    if len({p for p, _ in planned}) != len(planned):
        raise ValueError("two demonstrations of one phase share an index")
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
# Reading


def _parse_header_value(path: Path, row: int | None, key: str, text: str) -> Any:
    try:
        if key in _INT_KEYS:
            return None if text in ("none", "None", "") else int(text)
        if key in _FLOAT_KEYS:
            v = float(text)
            if not math.isfinite(v) or v <= 0:
                raise ValueError
            return v
    except ValueError:
        kind = "an integer" if key in _INT_KEYS else "a positive number (s)"
        raise DemoFileError(path, row, f"header '{key}' is {text!r}; expected {kind}") from None
    return text


def _read_csv(path: Path) -> tuple[dict[str, Any], np.ndarray, dict[str, int], list[int]]:
    """Header dict, (n, k) table, column -> index, and the file line number of each row."""
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise DemoFileError(path, None, f"cannot read file ({exc})") from exc
    header: dict[str, Any] = {}
    i = 0
    while i < len(lines) and (lines[i].startswith("#") or not lines[i].strip()):
        text = lines[i].lstrip("#").strip()
        if text:
            key, sep, value = text.partition(":")
            if not sep:
                raise DemoFileError(path, i + 1, f"comment {lines[i]!r} is not '# key: value'")
            key = key.strip()
            header[key] = _parse_header_value(path, i + 1, key, value.strip())
        i += 1
    if i == len(lines):
        raise DemoFileError(path, None, f"no column header row (expected {','.join(COLUMNS)})")
    names = [c.strip() for c in lines[i].split(",")]
    columns = {c: k for k, c in enumerate(names)}
    missing = [c for c in REQUIRED_COLUMNS if c not in columns]
    if missing:
        raise DemoFileError(path, i + 1, f"missing column(s) {', '.join(missing)}")
    rows: list[list[float]] = []
    line_numbers: list[int] = []
    for j in range(i + 1, len(lines)):
        if not lines[j].strip():
            continue
        cells = lines[j].split(",")
        if len(cells) != len(names):
            raise DemoFileError(path, j + 1, f"{len(cells)} values, expected {len(names)}")
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            bad = next(c for c in cells if not _is_float(c))
            raise DemoFileError(path, j + 1, f"value {bad.strip()!r} is not a number") from None
        line_numbers.append(j + 1)
    table = np.array(rows, dtype=float).reshape(len(rows), len(names))
    return header, table, columns, line_numbers


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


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
    n = t.shape[0]

    def row(i: int) -> int:
        return rows[i] if rows is not None else i + 1

    if n < MIN_SAMPLES:
        raise DemoFileError(path, None, f"{n} samples; at least {MIN_SAMPLES} are needed")
    table = np.hstack([t[:, None], position, quat] + ([rpy] if rpy is not None else []))
    bad = ~np.isfinite(table).all(axis=1)
    if bad.any():
        raise DemoFileError(path, row(int(np.argmax(bad))), "NaN or infinite value")
    dt = np.diff(t)
    if (dt <= 0).any():
        i = int(np.argmax(dt <= 0)) + 1
        raise DemoFileError(
            path, row(i), f"time not increasing ({float(t[i - 1])!r} s then {float(t[i])!r} s)"
        )
    off = np.abs(dt - period) > PERIOD_TOLERANCE * period
    if off.any():
        i = int(np.argmax(off)) + 1
        raise DemoFileError(
            path,
            row(i),
            f"sampling interval {dt[i - 1]:.4g} s is far from the declared sample_period_s "
            f"{period:g} s (tolerance {PERIOD_TOLERANCE:.0%})",
        )
    dist = np.linalg.norm(position, axis=1)
    far = dist > MAX_POSITION_M
    if far.any():
        i = int(np.argmax(far))
        raise DemoFileError(
            path,
            row(i),
            f"position {dist[i]:.4g} m from the base; positions must be in metres (millimetres?)",
        )
    norm = np.linalg.norm(quat, axis=1)
    nonunit = np.abs(norm - 1.0) > QUAT_NORM_TOLERANCE
    if nonunit.any():
        i = int(np.argmax(nonunit))
        raise DemoFileError(
            path, row(i), f"quaternion norm {norm[i]:.6g}; expected a unit quaternion (xyzw)"
        )
    if rpy is not None:
        diff = (Rotation.from_euler("xyz", rpy) * Rotation.from_quat(quat).inv()).magnitude()
        wrong = diff > RPY_TOLERANCE_RAD
        if wrong.any():
            i = int(np.argmax(wrong))
            raise DemoFileError(
                path,
                row(i),
                f"roll/pitch/yaw disagree with the quaternion by {diff[i]:.3g} rad "
                "(convention: scipy extrinsic 'xyz', rad); fix or drop these columns",
            )


def _check_header(path: Path, header: dict[str, Any], phase: str, index: int) -> None:
    for key in ("format", "phase", "sample_period_s"):
        if key not in header:
            raise DemoFileError(path, None, f"header key '{key}' is missing")
    if header["format"] != FORMAT:
        raise DemoFileError(path, None, f"format {header['format']!r}; expected {FORMAT!r}")
    if header["phase"] not in PHASES:
        raise DemoFileError(path, None, f"phase {header['phase']!r}; expected one of {PHASES}")
    if header["phase"] != phase:
        raise DemoFileError(
            path, None, f"phase mismatch: header says {header['phase']!r}, file name {phase!r}"
        )
    if header.get("index") is not None and header["index"] != index:
        raise DemoFileError(
            path, None, f"index mismatch: header says {header['index']}, file name {index}"
        )
    if header.get("frame", "base") != "base":
        raise DemoFileError(
            path, None, f"frame {header['frame']!r}; only 'base' (robot base frame) is supported"
        )


def load_demo_file(path: str | Path) -> Demonstration:
    """Load and validate one ``approach_NN`` / ``twist_NN`` file (``.csv`` or ``.npz``)."""
    path = Path(path)
    m = FILE_PATTERN.match(path.name)
    if m is None:
        raise DemoFileError(path, None, "file name must be approach_NN.csv|npz or twist_NN...")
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
        header, t, position, quat, rpy = _read_npz(path)
        rows = None
        _check_header(path, header, phase, index)
    period = float(header["sample_period_s"])
    _validate_arrays(path, t, position, quat, rpy, period, rows)
    meta = {k: v for k, v in header.items() if k not in ("format", "phase")}
    meta.setdefault("frame", "base")
    meta.setdefault("index", index)
    return Demonstration(t=t - t[0], position=position, quat_xyzw=quat, phase=phase, meta=meta)


def _read_npz(path: Path) -> tuple[dict[str, Any], np.ndarray, np.ndarray, np.ndarray, Any]:
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError) as exc:
        raise DemoFileError(path, None, f"not a readable NPZ file ({exc})") from exc
    missing = [k for k in ("t", "position", "quat_xyzw", "header") if k not in arrays]
    if missing:
        raise DemoFileError(path, None, f"missing array(s) {', '.join(missing)}")
    try:
        raw = json.loads(str(arrays["header"]))
        if not isinstance(raw, dict):
            raise ValueError("not a mapping")
    except ValueError as exc:
        raise DemoFileError(path, None, f"header is not a JSON mapping ({exc})") from exc
    header = {
        k: _parse_header_value(path, None, k, str(v)) if k in _FLOAT_KEYS else v
        for k, v in raw.items()
    }
    t = np.asarray(arrays["t"], dtype=float)
    position = np.asarray(arrays["position"], dtype=float)
    quat = np.asarray(arrays["quat_xyzw"], dtype=float)
    rpy = np.asarray(arrays["rpy"], dtype=float) if "rpy" in arrays else None
    n = t.shape[0] if t.ndim == 1 else -1
    shapes = [("t", t, (n,)), ("position", position, (n, 3)), ("quat_xyzw", quat, (n, 4))]
    if rpy is not None:
        shapes.append(("rpy", rpy, (n, 3)))
    for name, a, shape in shapes:
        if n < 0 or a.shape != shape:
            raise DemoFileError(path, None, f"array '{name}' has shape {a.shape}, expected {shape}")
    return header, t, position, quat, rpy


def load_demos(path_dir: str | Path, scenario: Scenario | None = None) -> DemoSet:
    """Load, validate and order a directory of demonstration files.

    Raises :class:`DemoFileError` for any bad file or an incomplete set (no approach, fewer
    than ``MIN_TWIST_DEMOS`` twist demonstrations, mixed sample periods, a scenario mismatch).
    """
    d = Path(path_dir)
    if not d.is_dir():
        raise DemoFileError(d, None, "not a directory of demonstration files")
    found: dict[tuple[str, int], Path] = {}
    for f in sorted(d.iterdir()):
        m = FILE_PATTERN.match(f.name)
        if m is None:
            continue
        key = (m.group(1), int(m.group(2)))
        if key in found:
            raise DemoFileError(f, None, f"duplicate of {found[key].name} (same phase and index)")
        found[key] = f
    demos = {key: load_demo_file(f) for key, f in sorted(found.items())}
    approach = tuple(v for (p, _), v in demos.items() if p == "approach")
    twist = tuple(v for (p, _), v in demos.items() if p == "twist")
    if not approach:
        raise DemoFileError(d, None, "no approach demonstration (approach_00.csv or .npz)")
    if len(twist) < MIN_TWIST_DEMOS:
        raise DemoFileError(
            d, None, f"{len(twist)} twist demonstration(s); at least {MIN_TWIST_DEMOS} needed"
        )
    period = approach[0].sample_period_s
    for (phase, _), demo in demos.items():
        f = found[(phase, demo.meta["index"])]
        if demo.sample_period_s != period:
            raise DemoFileError(
                f,
                None,
                f"sample_period_s {demo.sample_period_s:g} differs from {period:g} s "
                "of the other files",
            )
        name = demo.meta.get("scenario")
        if scenario is not None and name is not None and name != scenario.name:
            raise DemoFileError(f, None, f"recorded for scenario {name!r}, not {scenario.name!r}")
    return DemoSet(approach=approach, twist=twist)
