"""Demonstration files: exact CSV/NPZ round trips, atomic saving, and one clear error per kind
of bad file (file and row named)."""

from __future__ import annotations

import io
import json
import time
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lab.demo.data import Demonstration, DemoSet
from lab.demo.files import (
    COLUMNS,
    MAX_PERIOD_S,
    MIN_SAMPLES,
    MIN_TWIST_DEMOS,
    DemoFileError,
    load_demo_file,
    load_demos,
    save_demos,
)


def _demo(phase: str, index: int, n: int, rng: np.random.Generator) -> Demonstration:
    """A synthetic tool-down demonstration (roll crosses ±π), irrational-looking floats."""
    t = np.arange(n) * 0.1
    position = np.array([-0.6, 0.05, 0.3]) + 1e-3 * rng.normal(size=(n, 3))
    rpy = np.column_stack([np.pi + 0.01 * rng.normal(size=n), 0.01 * rng.normal(size=n), -t])
    quat = Rotation.from_euler("xyz", rpy).as_quat()
    meta = {
        "scenario": "bolt_m30_nylon",
        "frame": "base",
        "seed": 30,
        "index": index,
        "sample_period_s": 0.1,
        "source": "test",
    }
    return Demonstration(t, position, quat, phase, meta)  # type: ignore[arg-type]


@pytest.fixture
def demos() -> DemoSet:
    rng = np.random.default_rng(0)
    return DemoSet(
        approach=(_demo("approach", 0, 40, rng),),
        twist=tuple(_demo("twist", i, 75 + 3 * i, rng) for i in range(3)),
    )


@pytest.mark.parametrize("fmt", ["csv", "npz"])
def test_round_trip_exact(fmt, demos, tmp_path):
    paths = save_demos(demos, tmp_path, fmt=fmt)
    assert [p.name for p in paths] == [f"approach_00.{fmt}"] + [
        f"twist_0{i}.{fmt}" for i in range(3)
    ]
    back = load_demos(tmp_path)
    assert back.same_data(demos)
    for a, b in zip(back.all(), demos.all(), strict=True):
        assert np.array_equal(a.position, b.position) and np.array_equal(a.quat_xyzw, b.quat_xyzw)
        assert a.meta == b.meta and type(a.meta["seed"]) is int


def test_round_trip_of_generated_demos(default_demos, tmp_path):
    """The demonstrator's own output (float32-rounded link states plus float64 glitches)."""
    ds = default_demos("bolt_m30_nylon")
    save_demos(ds, tmp_path / "csv")
    save_demos(ds, tmp_path / "npz", fmt="npz")
    assert load_demos(tmp_path / "csv").same_data(ds)
    assert load_demos(tmp_path / "npz").same_data(ds)


def test_pose6_unwraps_roll(demos):
    roll = demos.twist[0].pose6()[:, 3]
    assert np.all(np.abs(np.diff(roll)) < 0.2) and np.all(np.abs(roll - np.pi) < 0.1)


def test_csv_header_documents_metadata(demos, tmp_path):
    save_demos(demos, tmp_path)
    text = (tmp_path / "twist_01.csv").read_text().splitlines()
    assert text[0] == "# format: screwlab.demo/1" and "# phase: twist" in text
    assert "# sample_period_s: 0.1" in text and "# frame: base" in text
    assert "t_s,x_m,y_m,z_m,qx,qy,qz,qw,roll_rad,pitch_rad,yaw_rad" in text


def test_save_replaces_an_older_set(demos, tmp_path):
    save_demos(demos, tmp_path, fmt="npz")
    smaller = DemoSet(approach=demos.approach, twist=demos.twist[:2])
    save_demos(smaller, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "approach_00.csv",
        "twist_00.csv",
        "twist_01.csv",
    ]


def test_save_is_atomic(demos, tmp_path):
    """A failure while writing leaves the existing files untouched and no temporary files."""
    save_demos(demos, tmp_path)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    d = demos.twist[2]
    bad_meta = Demonstration(d.t, d.position, d.quat_xyzw, "twist", {**d.meta, "note": "a\nb"})
    with pytest.raises(ValueError, match="spans lines"):
        save_demos(DemoSet(demos.approach, (*demos.twist[:2], bad_meta)), tmp_path)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_save_refuses_bad_data(demos, tmp_path):
    d = demos.twist[0]
    P = d.position.copy()
    P[5, 0] = np.nan
    bad = Demonstration(d.t, P, d.quat_xyzw, "twist", d.meta)
    with pytest.raises(
        DemoFileError, match=r"twist_00\.csv: row 6: x_m: got nan; expected a finite number"
    ):
        save_demos(DemoSet(demos.approach, (bad, *demos.twist[1:])), tmp_path)
    assert list(tmp_path.iterdir()) == []


