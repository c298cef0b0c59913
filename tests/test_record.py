"""The Rerun recorder: what is logged is what is read back (entities and row counts), files are
written atomically, and bad files give one clear error. No viewer is ever opened."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rerun.blueprint as rrb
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
        plots=(
            rec.Plot(
                "clearance",
                (
                    rec.Line("clearance", t, np.linspace(50.0, 12.0, n)),
                    rec.Line("margin", t[[0, -1]], np.full(2, 10.0), rec.LIMIT_COLOR),
                ),
            ),
            rec.Plot(
                "joints/A1",
                (
                    rec.Line("A1", t, np.linspace(0.0, 30.0, n)),
                    rec.Line(
                        "limits",
                        t[[0, -1]],
                        np.array([[-170.0, 170.0], [-170.0, 170.0]]),
                        rec.LIMIT_COLOR,
                        names=("lower", "upper"),
                    ),
                ),
            ),
        ),
        phases=(rec.Phase(0.0, "approach"), rec.Phase(t[-1] / 2, "twist (grip 1)")),
        focus=np.array([0.5, 0.0, 0.1]),
    )


@pytest.mark.parametrize("n", [1, 57, 600], ids=["one-sample", "n57", "n600"])
def test_rows_read_back_equal_rows_logged(tmp_path: Path, n: int) -> None:
    path = rec.write_recording(tmp_path / "synthetic.rrd", _data(n))
    rows = rec.entity_rows(path)
    for j in ARM + FINGERS:
        assert rows[f"/robot/joints/{j}"]["temporal"] == n, j
    assert rows["/series/clearance/clearance"] == {"static": 1, "temporal": n}  # + SeriesLines
    assert rows["/series/joints/A1/A1"]["temporal"] == n
    # both limits in one entity, two samples: a constant costs two rows, not n
    assert rows["/series/joints/A1/limits"] == {"static": 1, "temporal": 2}
    assert rows["/world/bodies/bolt"]["temporal"] == n
    assert rows["/world/tcp/point"]["temporal"] == n
    assert rows["/world/tcp/trail"]["temporal"] == n  # one segment per sample: it grows
    assert rows["/phases"]["temporal"] == rows["/events"]["temporal"] == 2
    for m in rec.METHOD_COLORS:
        assert rows[f"/world/candidates/{m}"]["static"] == 1
        assert rows[f"/world/candidates/{m}/label"]["static"] == 1
    for e in (
        "/world/bodies/lamp/ellipsoid",
        "/world/bodies/bolt/cylinder",
        "/world/bodies/bolt/box",
        "/world/bodies/head/mesh_0",
        "/world/demos/approach/raw",
        "/world/demos/twist/raw",
        "/world/skill/gmr/mean",
        "/world/skill/gmr/band",
        "/plots/twist/angle/raw",
        "/plots/twist/angle/aligned",
        "/plots/twist/angle/gmr",
        "/plots/twist/angle/gmr_band",
        "/plots/twist/angle/axes/labels",
        "/plots/twist/deviation/gmr_band",
        "/plots/twist/deviation/axes/lines",
        "/key/bars",
        "/key/names",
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
        if c.entity_path == "/series/joints/A1/A1" and not c.is_static:
            got["a1"] = np.array(c.to_record_batch().column("Scalars:scalars").to_pylist())
    assert got["verdict"] == d.verdict_md
    np.testing.assert_array_equal(got["a1"][:, 0], np.asarray(d.plots[1].lines[0].values))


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
    object.__setattr__(d, "plots", (rec.Plot("x", (rec.Line("y", np.arange(10.0), np.ones(9)),)),))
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


# -- the blueprint, read back from the file ---------------------------------------------------


def _blueprint(path: Path) -> dict[str, object]:
    """Views (kind, name, origin), panel states and per-entity overrides of a file's blueprint."""
    reader = RrdReader(path)
    (store,) = reader.blueprints()
    views: list[tuple[str, str, str]] = []
    panels: dict[str, int] = {}
    overrides: dict[str, set[str]] = {}
    viewport: dict[str, object] = {}
    for c in reader.stream(store=store):
        b = c.to_record_batch()
        cols = set(b.schema.names)
        if "ViewBlueprint:class_identifier" in cols:
            for kind, name, origin in zip(
                b.column("ViewBlueprint:class_identifier").to_pylist(),
                b.column("ViewBlueprint:display_name").to_pylist(),
                b.column("ViewBlueprint:space_origin").to_pylist(),
                strict=True,
            ):
                views.append((kind[0], name[0], origin[0]))
        if "PanelBlueprint:state" in cols or "TimePanelBlueprint:state" in cols:
            col = (
                "PanelBlueprint:state"
                if "PanelBlueprint:state" in cols
                else "TimePanelBlueprint:state"
            )
            panels[c.entity_path] = b.column(col).to_pylist()[-1][0]
        if "/ViewContents/overrides/" in c.entity_path:
            entity = "/" + c.entity_path.split("/ViewContents/overrides/", 1)[1]
            entity = entity.split("/visualizers")[0]
            overrides.setdefault(entity, set()).update(n for n in cols if ":" in n)
        if "ViewportBlueprint:auto_layout" in cols:
            viewport["auto_layout"] = b.column("ViewportBlueprint:auto_layout").to_pylist()[-1][0]
    return {"views": views, "panels": panels, "overrides": overrides, "viewport": viewport}


