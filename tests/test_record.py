"""The Rerun recorder: what is logged is what is read back (entities and row counts), files are
written atomically, and bad files give one clear error. No viewer is ever opened."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from lab import record as rec

ARM = tuple(f"iiwa_joint_{i}" for i in range(1, 8))
FINGERS = ("finger_joint_left", "finger_joint_right")


def _data(n: int, *, n_twist: int = 4) -> rec.RecordingData:
    """A synthetic run with ``n`` samples on ``sim_time`` (fixed seed, no simulator)."""
    g = np.random.default_rng(7)
    t = np.arange(n) * 0.01
    q = np.zeros((n, 9))
    q[:, 1] = np.linspace(0.0, 0.5, n)
    q[:, 7:] = 0.02
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, 2, 3] = np.linspace(0.0, -0.003, n)
    L = 30
    cov = np.tile(np.diag([1e-6, 2e-6, 4e-6]), (L, 1, 1))
    return rec.RecordingData(
        scenario="synthetic",
        seed=3,
        verdict_md="# synthetic: PASS\n",
        provenance_md="# provenance\n",
        robot=rec.JointMotion(t, ARM + FINGERS, q),
        bodies=(
            rec.Body("lamp", (rec.Part("ellipsoid", np.array([0.05, 0.04, 0.06])),), np.eye(4)),
            rec.Body(
                "bolt",
                (
                    rec.Part("cylinder", np.array([0.02, 0.02, 0.01])),
                    rec.Part("box", np.array([0.01, 0.01, 0.01])),
                ),
                np.eye(4),
                t=t,
                T_base_body_t=T,
            ),
            rec.Body(
                "head",
                (
                    rec.Part(
                        "mesh",
                        np.ones(3) * 0.01,
                        vertices=np.array([[0, 0, 0], [0.01, 0, 0], [0, 0.01, 0.0]]),
                        faces=np.array([[0, 1, 2]]),
                    ),
                ),
                np.eye(4),
            ),
        ),
        tcp_t=t,
        tcp_positions=g.random((n, 3)),
        demos_approach=(g.random((40, 3)),),
        demos_twist=tuple(g.random((80, 3)) for _ in range(n_twist)),
        gmr=rec.GMRBand(g.random((L, 3)), cov),
        candidates=tuple(
            rec.CandidatePath(m, g.random((50, 3)), m != "none", m == "volume_dynamic")
            for m in rec.METHOD_COLORS
        ),
        profile=rec.Profile(
            raw=tuple(g.random((80, 2)) for _ in range(n_twist)),
            aligned=tuple(g.random((L, 2)) for _ in range(n_twist)),
            mean=g.random((L, 2)),
            gmr=g.random((L, 2)),
            gmr_sigma_deg=np.ones(L),
        ),
        series=(
            rec.Series("clearance/min_m", t, np.ones(n)),
            rec.Series("joints/A1", t, np.ones((n, 3)), ("q", "lower", "upper")),
        ),
    )


@pytest.mark.parametrize("n", [1, 57, 600], ids=["one-sample", "n57", "n600"])
def test_rows_read_back_equal_rows_logged(tmp_path: Path, n: int) -> None:
    path = rec.write_recording(tmp_path / "synthetic.rrd", _data(n))
    rows = rec.entity_rows(path)
    for j in ARM + FINGERS:
        assert rows[f"/robot/joints/{j}"]["temporal"] == n, j
    assert rows["/series/clearance/min_m"]["temporal"] == n
    assert rows["/series/joints/A1"] == {"static": 1, "temporal": n}  # + its SeriesLines names
    assert rows["/world/bodies/bolt"]["temporal"] == n
    assert rows["/world/tcp/point"]["temporal"] == n
    for m in rec.METHOD_COLORS:
        assert rows[f"/world/candidates/{m}"]["static"] == 1
    for e in (
        "/world/bodies/lamp/ellipsoid",
        "/world/bodies/bolt/cylinder",
        "/world/bodies/bolt/box",
        "/world/bodies/head/mesh_0",
        "/world/demos/approach/raw",
        "/world/demos/twist/raw",
        "/world/skill/gmr/mean",
        "/world/skill/gmr/band",
        "/plots/twist/raw",
        "/plots/twist/aligned",
        "/plots/twist/gmr",
        "/plots/twist/gmr_band",
        "/verdict",
        "/provenance",
        "/robot/base",
        "/tf_static",
    ):
        assert rows[e]["static"] >= 1, e
    # the URDF came in through the built-in loader, once, as static geometry
    assert any(k.startswith("/iiwa7_r800_2f85/visual_geometries/") for k in rows)
    assert all(v["temporal"] == 0 for k, v in rows.items() if k.startswith("/iiwa7"))


def test_one_timeline_and_a_blueprint(tmp_path: Path) -> None:
    path = rec.write_recording(tmp_path / "s.rrd", _data(20))
    reader = RrdReader(path)
    timelines = {tl for c in reader.stream() for tl in c.timeline_names}
    assert timelines == {rec.TIMELINE}
    assert reader.blueprints(), "the default blueprint is missing"


def test_values_survive_the_round_trip(tmp_path: Path) -> None:
    d = _data(25)
    path = rec.write_recording(tmp_path / "s.rrd", d)
    got = {}
    for c in RrdReader(path).stream():
        if c.entity_path == "/verdict":
            got["verdict"] = c.to_record_batch().to_pydict()["TextDocument:text"][0][0]
        if c.entity_path == "/series/joints/A1" and not c.is_static:
            got["a1"] = np.array(c.to_record_batch().to_pydict()["Scalars:scalars"])
    assert got["verdict"] == d.verdict_md
    np.testing.assert_array_equal(got["a1"], np.asarray(d.series[1].values))


def test_twist_demos_are_all_there(tmp_path: Path) -> None:
    """One strip per demonstration: dropping one would change the instance count."""
    path = rec.write_recording(tmp_path / "s.rrd", _data(5, n_twist=7))
    for c in RrdReader(path).stream():
        if c.entity_path == "/world/demos/twist/raw":
            strips = c.to_record_batch().to_pydict()["LineStrips3D:strips"][0]
            assert len(strips) == 7


def test_failed_write_keeps_the_previous_recording(tmp_path: Path) -> None:
    path = rec.write_recording(tmp_path / "s.rrd", _data(10))
    before = path.read_bytes()
    bad = _data(10)
    object.__setattr__(
        bad, "robot", rec.JointMotion(np.zeros(2), ("no_such_joint",), np.zeros((2, 1)))
    )
    with pytest.raises(ValueError, match="no_such_joint"):
        rec.write_recording(path, bad)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["s.rrd"], "a temp file was left behind"


def test_series_length_mismatch_is_an_error(tmp_path: Path) -> None:
    d = _data(10)
    object.__setattr__(d, "series", (rec.Series("x/y", np.arange(10.0), np.ones(9)),))
    with pytest.raises(ValueError, match="9 values for 10 times"):
        rec.write_recording(tmp_path / "s.rrd", d)


@pytest.mark.parametrize(
    ("name", "content", "match"),
    [
        ("missing.rrd", None, "no such recording file"),
        ("report.json", b"{}", "expected a Rerun .rrd file"),
        ("garbage.rrd", b"this is not a recording at all" * 10, "not a readable Rerun recording"),
        ("empty.rrd", b"", "not a readable Rerun recording|holds no recording"),
    ],
    ids=["missing", "not-rrd", "garbage", "empty"],
)
def test_check_recording_rejects_bad_files(
    tmp_path: Path, name: str, content: bytes | None, match: str
) -> None:
    p = tmp_path / name
    if content is not None:
        p.write_bytes(content)
    with pytest.raises(rec.RecordingError, match=match):
        rec.check_recording(p)


@pytest.mark.parametrize("web", [False, True], ids=["native", "web"])
def test_viewer_command(tmp_path: Path, web: bool) -> None:
    cmd = rec.viewer_command(tmp_path / "x.rrd", web=web)
    assert Path(cmd[0]).name == "rerun"
    assert cmd[-1] == str(tmp_path / "x.rrd")
    assert ("--web-viewer" in cmd) is web