# --- bad files: each mutation of a good CSV gives its own error -------------------------------


def _lines(p: Path) -> list[str]:
    return p.read_text().splitlines()


def _put(p: Path, lines: list[str]) -> None:
    p.write_text("\n".join(lines) + "\n")


def _first_data_line(lines: list[str]) -> int:
    return next(i for i, s in enumerate(lines) if s.startswith("t_s")) + 1


def _edit_cell(col: int, value: str, row: int = 5) -> Callable[[Path], None]:
    def edit(d: Path) -> None:
        p = d / "twist_01.csv"
        lines = _lines(p)
        i = _first_data_line(lines) + row
        cells = lines[i].split(",")
        cells[col] = value
        lines[i] = ",".join(cells)
        _put(p, lines)

    return edit


def _drop_column(name: str) -> Callable[[Path], None]:
    def edit(d: Path) -> None:
        p = d / "twist_01.csv"
        lines = _lines(p)
        h = _first_data_line(lines) - 1
        k = lines[h].split(",").index(name)
        lines[h:] = [",".join(c for j, c in enumerate(s.split(",")) if j != k) for s in lines[h:]]
        _put(p, lines)

    return edit


def _scale_positions(d: Path) -> None:
    p = d / "twist_01.csv"
    lines = _lines(p)
    i0 = _first_data_line(lines)
    for i in range(i0, len(lines)):
        c = lines[i].split(",")
        c[1:4] = [repr(float(x) * 1000.0) for x in c[1:4]]
        lines[i] = ",".join(c)
    _put(p, lines)


def _swap_times(d: Path) -> None:
    p = d / "twist_01.csv"
    lines = _lines(p)
    i = _first_data_line(lines) + 5
    a, b = lines[i].split(","), lines[i + 1].split(",")
    a[0], b[0] = b[0], a[0]
    lines[i], lines[i + 1] = ",".join(a), ",".join(b)
    _put(p, lines)


def _header(old: str, new: str | None) -> Callable[[Path], None]:
    def edit(d: Path) -> None:
        p = d / "twist_01.csv"
        lines = [new if s == old else s for s in _lines(p)]
        _put(p, [s for s in lines if s is not None])

    return edit


def _unlink(*names: str) -> Callable[[Path], None]:
    def edit(d: Path) -> None:
        for n in names:
            (d / n).unlink()

    return edit


def _copy_as_npz(d: Path) -> None:
    demo = load_demo_file(d / "twist_01.csv")
    save_demos(DemoSet((), (demo,)), d / "sub", fmt="npz")
    (d / "sub" / "twist_01.npz").rename(d / "twist_01.npz")
    (d / "sub").rmdir()


