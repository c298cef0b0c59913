"""Demonstration files: exact CSV/NPZ round trips, atomic saving, and one clear error per kind
of bad file (file and row named)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lab.demo.data import Demonstration, DemoSet
from lab.demo.files import DemoFileError, load_demo_file, load_demos, save_demos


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
    with pytest.raises(DemoFileError, match=r"twist_00\.csv: row 6: NaN"):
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
    "missing-column": (_drop_column("qw"), "twist_01.csv", 9, "missing column(s) qw"),
    "non-monotonic-time": (_swap_times, "twist_01.csv", 16, "time not increasing"),
    "nan": (_edit_cell(2, "nan"), "twist_01.csv", 15, "NaN or infinite"),
    "inf": (_edit_cell(3, "inf"), "twist_01.csv", 15, "NaN or infinite"),
    "not-a-number": (_edit_cell(3, "0,3x"), "twist_01.csv", 15, "values, expected"),
    "garbage-cell": (_edit_cell(3, "abc"), "twist_01.csv", 15, "'abc' is not a number"),
    "sampling-interval": (_edit_cell(0, "0.56"), "twist_01.csv", 15, "sampling interval"),
    "non-unit-quaternion": (_edit_cell(7, "0.5"), "twist_01.csv", 15, "quaternion norm"),
    "millimetres": (_scale_positions, "twist_01.csv", 10, "millimetres"),
    "rpy-disagrees": (_edit_cell(10, "1.0"), "twist_01.csv", 15, "disagree with the quat"),
    "phase-mismatch": (
        _header("# phase: twist", "# phase: approach"),
        "twist_01.csv",
        None,
        "phase mismatch",
    ),
    "index-mismatch": (_header("# index: 1", "# index: 4"), "twist_01.csv", None, "index mismatch"),
    "missing-period": (
        _header("# sample_period_s: 0.1", None),
        "twist_01.csv",
        None,
        "'sample_period_s' is missing",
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
        "only 'base'",
    ),
    "no-approach": (_unlink("approach_00.csv"), "", None, "no approach demonstration"),
    "too-few-twists": (
        _unlink("twist_00.csv", "twist_02.csv"),
        "",
        None,
        "1 twist demonstration(s); at least 2",
    ),
    "duplicate": (_copy_as_npz, "twist_01.npz", None, "duplicate of twist_01.csv"),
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
    with pytest.raises(DemoFileError, match="recorded for scenario 'bolt_m30_nylon'"):
        load_demos(tmp_path, scenario("bottle_cap"))


def test_mixed_sample_periods(demos, tmp_path):
    d = demos.twist[1]
    other = Demonstration(
        d.t * 2, d.position, d.quat_xyzw, "twist", {**d.meta, "sample_period_s": 0.2}
    )
    save_demos(DemoSet(demos.approach, (demos.twist[0], other, demos.twist[2])), tmp_path)
    with pytest.raises(DemoFileError, match=r"twist_01\.csv: sample_period_s 0.2 differs"):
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
        ({"quat_xyzw": None}, None, "missing array(s) quat_xyzw"),
        ({"header": np.array("[1, 2]")}, None, "not a JSON mapping"),
        ({"position": np.zeros((3, 3))}, None, "has shape (3, 3)"),
        ({"t": np.r_[0.0, 0.1, 0.05, np.arange(3, 78) * 0.1]}, 3, "time not increasing"),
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
    with pytest.raises(DemoFileError, match="not a readable NPZ"):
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
    with pytest.raises(DemoFileError, match="not a directory"):
        load_demos(tmp_path / "missing")


def test_demofile_error_message():
    e = DemoFileError("a/twist_03.csv", 12, "NaN or infinite value")
    assert str(e) == "a/twist_03.csv: row 12: NaN or infinite value"
    assert str(DemoFileError("a", None, "x")) == "a: x"
