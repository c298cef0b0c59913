"""Export scenarios under several seeds and play each exported file: pass counts and figures.

Prints JSON: per scenario and seed the trajectory's duration, peak speed and acceleration
ratios, least clearance to the obstacles, spline overshoot, the played file's verdict and
failures, and the export's CPU seconds (the playback not counted)::

    .venv/bin/python bench/export.py scenarios/bolt_m30_nylon.yaml --seeds 1-3
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import tempfile
import time
from pathlib import Path

from lab.export.command import plan_export, write_export


def _seeds(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scenarios", nargs="+", type=Path)
    p.add_argument("--seeds", default="1-3")
    p.add_argument("--format", default="csv", choices=("ros2", "csv", "json"))
    args = p.parse_args()
    out: dict[str, dict[str, object]] = {}
    for f in args.scenarios:
        for seed in _seeds(args.seeds):
            with tempfile.TemporaryDirectory() as d:
                cpu0 = time.process_time()
                try:
                    planned = plan_export(f, rate_hz=200.0, seed=seed)
                except ValueError as exc:
                    out[f"{f.stem}@{seed}"] = {"refused": str(exc)}
                    continue
                with contextlib.redirect_stdout(sys.stderr):  # stdout carries the JSON
                    write_export(planned, args.format, Path(d), cpu0=cpu0)
                cert_file = next(Path(d).glob("*.certificate.json"))
                c = json.loads(cert_file.read_text())
            out[f"{f.stem}@{seed}"] = {
                "duration_s": c["duration_s"],
                "peak_speed_ratio": max(c["peak_ratio"]["velocity"].values()),
                "peak_accel_ratio": max(c["peak_ratio"]["acceleration"].values()),
                "min_clearance_m": c["clearance"]["obstacles"]["min_m"],
                "overshoot_tcp_mm": c["spline_overshoot"]["tcp_mm"],
                "passed": c["simulated"]["passed"],
                "failures": c["simulated"]["failures"],
                "export_cpu_s": c["export_cpu_s"],
            }
    json.dump(out, sys.stdout, indent=1)
    print()
    passed = sum(1 for v in out.values() if v.get("passed"))
    print(f"{passed}/{len(out)} played files passed", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