# (mutation, file named in the error, row named or None, words of the problem). The saved
# twist_01.csv has 8 header comment lines, the column names on line 9, data from line 10.
BAD = {
    "missing-column": (_drop_column("qw"), "twist_01.csv", 9, "expected qw among them"),
    "non-monotonic-time": (_swap_times, "twist_01.csv", 16, "expected increasing times"),
    "nan": (_edit_cell(2, "nan"), "twist_01.csv", 15, "y_m: got nan; expected a finite"),
    "inf": (_edit_cell(3, "inf"), "twist_01.csv", 15, "z_m: got inf; expected a finite"),
    "not-a-number": (_edit_cell(3, "0,3x"), "twist_01.csv", 15, "row: got 12 values; expected 11"),
    "garbage-cell": (_edit_cell(3, "abc"), "twist_01.csv", 15, "z_m: got 'abc'; expected a number"),
    "sampling-interval": (_edit_cell(0, "0.56"), "twist_01.csv", 15, "got a sampling interval of"),
    "non-unit-quaternion": (_edit_cell(7, "0.5"), "twist_01.csv", 15, "qx,qy,qz,qw: got norm"),
    "not millimetres": (_scale_positions, "twist_01.csv", 10, "not millimetres"),
    "rpy-disagrees": (_edit_cell(10, "1.0"), "twist_01.csv", 15, "rad off the quaternion"),
    "phase-mismatch": (
        _header("# phase: twist", "# phase: approach"),
        "twist_01.csv",
        None,
        "header.phase: got 'approach'; expected 'twist'",
    ),
    "index-mismatch": (
        _header("# index: 1", "# index: 4"),
        "twist_01.csv",
        None,
        "header.index: got 4; expected 1",
    ),
    "missing-period": (
        _header("# sample_period_s: 0.1", None),
        "twist_01.csv",
        None,
        "header.sample_period_s: got nothing; expected a positive",
    ),
    "bad-period": (
        _header("# sample_period_s: 0.1", "# sample_period_s: fast"),
        "twist_01.csv",
        7,
        "expected a positive number",
    ),
    "other-frame": (
        _header("# frame: base", "# frame: world"),
        "twist_01.csv",
        None,
        "header.frame: got 'world'; expected 'base'",
    ),
    "no-approach": (
        _unlink("approach_00.csv"),
        "",
        None,
        "approach: got no approach demonstration file",
    ),
    "too-few-twists": (
        _unlink("twist_00.csv", "twist_02.csv"),
        "",
        None,
        "twist files: got 1; expected at least 2",
    ),
    "duplicate": (_copy_as_npz, "twist_01.npz", None, "a second twist 1 next to twist_01.csv"),
}


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_bad_file(case, demos, tmp_path):
    mutate, file, row, words = BAD[case]
    save_demos(demos, tmp_path)
    mutate(tmp_path)
    with pytest.raises(DemoFileError) as err:
        load_demos(tmp_path)
    e = err.value
    assert isinstance(e, ValueError)
    assert Path(e.file) == tmp_path / file if file else Path(e.file) == tmp_path
    assert e.row == row
    assert words in e.problem
    assert str(e).startswith(str(tmp_path / file if file else tmp_path))
    if row is not None:
        assert f": row {row}: " in str(e)


def test_scenario_mismatch(demos, tmp_path, scenario):
    save_demos(demos, tmp_path)
    load_demos(tmp_path, scenario("bolt_m30_nylon"))
    with pytest.raises(
        DemoFileError, match=r"header\.scenario: got 'bolt_m30_nylon'; expected 'bottle_cap'"
    ):
        load_demos(tmp_path, scenario("bottle_cap"))


def test_mixed_sample_periods(demos, tmp_path):
    d = demos.twist[1]
    other = Demonstration(
        d.t * 2, d.position, d.quat_xyzw, "twist", {**d.meta, "sample_period_s": 0.2}
    )
    save_demos(DemoSet(demos.approach, (demos.twist[0], other, demos.twist[2])), tmp_path)
    with pytest.raises(
        DemoFileError,
        match=r"twist_01\.csv: header.sample_period_s: got 0.2; expected 0.1 s as approach_00",
    ):
        load_demos(tmp_path)


def _npz_edit(d: Path, **change: object) -> None:
    p = d / "twist_01.npz"
    with np.load(p) as z:
        arrays = {k: z[k] for k in z.files}
    arrays.update(change)
    arrays = {k: v for k, v in arrays.items() if v is not None}
    np.savez(p, **arrays)


@pytest.mark.parametrize(
    ("change", "row", "words"),
    [
        ({"quat_xyzw": None}, None, "expected quat_xyzw among them"),
        ({"header": np.array("[1, 2]")}, None, "header: got a JSON list; expected a JSON mapping"),
        ({"position": np.zeros((3, 3))}, None, "position: got shape (3, 3); expected (78, 3)"),
        ({"t": np.r_[0.0, 0.1, 0.05, np.arange(3, 78) * 0.1]}, 3, "expected increasing times"),
    ],
    ids=["missing-array", "bad-header", "bad-shape", "time"],
)
def test_bad_npz(change, row, words, demos, tmp_path):
    save_demos(demos, tmp_path, fmt="npz")
    _npz_edit(tmp_path, **change)
    with pytest.raises(DemoFileError) as err:
        load_demos(tmp_path)
    assert err.value.file == str(tmp_path / "twist_01.npz") and err.value.row == row
    assert words in err.value.problem


def test_npz_is_not_unpickled(demos, tmp_path):
    save_demos(demos, tmp_path, fmt="npz")
    _npz_edit(tmp_path, header=np.array([{"a": 1}], dtype=object))
    with pytest.raises(DemoFileError, match="header: got dtype object"):
        load_demos(tmp_path)


