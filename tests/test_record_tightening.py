"""The recording's torque-angle plot: written from a report block and read back from disk."""

from __future__ import annotations

from pathlib import Path

import rerun as rr

from lab import record
from lab.record_tightening import ENTITY, log_tightening, tightening_view
from lab.tightening_verdict import tightening_block

from .test_tightening_verdict import OK


def test_the_plot_is_written_and_has_its_tab(tmp_path: Path) -> None:
    path = tmp_path / "t.rrd"
    with rr.RecordingStream("screwlab-test") as rec:
        rec.save(path)
        log_tightening(rec, tightening_block(OK))
    rows = record.entity_rows(path)
    for part in ("measured_torque", "thread_torque", "marks", "marks/labels", "window", "stop"):
        assert rows[f"/{ENTITY}/{part}"]["static"] == 1, part
    assert "torque" in str(tightening_view("").name)


def test_no_tightening_logs_nothing(tmp_path: Path) -> None:
    path = tmp_path / "t.rrd"
    with rr.RecordingStream("screwlab-test") as rec:
        rec.save(path)
        log_tightening(rec, None)
        rec.log("x", rr.TextLog("keep the file non-empty"))
    assert not any(ENTITY in k for k in record.entity_rows(path))


def _view_names(container) -> list[str]:
    out = [str(getattr(container, "name", ""))]
    for child in getattr(container, "contents", []) or []:
        out.extend(_view_names(child))
    return out


def test_the_tab_is_in_the_layout_only_when_the_run_tightened() -> None:
    def names(tightened: bool) -> list[str]:
        return _view_names(record.layout("", record.LayoutHints(tightening=tightened)))

    assert any("tightening" in n for n in names(True))
    assert not any("tightening" in n for n in names(False))