def _view_properties(path: Path) -> dict[str, dict[str, object]]:
    """Per view origin, its blueprint properties (``Archetype:field`` -> last value)."""
    reader = RrdReader(path)
    (store,) = reader.blueprints()
    origin_of: dict[str, str] = {}
    props: dict[str, dict[str, object]] = {}
    for c in reader.stream(store=store):
        parts = c.entity_path.strip("/").split("/")
        if len(parts) < 2 or parts[0] != "view":
            continue
        b = c.to_record_batch()
        if len(parts) == 2 and "ViewBlueprint:space_origin" in b.schema.names:
            origin_of[parts[1]] = b.column("ViewBlueprint:space_origin").to_pylist()[-1][0]
        elif len(parts) == 3:
            for n in b.schema.names:
                if ":" in n:
                    props.setdefault(parts[1], {})[n] = b.column(n).to_pylist()[-1]
    return {origin_of[k]: v for k, v in props.items() if k in origin_of}


def test_blueprint_has_every_view_with_units(tmp_path: Path) -> None:
    bp = _blueprint(rec.write_recording(tmp_path / "s.rrd", _data(30)))
    views = {origin: (kind, name) for kind, name, origin in bp["views"]}
    assert views["/"][0] == "3D"
    assert views["/series/clearance"] == ("TimeSeries", "clearance [mm] vs margin")
    assert views["/series/joints/A1"] == ("TimeSeries", "A1 [deg] vs limits")
    for origin, (kind, name) in views.items():
        if kind == "TimeSeries":
            assert "[" in name and "]" in name, f"{origin}: no unit in {name!r}"
    assert views["/plots/twist/angle"][0] == "2D" and "[deg]" in views["/plots/twist/angle"][1]
    assert views["/plots/twist/deviation"][0] == "2D"
    assert views["/key"] == ("2D", "colour key")
    assert views["/phases"][0] == "StateTimeline"
    assert views["/events"][0] == "TextLog"
    assert views["/verdict"][0] == views["/provenance"][0] == "TextDocument"
    # the layout is the blueprint's: side panels collapsed, no heuristics
    assert bp["panels"]["/blueprint_panel"] == bp["panels"]["/selection_panel"] == 2  # collapsed
    assert bp["viewport"]["auto_layout"] is False
    # the TCP trail is shown from the start up to the cursor; collision shapes are hidden
    assert "VisibleTimeRanges:ranges" in bp["overrides"]["/world/tcp/trail"]
    assert "EntityBehavior:visible" in bp["overrides"]["/iiwa7_r800_2f85/collision_geometries"]