def test_user_file_without_optional_columns(tmp_path):
    """A hand-written file: no rpy columns, no scenario/seed/index, time not starting at 0."""
    rows = [f"{12.0 + 0.1 * i!r},-0.6,0.05,{0.3 - 0.001 * i!r},1.0,0.0,0.0,0.0" for i in range(8)]
    text = "# format: screwlab.demo/1\n# phase: twist\n# sample_period_s: 0.1\n"
    text += "t_s,x_m,y_m,z_m,qx,qy,qz,qw\n" + "\n".join(rows) + "\n"
    (tmp_path / "twist_00.csv").write_text(text)
    (tmp_path / "twist_01.csv").write_text(text)
    (tmp_path / "approach_00.csv").write_text(text.replace("phase: twist", "phase: approach"))
    ds = load_demos(tmp_path)
    assert ds.twist[1].meta == {"sample_period_s": 0.1, "frame": "base", "index": 1}
    assert ds.twist[0].t[0] == 0.0 and ds.twist[0].t[-1] == pytest.approx(0.7)


def test_not_a_directory(tmp_path):
    with pytest.raises(DemoFileError, match="got no directory"):
        load_demos(tmp_path / "missing")


def test_demofile_error_message():
    e = DemoFileError("a/twist_03.csv", 12, "NaN or infinite value")
    assert str(e) == "a/twist_03.csv: row 12: NaN or infinite value"
    assert str(DemoFileError("a", None, "x")) == "a: x"


# --- hostile files: one line naming file, key and value, refused fast, before allocating --------


def _npz_member(d: Path, name: str, header_edit: Callable[[str], str]) -> None:
    """Rewrite the NPY header of one member of twist_01.npz (the data bytes stay)."""
    p = d / "twist_01.npz"
    with zipfile.ZipFile(p) as z:
        members = {n: z.read(n) for n in z.namelist()}
    npy = members[f"{name}.npy"]
    hlen = int.from_bytes(npy[8:10], "little")
    header = header_edit(npy[10 : 10 + hlen].decode("latin1")).rstrip().ljust(hlen - 1) + "\n"
    members[f"{name}.npy"] = (
        npy[:8] + len(header).to_bytes(2, "little") + header.encode("latin1") + npy[10 + hlen :]
    )
    with zipfile.ZipFile(p, "w") as z:
        for n, data in members.items():
            z.writestr(n, data)


def _npz_header_edit(**change: object) -> Callable[[Path], None]:
    def edit(d: Path) -> None:
        with np.load(d / "twist_01.npz") as z:
            head = json.loads(str(z["header"]))
        head.update(change)
        _npz_edit(d, header=np.array(json.dumps(head)))

    return edit


def _npz_times(d: Path) -> None:
    with np.load(d / "twist_01.npz") as z:
        t = z["t"]
    _npz_edit(d, t=t * 1000.0)


def _write(name: str, data: Callable[[Path], bytes]) -> Callable[[Path], None]:
    def edit(d: Path) -> None:
        (d / name).write_bytes(data(d))

    return edit


def _npy_bytes(d: Path) -> bytes:
    buf = io.BytesIO()
    with np.load(d / "twist_01.npz") as z:
        np.save(buf, z["t"])
    return buf.getvalue()


def _many_rows(n: int, period: float = 0.1, name: str = "twist_01.csv") -> Callable[[Path], None]:
    """A consistently timed CSV of n samples (positions and orientation held)."""

    def edit(d: Path) -> None:
        row = "-0.6,0.05,0.3,1.0,0.0,0.0,0.0"
        text = f"# format: screwlab.demo/1\n# phase: twist\n# sample_period_s: {period!r}\n"
        text += "t_s,x_m,y_m,z_m,qx,qy,qz,qw\n"
        text += "".join(f"{i * period!r},{row}\n" for i in range(n))
        (d / name).write_text(text)

    return edit


def _extra_twists(count: int, n: int) -> Callable[[Path], None]:
    def edit(d: Path) -> None:
        for i in range(count):
            _many_rows(n, name=f"twist_{10 + i:02d}.csv")(d)

    return edit


