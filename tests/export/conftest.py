"""One export of a bolt scenario per test session, shared by the export tests.

Why a file lock: under ``pytest -n 2`` each xdist worker has its own session, and the export
(re-plan, TOPP-RA, the played file) is the expensive part. The first worker to need it plans
the export once, writes it in all three formats from that one plan (``ros2`` with its
certificate and played file, ``csv`` and ``json`` from the same samples), in a directory the
workers share; the others wait on the lock and read the same files.
"""

from __future__ import annotations

import fcntl
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from lab.paths import SCENARIO_DIR

BOLT = SCENARIO_DIR / "bolt_m30_nylon.yaml"


@dataclass(frozen=True)
class Exported:
    """The shared export: its directory, the ros2 run's exit code, and the file names."""

    out: Path
    returncode: int

    @property
    def yaml(self) -> Path:
        return self.out / "bolt_m30_nylon.joint_trajectory.yaml"

    @property
    def csv(self) -> Path:
        return self.out / "bolt_m30_nylon.trajectory.csv"

    @property
    def json(self) -> Path:
        return self.out / "bolt_m30_nylon.trajectory.json"

    def replanned(self) -> dict[str, Any]:
        return json.loads((self.out / "replanned.json").read_text())

    def certificate(self) -> dict[str, Any]:
        return json.loads((self.out / "bolt_m30_nylon.ros2.certificate.json").read_text())


def _shared_dir(factory: pytest.TempPathFactory) -> Path:
    base = factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@pytest.fixture(scope="session")
def exported(tmp_path_factory: pytest.TempPathFactory) -> Exported:
    out = _shared_dir(tmp_path_factory) / "export-bolt"
    out.mkdir(parents=True, exist_ok=True)
    done = out / "returncode"
    with open(out / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():
            from lab.export.command import plan_export, write_export
            from lab.export.formats import write_trajectory

            planned = plan_export(BOLT, rate_hz=200.0)
            code = write_export(planned, "ros2", out)
            for fmt in ("csv", "json"):
                write_trajectory(planned.trajectory, out, fmt)
            rp = planned.replanned
            (out / "replanned.json").write_text(
                json.dumps(
                    {
                        "candidates": list(rp.candidates),
                        "method": rp.approach.method,
                        "regrasps": rp.twist.regrasps,
                    }
                )
            )
            done.write_text(str(code))
    return Exported(out, int(done.read_text()))
