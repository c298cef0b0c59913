"""Seeded fuzzing of the demonstration loader: mutants of the files ``lab demos`` writes.

Every mutant of a shipped scenario's CSV and NPZ files (truncations, byte flips, type swaps,
NaN/inf, huge numbers, header edits, shape edits, dtype edits, NPY header edits, size blow-ups,
removed, renamed, duplicated or emptied files)
must either load into demonstrations that satisfy the loader's own promises or raise
:class:`DemoFileError` with a one-line message naming the file, each within a time and memory
budget. Anything else (another exception, a hang, a giant allocation or message) is a bug.
"""

from __future__ import annotations

import contextlib
import functools
import io
import json
import resource
import shutil
import signal
import time
import warnings
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from lab.demo import files
from lab.demo.data import DemoSet
from lab.demo.demonstrator import demonstrate
from lab.demo.files import DemoFileError, load_demos, save_demos
from lab.paths import SCENARIO_DIR
from lab.rng import demo_rng
from lab.scenario import Scenario, load_scenario

SCENARIO = "bolt_m30_nylon"
SEED = 20261216
N_CASES = 320
#: CPU budget per mutant (s): the contract says a bad file is refused within a second. CPU
#: time, not wall time, so that a busy machine does not fail the test; a mutant that runs
#: for five times the budget is interrupted (a hang).
BUDGET_S = 1.0
#: Address space a mutant may add (a good set of this scenario needs about 1 MB; this leaves
#: room for allocator arenas): a larger allocation fails with MemoryError, counted as a bug.
BUDGET_BYTES = 256 * 2**20
#: Longest acceptable error line (the value shortened, the path included).
MAX_MESSAGE = 400
#: How many twist files a mutant's set keeps (a smaller set loads faster; still valid).
N_TWIST = 3


class _Overtime(Exception):
    pass


def _alarm(signum: int, frame: object) -> None:
    raise _Overtime