def test_a_run_without_execution_has_no_plots_in_its_blueprint(tmp_path: Path) -> None:
    d = _data(5)
    object.__setattr__(d, "plots", ())
    object.__setattr__(d, "phases", ())
    bp = _blueprint(rec.write_recording(tmp_path / "s.rrd", d))
    kinds = {kind for kind, _, _ in bp["views"]}
    assert "TimeSeries" not in kinds and "StateTimeline" not in kinds and "3D" in kinds


def test_colours_are_fixed_and_distinct(tmp_path: Path) -> None:
    path = rec.write_recording(tmp_path / "s.rrd", _data(10))
    colors: dict[str, list[int]] = {}
    for c in RrdReader(path).stream():
        b = c.to_record_batch()
        for col in ("LineStrips3D:colors", "SeriesLines:colors"):
            if col in b.schema.names:
                colors[c.entity_path] = b.column(col).to_pylist()[0]

    def rgb(packed: int) -> tuple[int, int, int]:
        return ((packed >> 24) & 255, (packed >> 16) & 255, (packed >> 8) & 255)

    for m, want in rec.METHOD_COLORS.items():
        assert rgb(colors[f"/world/candidates/{m}"][0]) == want, m
    assert len(set(rec.METHOD_COLORS.values())) == 6
    others = {rec.OBSTACLE_COLOR, rec.TCP_COLOR, rec.GMR_COLOR, rec.DEMO_COLOR}
    assert not others & set(rec.METHOD_COLORS.values())
    assert [rgb(c) for c in colors["/series/joints/A1/limits"]] == [rec.LIMIT_COLOR] * 2
    assert rgb(colors["/series/joints/A1/A1"][0]) == rec.MEASURED_COLOR


def test_robot_primitives_are_solid(tmp_path: Path) -> None:
    """Every URDF visual the loader draws as a primitive gets a fill mode (solid, not wires)."""
    path = rec.write_recording(tmp_path / "s.rrd", _data(3))
    shapes, filled = set(), set()
    for c in RrdReader(path).stream():
        if "/visual_geometries/" not in c.entity_path:
            continue
        names = c.to_record_batch().schema.names
        if any(n.endswith((":radii", ":half_sizes")) for n in names):
            shapes.add(c.entity_path)
        if any(n.endswith(":fill_mode") for n in names):
            filled.add(c.entity_path)
    assert len(shapes) >= 10 and shapes == filled


# -- what the builder makes of a run ----------------------------------------------------------


def _trace(phases: list[tuple[str, int]]):  # type: ignore[no-untyped-def]
    from types import SimpleNamespace

    from lab.measurements import PHASES

    idx = np.concatenate([np.full(n, PHASES.index(p)) for p, n in phases])
    k = len(idx)
    return SimpleNamespace(
        sim_time=np.arange(k) * 0.1,
        q=np.zeros((k, 7)),
        fingers=np.zeros((k, 2)),
        tcp_pos=np.zeros((k, 3)),
        object_angle=np.linspace(0.0, 1.0, k),
        object_advance=np.linspace(0.0, -1e-3, k),
        slip=np.zeros(k),
        joint_torque=np.zeros((k, 7)),
        grip_force=np.where(np.isin(idx, [3, 4, 7]), 60.0, 0.0),
        clearance=np.full(k, np.inf),
        phase=idx,
        phases=PHASES,
    )


REGRASP = [
    ("approach", 3),
    ("settle", 1),
    ("descend", 2),
    ("close", 2),
    ("twist", 4),
    ("release", 1),
    ("turn_back", 2),
    ("regrip", 1),
    ("twist", 3),
    ("release", 1),
    ("retract", 2),
]


def _results(trace):  # type: ignore[no-untyped-def]
    from types import SimpleNamespace

    from lab.scenario import load_scenario

    figures = SimpleNamespace(
        joint_lower_deg=(-170.0,) * 7,
        joint_upper_deg=(170.0,) * 7,
        max_joint_torque_nm=(176.0,) * 7,
    )
    return SimpleNamespace(
        scenario=load_scenario("scenarios/bottle_cap.yaml"),
        execution=SimpleNamespace(trace=trace, figures=figures),
    )


