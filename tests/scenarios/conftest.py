"""Runs every scenario once per test session, end to end through the real ``lab run`` CLI.

Why a file lock: under ``pytest -n 2`` each xdist worker has its own session, and the runs are
the expensive part of the suite. The first worker to need them runs ``lab run scenarios/*.yaml
--jobs 2`` (two processes, one per core) in a directory shared by the workers; the others wait
on the lock and read the same outputs. A second, unrecorded run of one scenario into another
directory checks that the same scenario and seed give the same report, and ``lab demos`` followed
by ``lab run --demos`` checks that demonstration files reproduce the scripted run.
"""

from __future__ import annotations

import fcntl
import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from lab.paths import REPO_ROOT, SCENARIO_DIR

SCENARIO_FILES = sorted(SCENARIO_DIR.glob("*.yaml"))
#: The scenario run a second time for the determinism check (the quickest one).
REPEAT = "faucet_obstacle"


@dataclass(frozen=True)
class Runs:
    """Outputs of the session's runs."""

    out: Path
    repeat_out: Path
    repeat_name: str
    returncode: int
    stdout: str
    stderr: str
    repeat_returncode: int
    from_files_out: Path
    demos_returncode: int
    demos_stderr: str
    from_files_returncode: int
    from_files_stderr: str

    def report(self, name: str) -> dict[str, Any]:
        return json.loads((self.out / f"{name}.json").read_text())

    def recording(self, name: str) -> Path:
        return self.out / f"{name}.rrd"


def _shared_dir(factory: pytest.TempPathFactory) -> Path:
    base = factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def _env() -> dict[str, str]:
    return {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


def _lab(*args: str) -> subprocess.CompletedProcess[str]:
    """Run the real ``lab`` CLI and wait for it."""
    return subprocess.run(
        [sys.executable, "-m", "lab", *args],
        cwd=REPO_ROOT,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )


def _start(*args: str) -> subprocess.Popen[str]:
    """Start the real ``lab`` CLI without waiting (``communicate`` collects it)."""
    return subprocess.Popen(
        [sys.executable, "-m", "lab", *args],
        cwd=REPO_ROOT,
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


@pytest.fixture(scope="session")
def scenario_runs(tmp_path_factory: pytest.TempPathFactory) -> Runs:
    shared = _shared_dir(tmp_path_factory) / "screwlab_scenario_runs"
    shared.mkdir(exist_ok=True)
    done = shared / "done.json"
    with open(shared / "lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            if not done.exists():
                out, repeat = shared / "out", shared / "repeat"
                files = [str(f) for f in SCENARIO_FILES]
                main = _lab("run", *files, "--out", str(out), "--jobs", "2")
                one = str(SCENARIO_DIR / f"{REPEAT}.yaml")
                # in parallel (one core each): the same run again, and lab demos followed by
                # lab run --demos, which must reproduce the scripted run from the files
                demos, from_files = shared / "demos", shared / "from_files"
                again_p = _start("run", one, "--out", str(repeat), "--no-record")
                wrote = _lab("demos", one, "--out", str(demos))
                loaded = _lab(
                    "run", one, "--demos", str(demos), "--out", str(from_files), "--no-record"
                )
                out_again, err_again = again_p.communicate(timeout=900)
                again = subprocess.CompletedProcess(
                    again_p.args, again_p.returncode, out_again, err_again
                )
                done.write_text(
                    json.dumps(
                        {
                            "out": str(out),
                            "repeat_out": str(repeat),
                            "returncode": main.returncode,
                            "stdout": main.stdout,
                            "stderr": main.stderr,
                            "repeat_returncode": again.returncode,
                            "from_files_out": str(from_files),
                            "demos_returncode": wrote.returncode,
                            "demos_stderr": wrote.stderr,
                            "from_files_returncode": loaded.returncode,
                            "from_files_stderr": loaded.stderr,
                        }
                    )
                )
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
    d = json.loads(done.read_text())
    return Runs(
        out=Path(d["out"]),
        repeat_out=Path(d["repeat_out"]),
        repeat_name=REPEAT,
        returncode=d["returncode"],
        stdout=d["stdout"],
        stderr=d["stderr"],
        repeat_returncode=d["repeat_returncode"],
        from_files_out=Path(d["from_files_out"]),
        demos_returncode=d["demos_returncode"],
        demos_stderr=d["demos_stderr"],
        from_files_returncode=d["from_files_returncode"],
        from_files_stderr=d["from_files_stderr"],
    )
