"""``lab demos SCENARIO.yaml --out DIR``: write the scripted demonstrations of a scenario.

Wired into ``lab/cli.py`` by the runner; kept here so the demo stage owns its command.
"""

from __future__ import annotations

import errno
import os
import sys
import time
from pathlib import Path

from lab.demo.demonstrator import DemonstrationError, demonstrate
from lab.demo.files import DemoFileError, Fmt, save_demos
from lab.rng import demo_rng
from lab.scenario import ScenarioError, load_scenario


def _check_writable(out: Path) -> None:
    """Create ``out`` if needed; raise OSError when demonstrations could not be written there."""
    out.mkdir(parents=True, exist_ok=True)
    if not os.access(out, os.W_OK):
        raise PermissionError(errno.EACCES, "the directory is not writable", str(out))


def write_demos_command(
    scenario_path: str | Path, out_dir: str | Path, fmt: Fmt = "csv", seed: int | None = None
) -> int:
    """Run the demonstrator for one scenario and save its files; returns the exit code.

    0 on success; 2 on bad input (scenario file, an undemonstrable task, unwritable output),
    with a one-line ``error: ...`` on stderr.
    """
    try:
        sc = load_scenario(scenario_path, seed=seed)
        _check_writable(Path(out_dir))  # before minutes of demonstrating, not after
        t0 = time.perf_counter()
        # The run's own demonstrator stream, so ``lab run --demos DIR`` reproduces ``lab run``.
        demos = demonstrate(sc, demo_rng(sc))
        paths = save_demos(demos, out_dir, sc, fmt=fmt)
    except (ScenarioError, DemonstrationError, DemoFileError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: {out_dir}: cannot write demonstrations ({exc})", file=sys.stderr)
        return 2
    lengths = demos.lengths()
    print(
        f"{sc.name}: {len(lengths['approach'])} approach (samples {lengths['approach']}), "
        f"{len(lengths['twist'])} twist (samples {min(lengths['twist'])}-"
        f"{max(lengths['twist'])}) -> {len(paths)} files in {out_dir} "
        f"({time.perf_counter() - t0:.2f} s)"
    )
    return 0