def test_phases_name_grips_and_regrasps() -> None:
    phases = rec._phases(_results(_trace(REGRASP)))
    assert [p.label for p in phases] == [
        "approach",
        "settle",
        "descend",
        "close",
        "twist (grip 1)",
        "regrasp 1: release",
        "regrasp 1: turn back",
        "regrasp 1: regrip",
        "twist (grip 2)",
        "release",
        "retract",
    ]
    assert [p.t for p in phases][:3] == pytest.approx([0.0, 0.3, 0.4])


def test_each_quantity_has_its_plot_and_commanded_force_only_while_closed() -> None:
    res = _results(_trace(REGRASP))
    plots = {p.path: p for p in rec._plots(res)}
    assert set(plots) == {
        "twist/turned_angle",
        "twist/advance",
        "twist/slip",
        "grip/force",
        *(f"joints/A{j}" for j in range(1, 8)),
        *(f"torques/A{j}" for j in range(1, 8)),
    }, "no obstacle: no clearance plot"
    assert all(p in rec.PLOT_TITLES for p in plots)
    force = {ln.name: ln for ln in plots["grip/force"].lines}
    names = np.asarray(res.execution.trace.phases)[res.execution.trace.phase]
    closed = np.isin(names, ["close", "twist", "regrip"])
    cmd = force["commanded"].values
    assert np.all(np.isnan(cmd[~closed])) and np.all(cmd[closed] == res.scenario.grasp.force_n)
    target = {ln.name: ln for ln in plots["twist/turned_angle"].lines}["target"]
    assert target.color == rec.LIMIT_COLOR and np.all(target.values == 360.0)


def test_verdict_times_are_on_sim_time() -> None:
    from types import SimpleNamespace

    from lab.execution.paths import retime
    from lab.execution.phases import APPROACH_SPEED_FRACTION

    t = np.linspace(0.0, 10.0, 50)
    q = np.outer(np.sin(np.pi * t / 20.0), np.ones(7))
    checks = {"none": SimpleNamespace(t=t, q=q), "steering": SimpleNamespace(t=t, q=q[:, :3])}
    reason = "gripper_base penetrates obstacle 'lamp' by ≥ 27.3 mm at t = 3.04 s"
    report = {
        "approach": {
            "candidates": [
                {"method": "none", "selected": False, "reasons": [reason]},
                {"method": "steering", "selected": True, "reasons": [reason]},
            ]
        }
    }
    res = SimpleNamespace(checked=SimpleNamespace(checks=checks))
    out = rec._on_sim_time(res, report)
    vmax = np.radians([98, 98, 100, 130, 140, 180, 180])
    scale = retime(t, q, vmax, APPROACH_SPEED_FRACTION).t[-1] / 10.0
    none, steering = out["approach"]["candidates"]
    assert none["reasons"] == [
        reason.replace("at t = 3.04 s", f"at sim_time {3.04 * scale:.2f} s if executed")
    ]
    assert steering["reasons"] == [reason.replace("at t = 3.04", "at plan time 3.04")]
    assert report["approach"]["candidates"][0]["reasons"] == [reason], "the report is unchanged"


def test_plots_have_set_ranges_that_hold_their_limits_clear_of_the_border(tmp_path: Path) -> None:
    """A limit at the data's edge would sit on the plot's border and read as an axis: every
    range is set in the blueprint, the clearance plot's from below zero, with the margin and
    the lines inside it; each legend is put in the corner the lines leave empty."""
    path = rec.write_recording(tmp_path / "s.rrd", _data(40))
    props = _view_properties(path)
    lo, hi = props["/series/clearance"]["ScalarAxis:range"][0]
    assert lo < 0.0 < 10.0 < 50.0 < hi  # zero, the 10 mm margin, the 50 mm start
    assert 10.0 - lo > 0.05 * (hi - lo), "the margin must stand clear of the bottom"
    lo, hi = props["/series/joints/A1"]["ScalarAxis:range"][0]
    assert lo < -170.0 and hi > 170.0
    # clearance falls from top left to bottom right, the margin lies low: top right is empty
    corner = props["/series/clearance"]["PlotLegend:corner"][0]
    assert corner == rrb.components.Corner2D.RightTop.value