# (format of the good set, mutation, file named, words of the message)
HOSTILE = {
    "npz-string-times": (
        "npz",
        lambda d: _npz_edit(d, t=np.arange(78).astype(str)),
        "t: got dtype <U21; expected real numbers",
    ),
    "npz-complex-times": (
        "npz",
        lambda d: _npz_edit(d, t=np.arange(78) * 0.1 + 0j),
        "t: got dtype complex128; expected real numbers",
    ),
    "npz-bool-quat": (
        "npz",
        lambda d: _npz_edit(d, quat_xyzw=np.ones((78, 4), bool)),
        "quat_xyzw: got dtype bool",
    ),
    "npz-pickled-times": (
        "npz",
        lambda d: _npz_edit(d, t=np.array([0.1] * 78, dtype=object)),
        "t: got dtype object",
    ),
    "npz-truncated": (
        "npz",
        _write("twist_01.npz", lambda d: (d / "twist_01.npz").read_bytes()[:900]),
        "archive: got a damaged zip file",
    ),
    "npz-is-npy": (
        "npz",
        _write("twist_01.npz", _npy_bytes),
        "archive: got a single .npy array; expected an NPZ archive",
    ),
    "npz-random-bytes": (
        "npz",
        _write("twist_01.npz", lambda d: np.random.default_rng(1).bytes(3000)),
        "archive: got data starting",
    ),
    "npz-10^12-samples": (
        "npz",
        lambda d: _npz_member(d, "t", lambda h: h.replace("(78,)", "(1000000000000,)")),
        "samples: got 1000000000000; expected at most 1000",
    ),
    "npz-huge-position": (
        "npz",
        lambda d: _npz_member(d, "position", lambda h: h.replace("(78, 3)", "(78000000000, 3)")),
        "position: got shape (78000000000, 3); expected (78, 3)",
    ),
    "npz-short-data": (
        "npz",
        lambda d: _npz_member(d, "position", lambda h: h.replace("(78, 3)", "(78, 30)")),
        "position: got shape (78, 30)",
    ),
    "npz-null-index": (
        "npz",
        _npz_header_edit(index=None),
        "header.index: got null; expected an integer",
    ),
    "npz-text-index": (
        "npz",
        _npz_header_edit(index="1"),
        "header.index: got '1'; expected a number, not text",
    ),
    "npz-bool-index": (
        "npz",
        _npz_header_edit(index=True),
        "header.index: got True; expected an integer",
    ),
    "npz-2d-times": (
        "npz",
        lambda d: _npz_edit(d, t=np.zeros((78, 2))),
        "t: got shape (78, 2); expected (n,)",
    ),
    "npz-times-in-ms": (
        "npz",
        _npz_times,
        "t_s: got a sampling interval of 100 s; expected sample_period_s 0.1 s",
    ),
    "npz-period-in-ms": (
        "npz",
        _npz_header_edit(sample_period_s=100.0),
        f"header.sample_period_s: got 100; expected at most {MAX_PERIOD_S:g} s (milliseconds?)",
    ),
    "npz-deep-json": (
        "npz",
        lambda d: _npz_edit(d, header=np.array("[" * 50_000)),
        "header: got invalid JSON",
    ),
    "npz-long-scenario-name": (
        "npz",
        _npz_header_edit(scenario="x" * 50_000),
        "header.scenario: got 'xxxxxxxx",
    ),
    "npz-huge-header": (
        "npz",
        _npz_header_edit(scenario="x" * 100_000),
        "header: got a declared 400584 bytes (shape (), <U100146); expected at most 262144",
    ),
    "csv-null-index": (
        "csv",
        _header("# index: 1", "# index: none"),
        "header.index: got 'none'; expected an integer",
    ),
    "csv-period-in-ms": (
        "csv",
        _header("# sample_period_s: 0.1", "# sample_period_s: 100"),
        f"header.sample_period_s: got '100'; expected at most {MAX_PERIOD_S:g} s",
    ),
    "csv-duplicate-key": (
        "csv",
        _header("# frame: base", "# phase: twist"),
        "header.phase: got 'twist'; expected each key once",
    ),
    "csv-latin1": (
        "csv",
        _write(
            "twist_01.csv", lambda d: (d / "twist_01.csv").read_bytes() + "# é\n".encode("latin-1")
        ),
        "file: got a byte 0xe9 at offset",
    ),
    "csv-random-bytes": (
        "csv",
        _write("twist_01.csv", lambda d: np.random.default_rng(2).bytes(3000)),
        "twist_01.csv",
    ),
    "csv-10000-rows": ("csv", _many_rows(10_000), "samples: got 10000; expected at most 1000"),
    "csv-huge-file": ("csv", _many_rows(40_000), "file size: got"),
    "csv-1001-rows": ("csv", _many_rows(1_001), "samples: got 1001; expected at most 1000"),
    "csv-1-khz": (
        "csv",
        _many_rows(900, 0.001),
        "header.sample_period_s: got 0.001; expected 0.1 s, the scenario's",
    ),
    "csv-too-long": (
        "csv",
        _many_rows(700, 0.1),
        "duration: got 69.9 s (700 samples x 0.1 s); expected at most 60 s",
    ),
    "csv-7-samples": ("csv", _many_rows(7), "samples: got 7; expected at least 8"),
    "csv-51-twists": ("csv", _extra_twists(48, 8), "twist files: got 51; expected at most 50"),
    "csv-set-too-big": ("csv", _extra_twists(9, 590), "samples: got"),
    "csv-duplicate-column": (
        "csv",
        _header(",".join(COLUMNS), ",".join(COLUMNS).replace("qw", "qz")),
        "columns: got 'qz'; expected each column once",
    ),
}


