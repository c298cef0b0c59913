"""``lab demos SCENARIO.yaml --out DIR``: write the scripted demonstrations of a scenario.

Wired into ``lab/cli.py`` by the runner; kept here so the demo stage owns its command.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from lab.demo.demonstrator import DemonstrationError, demonstrate
from lab.demo.files import DemoFileError, Fmt, save_demos
from lab.rng import demo_rng
from lab.scenario import ScenarioError, load_scenario


class OutDirError(ValueError):
    """``--out`` cannot take demonstration files (one line, exit 2)."""


def check_out_dir(out: Path) -> None:
    """Raise :class:`OutDirError` when files could not be written under ``out``; creates nothing,
    so it can run before minutes of demonstrating."""
    existing = next(p for p in (out, *out.parents) if os.path.exists(p))
    if not os.path.isdir(existing):
        raise OutDirError(f"--out {out}: got {existing}, not a directory; expected a directory")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise OutDirError(f"--out {out}: got {existing}, not writable; expected a writable one")


def write_demos_command(
    scenario_path: str | Path, out_dir: str | Path, fmt: Fmt = "csv", seed: int | None = None
) -> int:
    """Run the demonstrator for one scenario and save its files; returns the exit code.

    0 on success; 2 on bad input (scenario file, an undemonstrable task, unwritable output),
    with a one-line ``error: ...`` on stderr.
    """
    try:
        sc = load_scenario(scenario_path, seed=seed)
        check_out_dir(Path(out_dir))  # before minutes of demonstrating, not after
        t0 = time.perf_counter()
        # The run's own demonstrator stream, so ``lab run --demos DIR`` reproduces ``lab run``.
        demos = demonstrate(sc, demo_rng(sc))
        paths = save_demos(demos, out_dir, sc, fmt=fmt)
    except (ScenarioError, DemonstrationError, DemoFileError, OutDirError) as exc:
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