def test_layout_hints_are_stored_and_read_back(tmp_path: Path) -> None:
    d = _data(12)
    path = rec.write_recording(tmp_path / "s.rrd", d)
    hints = rec.hints_in(path)
    assert hints == rec.layout_hints(d)
    assert [p.path for p in hints.plots] == ["clearance", "joints/A1"]
    assert hints.profile and hints.phases and hints.focus == (0.5, 0.0, 0.1)


def test_the_camera_looks_at_the_object_from_beside_the_arm(tmp_path: Path) -> None:
    props = _view_properties(rec.write_recording(tmp_path / "s.rrd", _data(5)))
    eye = props["/"]
    target = np.asarray(eye["EyeControls3D:look_target"][0])
    position = np.asarray(eye["EyeControls3D:position"][0])
    np.testing.assert_allclose(target, [0.5, 0.0, 0.1], atol=1e-6)
    # far enough for the whole arm (0.8 m reach), from above
    assert 1.0 <= np.linalg.norm(position - target) <= 2.0 and position[2] > target[2] + 0.3


def test_the_colour_key_names_hang_under_their_bars_in_dark_text(tmp_path: Path) -> None:
    path = rec.write_recording(tmp_path / "s.rrd", _data(5))
    got = {}
    for c in RrdReader(path).stream():
        if c.entity_path in ("/key/bars", "/key/names"):
            got[c.entity_path] = c.to_record_batch().to_pydict()
    strips = got["/key/bars"]["LineStrips2D:strips"][0]
    names = got["/key/names"]
    points = np.asarray(names["Points2D:positions"][0])
    labels = names["Points2D:labels"][0]
    assert len(strips) == len(points) == len(labels) == len(rec.METHOD_COLORS) + 5
    assert "volume_dynamic: selected" in labels and "none: infeasible" in labels
    for strip, (x, y) in zip(strips, points, strict=True):
        (x0, y0), (x1, y1) = strip
        assert y0 == y1 and x0 < x < x1, "the name is centred on its bar"
        assert y > y0, "the name hangs below its bar (2-D views point y down)"
    (color,) = names["Points2D:colors"][0]
    assert max((color >> 24) & 255, (color >> 16) & 255, (color >> 8) & 255) < 80, "dark text"
    rows = sorted(y for (_, y), _ in strips)
    assert min(np.diff(rows)) >= 2.0, "room for a line of text between two bars"


@pytest.mark.parametrize("start_y", [0.3, -0.3], ids=["ccw", "cw"])
def test_the_camera_looks_from_the_side_the_approach_starts_on(
    tmp_path: Path, start_y: float
) -> None:
    """The arm stands between base and object: seen from the other side, it hides the approach."""
    d = _data(5)
    object.__setattr__(d, "approach_start", np.array([0.5, start_y, 0.4]))
    props = _view_properties(rec.write_recording(tmp_path / "s.rrd", d))
    eye = np.asarray(props["/"]["EyeControls3D:position"][0])
    f = np.array([0.5, 0.0, 0.1])
    side = f[0] * (eye - f)[1] - f[1] * (eye - f)[0]  # z of base-to-object x object-to-eye
    assert np.sign(side) == np.sign(start_y)


def test_a_candidate_is_drawn_as_checked_when_a_detour_variant_stood_for_it() -> None:
    from types import SimpleNamespace

    planned = SimpleNamespace(Y=np.zeros((3, 3)))
    detour = SimpleNamespace(Y=np.ones((3, 3)))
    assert rec._checked_path(planned, SimpleNamespace(candidate=detour)) is detour.Y
    assert rec._checked_path(planned, SimpleNamespace(candidate=None)) is planned.Y
    assert rec._checked_path(planned, None) is planned.Y