@pytest.mark.parametrize("case", list(HOSTILE), ids=list(HOSTILE))
def test_hostile_file(case, demos, tmp_path, scenario):
    """Each gets one line naming the file, the key and the value; fast; nothing else raised."""
    fmt, mutate, words = HOSTILE[case]
    save_demos(demos, tmp_path, fmt=fmt)
    mutate(tmp_path)
    t0 = time.process_time()  # CPU: a loaded machine stretches wall time
    with pytest.raises(DemoFileError) as err:
        load_demos(tmp_path, scenario("bolt_m30_nylon"))
    assert time.process_time() - t0 < 1.0
    msg = str(err.value)
    assert words in msg
    assert "\n" not in msg and len(msg) < 300 + len(str(tmp_path)), msg
    assert msg.startswith(str(tmp_path))
    assert "pickled data" not in msg[len(str(tmp_path)) :]


# --- the smallest set the loader accepts is one the learner can learn from -----------------------


def _cut(demo: Demonstration, n: int) -> Demonstration:
    return Demonstration(demo.t[:n], demo.position[:n], demo.quat_xyzw[:n], demo.phase, demo.meta)


def test_min_samples_is_the_learners(tmp_path, default_demos, scenario):
    """MIN_SAMPLES samples and MIN_TWIST_DEMOS twists load and pass the whole learn stage
    (DMP, candidates, spikes, DTW, GMM/BIC, GMR, transfer); one sample fewer is refused by
    the loader and by the twist learner alike."""
    from lab.learn.twist import learn_twist
    from lab.pipeline import prepare_skill

    sc = scenario("bolt_m30_nylon")
    full = default_demos(sc.name)
    small = DemoSet(
        tuple(_cut(d, MIN_SAMPLES) for d in full.approach),
        tuple(_cut(d, MIN_SAMPLES) for d in full.twist[:MIN_TWIST_DEMOS]),
    )
    save_demos(small, tmp_path / "min", sc)
    loaded = load_demos(tmp_path / "min", sc)
    skill = prepare_skill(sc, demos=loaded, demos_source="files")
    assert skill.twist.mean.shape == (MIN_SAMPLES, 6)
    assert np.isfinite(skill.twist.mean).all()
    assert np.isfinite(skill.dmp.rollout().Y).all()

    fewer = DemoSet(small.approach, tuple(_cut(d, MIN_SAMPLES - 1) for d in small.twist))
    with pytest.raises(DemoFileError, match=f"samples: got {MIN_SAMPLES - 1}; expected at least"):
        save_demos(fewer, tmp_path / "fewer", sc)
    with pytest.raises(ValueError, match=f"at least {MIN_SAMPLES} rows, got shape"):
        learn_twist([d.pose6() for d in fewer.twist])


def test_npz_variants_load(demos, tmp_path):
    """What numpy writes besides plain savez loads the same: compressed archives, big-endian,
    Fortran-ordered and float32 arrays; the data come back as float64."""
    save_demos(demos, tmp_path, fmt="npz")
    p = tmp_path / "twist_01.npz"
    with np.load(p) as z:
        a = {k: z[k] for k in z.files}
    np.savez_compressed(
        p,
        t=a["t"].astype(">f8"),
        position=np.asfortranarray(a["position"]),
        quat_xyzw=a["quat_xyzw"],
        rpy=a["rpy"],
        header=a["header"],
    )
    back = load_demos(tmp_path)
    assert back.same_data(demos)
    assert back.twist[1].t.dtype == np.float64
    np.savez(p, **{**a, "t": a["t"].astype(np.float32), "rpy": a["rpy"].astype(np.float32)})
    assert load_demos(tmp_path).twist[1].t.dtype == np.float64
