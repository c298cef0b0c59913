"""The campaign's run files: ``DIR/runs/<run_id>.json`` (+ ``.rrd``), written atomically.

A run's JSON report is its completion mark: it is written last, by temp file + rename, so a
file under its final name is always whole. ``--resume`` trusts exactly that: a report that
parses, carries the report schema and the run's own id and seed is done; anything else
(missing, truncated temp file, another run's) is run again.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from lab import report as rep
from lab.campaign.plan import RunSpec

SCHEMA = "screwlab.report/1"


def _write_bytes_atomic(path: Path, data: bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


class RunStore:
    """Reads and writes the per-run files of one campaign directory."""

    def __init__(self, out: Path) -> None:
        self.dir = Path(out) / "runs"

    def json_path(self, run_id: str) -> Path:
        return self.dir / f"{run_id}.json"

    def rrd_path(self, run_id: str) -> Path:
        return self.dir / f"{run_id}.rrd"

    def write(self, run: RunSpec, report: dict[str, Any], rrd: bytes | None) -> Path:
        """Recording first, report last (the report's presence means the run is complete)."""
        if rrd is not None:
            _write_bytes_atomic(self.rrd_path(run.run_id), rrd)
        return rep.write_json_atomic(self.json_path(run.run_id), {"run_id": run.run_id, **report})

    def load_complete(self, run: RunSpec) -> dict[str, Any] | None:
        """The run's report if it is complete and is this run's, else None."""
        path = self.json_path(run.run_id)
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError):
            return None
        ok = (
            isinstance(data, dict)
            and data.get("schema") == SCHEMA
            and data.get("run_id") == run.run_id
            and data.get("seed") == run.seed
            and isinstance(data.get("passed"), bool)
        )
        return data if ok else None