@pytest.fixture(scope="module")
def shipped(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The scenario's demonstration files as ``lab demos`` writes them, CSV and NPZ."""
    sc = _scenario()
    demos = demonstrate(sc, demo_rng(sc))
    small = DemoSet(demos.approach, demos.twist[:N_TWIST])
    out = {}
    for fmt in ("csv", "npz"):
        d = tmp_path_factory.mktemp(f"shipped_{fmt}")
        save_demos(small, d, sc, fmt=fmt)  # type: ignore[arg-type]
        out[fmt] = d
    return out


# --- byte-level mutations (any file) ----------------------------------------------------------


def _truncate(data: bytes, rng: np.random.Generator) -> bytes:
    return data[: int(rng.integers(0, len(data)))]


def _flip_bytes(data: bytes, rng: np.random.Generator) -> bytes:
    b = bytearray(data)
    for i in rng.integers(0, len(b), size=int(rng.integers(1, 8))):
        b[i] ^= 1 << int(rng.integers(0, 8))
    return bytes(b)


def _random_bytes(data: bytes, rng: np.random.Generator) -> bytes:
    return rng.bytes(int(rng.integers(0, 4096)))


def _insert_junk(data: bytes, rng: np.random.Generator) -> bytes:
    i = int(rng.integers(0, len(data)))
    junk = rng.choice([b"\xff\xfe", b"\x00", b"\x93NUMPY", b"PK\x03\x04", b"\n\n", b"\r"])
    return data[:i] + bytes(junk) + data[i:]


BYTE_OPS: list[Callable[[bytes, np.random.Generator], bytes]] = [
    _truncate,
    _flip_bytes,
    _random_bytes,
    _insert_junk,
]

# --- CSV mutations (text) ---------------------------------------------------------------------

WEIRD_CELLS = [
    "nan",
    "inf",
    "-inf",
    "1e308",
    "1e309",
    "-1e300",
    "1e-320",
    "abc",
    "",
    " ",
    "0x10",
    "1_0",
    "True",
    "1j",
    "9" * 500,
    "0." + "1" * 300,
    "1,2",
    '"0.5"',
]
HEADER_VALUES = {
    "sample_period_s": ["100", "0", "-0.1", "nan", "inf", "1e-9", "0.001", "1e308", "0.1 s", ""],
    "index": ["none", "", "-1", "1e3", "x", "9" * 5000, "99999999999999999999", "0"],
    "phase": ["grasp", "", "approach", "TWIST"],
    "format": ["screwlab.demo/2", "", "x" * 10000],
    "frame": ["world", ""],
    "seed": ["x", "1.5", "-1", ""],
    "scenario": ["other", "", "x" * 5000],
}


def _csv_split(text: str) -> tuple[list[str], list[str], list[list[str]]]:
    lines = text.splitlines()
    h = next(i for i, s in enumerate(lines) if s.startswith("t_s"))
    return lines[:h], lines[h].split(","), [s.split(",") for s in lines[h + 1 :]]


def _csv_join(head: list[str], cols: list[str], rows: list[list[str]]) -> str:
    return "\n".join([*head, ",".join(cols), *(",".join(r) for r in rows)]) + "\n"


def _csv_cell(text: str, rng: np.random.Generator) -> str:
    head, cols, rows = _csv_split(text)
    for _ in range(int(rng.integers(1, 4))):
        r = rows[int(rng.integers(0, len(rows)))]
        r[int(rng.integers(0, len(r)))] = str(rng.choice(WEIRD_CELLS))
    return _csv_join(head, cols, rows)


def _csv_header_value(text: str, rng: np.random.Generator) -> str:
    head, cols, rows = _csv_split(text)
    key = str(rng.choice(list(HEADER_VALUES)))
    value = str(rng.choice(HEADER_VALUES[key]))
    head = [s for s in head if not s.startswith(f"# {key}:")] + [f"# {key}: {value}"]
    return _csv_join(head, cols, rows)


def _csv_header_line(text: str, rng: np.random.Generator) -> str:
    head, cols, rows = _csv_split(text)
    i = int(rng.integers(0, len(head)))
    what = int(rng.integers(0, 4))
    if what == 0:
        del head[i]
    elif what == 1:
        head.insert(i, head[i])  # a duplicate key
    elif what == 2:
        head[i] = head[i].replace(":", "")
    else:
        head.insert(i, "# " + "k" * int(rng.integers(1, 3000)) + ": v")
    return _csv_join(head, cols, rows)


def _csv_columns(text: str, rng: np.random.Generator) -> str:
    head, cols, rows = _csv_split(text)
    k = int(rng.integers(0, len(cols)))
    what = int(rng.integers(0, 4))
    if what == 0:  # drop a column
        cols = cols[:k] + cols[k + 1 :]
        rows = [r[:k] + r[k + 1 :] for r in rows]
    elif what == 1:  # duplicate a column name
        cols[k] = cols[(k + 1) % len(cols)]
    elif what == 2:  # one short row
        r = rows[int(rng.integers(0, len(rows)))]
        del r[int(rng.integers(0, len(r)))]
    else:  # swap two columns' names
        j = int(rng.integers(0, len(cols)))
        cols[k], cols[j] = cols[j], cols[k]
    return _csv_join(head, cols, rows)


def _csv_rows(text: str, rng: np.random.Generator) -> str:
    head, cols, rows = _csv_split(text)
    what = int(rng.integers(0, 5))
    if what == 0:  # keep a few
        rows = rows[: int(rng.integers(0, 12))]
    elif what == 1:  # a 10 000-row (or longer) demonstration, consistently timed
        n = int(rng.choice([1_001, 2_000, 10_000]))
        rows = [[f"{i / 10}", *rows[i % len(rows)][1:]] for i in range(n)]
    elif what == 2:  # times in milliseconds, the header's period too or not
        rows = [[repr(float(r[0]) * 1000.0), *r[1:]] for r in rows]
        if rng.random() < 0.5:
            head = [s.replace("sample_period_s: 0.1", "sample_period_s: 100.0") for s in head]
    elif what == 3:  # a 1 kHz recording of the same motion
        rows = [[f"{i / 1000}", *rows[i // 100][1:]] for i in range(len(rows) * 100)]
        head = [s.replace("sample_period_s: 0.1", "sample_period_s: 0.001") for s in head]
    else:  # positions in millimetres
        rows = [[r[0], *(repr(float(x) * 1000.0) for x in r[1:4]), *r[4:]] for r in rows]
    return _csv_join(head, cols, rows)


CSV_OPS: list[Callable[[str, np.random.Generator], str]] = [
    _csv_cell,
    _csv_header_value,
    _csv_header_line,
    _csv_columns,
    _csv_rows,
]

# --- NPZ mutations (arrays, dtypes, shapes, the JSON header, the NPY headers) -------------------


def _npz_arrays(data: bytes) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _npz_values(data: bytes, rng: np.random.Generator) -> bytes:
    a = _npz_arrays(data)
    key = str(rng.choice(["t", "position", "quat_xyzw", "rpy"]))
    x = a[key].astype(float)
    flat = x.reshape(-1)
    flat[int(rng.integers(0, flat.size))] = rng.choice([np.nan, np.inf, -np.inf, 1e308, -1e300])
    a[key] = x
    return _npz_bytes(a)


def _npz_dtype(data: bytes, rng: np.random.Generator) -> bytes:
    a = _npz_arrays(data)
    key = str(rng.choice(["t", "position", "quat_xyzw", "rpy", "header"]))
    x = a[key]
    kind = int(rng.integers(0, 8))
    if kind == 0:
        a[key] = x.astype(str)
    elif kind == 1:
        a[key] = x.astype(complex) + 1j if key != "header" else np.array(1j)
    elif kind == 2:
        a[key] = x.astype(np.float32) if key != "header" else np.array(b"{}")
    elif kind == 3:
        a[key] = (x != 0) if key != "header" else np.array(True)
    elif kind == 4:
        a[key] = x.astype(np.int64) if key != "header" else np.array(5)
    elif kind == 5:
        a[key] = x.astype(np.float16) if key != "header" else np.array([str(x)])
    elif kind == 6:
        a[key] = np.array(x.tolist(), dtype=object)  # needs pickle: must never be loaded
    else:
        a[key] = np.zeros((), dtype=[("a", float)])
    return _npz_bytes(a)


def _npz_shape(data: bytes, rng: np.random.Generator) -> bytes:
    a = _npz_arrays(data)
    key = str(rng.choice(["t", "position", "quat_xyzw", "rpy"]))
    x = a[key]
    kind = int(rng.integers(0, 6))
    if kind == 0:
        a[key] = x.T
    elif kind == 1:
        a[key] = x[: int(rng.integers(0, len(x)))]
    elif kind == 2:
        a[key] = x.reshape(-1)
    elif kind == 3:
        a[key] = x[None]
    elif kind == 4:
        a[key] = np.float64(1.0)
    else:
        del a[key]
    return _npz_bytes(a)


def _npz_header(data: bytes, rng: np.random.Generator) -> bytes:
    a = _npz_arrays(data)
    head = json.loads(str(a["header"]))
    kind = int(rng.integers(0, 9))
    if kind == 0:
        head["index"] = [None, "1", 1.5, True, -1, 10**30, [1]][int(rng.integers(0, 7))]
    elif kind == 1:
        head["sample_period_s"] = [None, "0.1", 100.0, 0, -1, float("nan"), True, 1e-9][
            int(rng.integers(0, 8))
        ]
    elif kind == 2:
        del head[str(rng.choice(sorted(head)))]
    elif kind == 3:
        head["phase"] = [None, 3, "approach", "grasp", ["twist"]][int(rng.integers(0, 5))]
    elif kind == 4:
        head["seed"] = [None, "x", 1.5, {"a": 1}][int(rng.integers(0, 4))]
    elif kind == 5:
        head["format"] = [None, 1, "screwlab.demo/2"][int(rng.integers(0, 3))]
    elif kind == 6:
        head["note"] = "[" * 100_000  # deep nesting once parsed as JSON below
        a["header"] = np.array("[" * 100_000)
        return _npz_bytes(a)
    elif kind == 7:
        head["scenario"] = "x" * int(rng.integers(1, 200_000))
    else:
        a["header"] = np.array(json.dumps(head)[: int(rng.integers(0, 40))])
        return _npz_bytes(a)
    a["header"] = np.array(json.dumps(head))
    return _npz_bytes(a)


def _npy_header_edit(data: bytes, rng: np.random.Generator) -> bytes:
    """Rewrite one member's NPY header: a huge declared shape, another dtype, a bad header."""
    a = _npz_arrays(data)
    key = str(rng.choice(["t", "position", "quat_xyzw"]))
    raw = io.BytesIO()
    np.lib.format.write_array(raw, a[key])
    npy = raw.getvalue()
    n = len(a["t"])
    hlen = int.from_bytes(npy[8:10], "little")
    header = npy[10 : 10 + hlen].decode("latin1")
    kind = int(rng.integers(0, 5))
    if kind == 0:
        header = header.replace(f"({n},", "(1000000000000,")
    elif kind == 1:
        header = header.replace(f"({n},", f"({n * 1000},")
    elif kind == 2:
        header = header.replace("'<f8'", "'<c16'")
    elif kind == 3:
        header = header.replace("'<f8'", "'|O'")
    else:
        header = header.replace("'descr'", "'dscr'")
    header = header.rstrip().ljust(hlen - 1) + "\n"
    new = npy[:8] + len(header).to_bytes(2, "little") + header.encode("latin1") + npy[10 + hlen :]
    buf = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(data)) as zin, zipfile.ZipFile(buf, "w") as zout:
        for name in zin.namelist():
            zout.writestr(name, new if name == f"{key}.npy" else zin.read(name))
    return buf.getvalue()


def _npy_as_npz(data: bytes, rng: np.random.Generator) -> bytes:
    raw = io.BytesIO()
    np.save(raw, _npz_arrays(data)["t"])
    return raw.getvalue()


def _npz_size(data: bytes, rng: np.random.Generator) -> bytes:
    """A 10 000-sample demonstration, a 1 kHz one, or times in milliseconds."""
    a = _npz_arrays(data)
    head = json.loads(str(a["header"]))
    kind = int(rng.integers(0, 3))
    if kind == 0:
        n = int(rng.choice([2_000, 10_000, 100_000]))
        idx = np.arange(n) % len(a["t"])
        a = {k: (v[idx] if v.ndim else v) for k, v in a.items()}
        a["t"] = np.arange(n) * 0.1
    elif kind == 1:
        idx = np.repeat(np.arange(len(a["t"])), 100)
        a = {k: (v[idx] if v.ndim else v) for k, v in a.items()}
        a["t"] = np.arange(len(idx)) * 0.001
        head["sample_period_s"] = 0.001
    else:
        a["t"] = a["t"] * 1000.0
        if rng.random() < 0.5:
            head["sample_period_s"] = 100.0
    a["header"] = np.array(json.dumps(head))
    return _npz_bytes(a)


NPZ_OPS: list[Callable[[bytes, np.random.Generator], bytes]] = [
    _npz_values,
    _npz_dtype,
    _npz_shape,
    _npz_header,
    _npy_header_edit,
    _npy_as_npz,
    _npz_size,
]


def _address_space() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[0]) * resource.getpagesize()


@contextlib.contextmanager
def _memory_budget(extra: int):
    """Cap this process's address space at its current size plus ``extra`` bytes."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = _address_space() + extra
    if hard != resource.RLIM_INFINITY:
        cap = min(cap, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


# --- set-level mutations (the directory) ----------------------------------------------------------


def _set_edit(d: Path, target: Path, rng: np.random.Generator) -> str:
    """Remove, rename, duplicate or replace files of the set; returns what was done."""
    kind = int(rng.integers(0, 6))
    if kind == 0:
        target.unlink()
        return "removed"
    if kind == 1:  # another index: the header disagrees with the name
        target.rename(d / target.name.replace("_0", "_7"))
        return "renamed"
    if kind == 2:  # the same phase and index in both formats
        other = ".csv" if target.suffix == ".npz" else ".npz"
        target.with_suffix(other).write_bytes(target.read_bytes())
        return "duplicated"
    if kind == 3:  # a directory under a demonstration file's name
        target.unlink()
        target.mkdir()
        return "directory"
    if kind == 4:  # an empty file
        target.write_bytes(b"")
        return "emptied"
    for p in d.iterdir():  # every file of one phase removed
        if p.name.startswith(target.name.split("_")[0]):
            p.unlink()
    return "phase removed"


def _mutate(case: int, shipped: dict[str, Path], tmp: Path) -> tuple[Path, str]:
    """Copy a shipped set into ``tmp`` and apply the case's mutation to one of its files."""
    rng = np.random.default_rng([SEED, case])
    fmt = "csv" if case % 2 == 0 else "npz"
    d = tmp / f"case{case:03d}"
    shutil.copytree(shipped[fmt], d)
    target = d / str(rng.choice([f"approach_00.{fmt}", f"twist_01.{fmt}"]))
    data = target.read_bytes()
    ops: list = [*BYTE_OPS, *(CSV_OPS if fmt == "csv" else NPZ_OPS) * 2, _set_edit]
    op = ops[int(rng.integers(0, len(ops)))]
    if op is _set_edit:
        return d, f"{fmt}:{target.name}:set {_set_edit(d, target, rng)}"
    if op in CSV_OPS:
        target.write_text(op(data.decode(), rng))
    else:
        target.write_bytes(op(data, rng))
    return d, f"{fmt}:{target.name}:{op.__name__}"


def _check_loaded(ds: DemoSet) -> None:
    """A mutant that loads must keep the loader's promises (what the learner relies on)."""
    for demo in ds.all():
        n = len(demo)
        assert files.MIN_SAMPLES <= n <= getattr(files, "MAX_SAMPLES", n)
        for a in (demo.t, demo.position, demo.quat_xyzw):
            assert a.dtype == np.float64 and np.isfinite(a).all()
        assert (np.diff(demo.t) > 0).all() and demo.t[0] == 0.0
        assert isinstance(demo.meta["index"], int) and not isinstance(demo.meta["index"], bool)
    assert len(ds.twist) >= files.MIN_TWIST_DEMOS and ds.approach


@functools.cache
def _scenario() -> Scenario:
    return load_scenario(SCENARIO_DIR / f"{SCENARIO}.yaml")


def _run_case(case: int, shipped: dict[str, Path], tmp: Path) -> str | None:
    """None if the case behaved, else a one-line description of the bug."""
    d, what = _mutate(case, shipped, tmp)
    sc = _scenario()
    printed = io.StringIO()
    old = signal.signal(signal.SIGPROF, _alarm)
    signal.setitimer(signal.ITIMER_PROF, 5 * BUDGET_S)
    t0 = time.process_time()
    try:
        with (
            warnings.catch_warnings(record=True) as caught,
            contextlib.redirect_stdout(printed),
            contextlib.redirect_stderr(printed),
            _memory_budget(BUDGET_BYTES),
        ):
            warnings.simplefilter("always")
            ds = load_demos(d, sc)
        _check_loaded(ds)
        outcome = None
    except DemoFileError as exc:
        msg = f"error: {exc}"
        if "\n" in msg or len(msg) > MAX_MESSAGE or not msg.startswith(f"error: {d}"):
            outcome = f"bad message ({len(msg)} chars): {msg[:160]!r}"
        else:
            outcome = None
    except _Overtime:
        outcome = f"over {5 * BUDGET_S:g} s of CPU"
    except Exception as exc:
        outcome = f"{type(exc).__name__}: {str(exc)[:120]}"
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.signal(signal.SIGPROF, old)
        elapsed = time.process_time() - t0
    if outcome is None and elapsed > BUDGET_S:
        outcome = f"took {elapsed:.2f} s of CPU"
    if outcome is None and printed.getvalue():
        outcome = f"printed {printed.getvalue()[:80]!r}"
    if outcome is None and caught:
        outcome = f"warned {str(caught[0].message)[:80]!r} (a second line on stderr)"
    shutil.rmtree(d, ignore_errors=True)
    return None if outcome is None else f"case {case} ({what}): {outcome}"


def test_fuzz_demo_files(shipped, tmp_path):
    """A few hundred seeded mutants: each loads or is refused in one line, within budget."""
    t0 = time.process_time()
    bugs = [b for case in range(N_CASES) if (b := _run_case(case, shipped, tmp_path))]
    assert not bugs, f"{len(bugs)} of {N_CASES} mutants misbehaved:\n" + "\n".join(bugs)
    assert time.process_time() - t0 < 20.0  # about 4 s on an idle machine


def test_fuzz_mutants_are_mostly_refused(shipped, tmp_path):
    """The fuzzer is not vacuous: most mutants are invalid and the loader says so."""
    sc = _scenario()
    refused = 0
    for case in range(0, N_CASES, 8):
        d, _ = _mutate(case, shipped, tmp_path)
        try:
            load_demos(d, sc)
        except DemoFileError:
            refused += 1
        except Exception:
            pass
    assert refused >= N_CASES // 8 // 2
