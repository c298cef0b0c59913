"""The recording's torque-angle plot: written from a report block and read back from disk."""

from __future__ import annotations

from pathlib import Path

import rerun as rr

from lab import record
from lab.record_tightening import ENTITY, log_tightening, tightening_views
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
    assert len(tightening_views("", True)) == 1
    assert tightening_views("", False) == []


def test_no_tightening_logs_nothing(tmp_path: Path) -> None:
    path = tmp_path / "t.rrd"
    with rr.RecordingStream("screwlab-test") as rec:
        rec.save(path)
        log_tightening(rec, None)
        rec.log("x", rr.TextLog("keep the file non-empty"))
    assert not any(ENTITY in k for k in record.entity_rows(path))
