"""Compare two directories of run reports, timings and package provenance aside.

A refactor must not change what a run measures: the same scenario and seed give the same report.
This prints one line per report (``same`` or the first differing key paths) and exits 1 when any
differs or is missing, so it can gate a change::

    .venv/bin/lab run scenarios/*.yaml --jobs 2 --no-record --out /tmp/before
    # ... change the code ...
    .venv/bin/lab run scenarios/*.yaml --jobs 2 --no-record --out /tmp/after
    .venv/bin/python bench/same_reports.py /tmp/before /tmp/after [--allow-new KEY.PATH ...]

``--allow-new`` names keys that a change adds on purpose (present only in the new reports).

Ignored: ``timings_s``, ``recording`` (paths), ``provenance.package_version``,
``provenance.versions``, ``provenance.scenario_source`` (a file trimmed to its overrides resolves to
the same scenario, which ``provenance.scenario_resolved`` still compares) and any key ending in
``_wall_s``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

IGNORED_TOP = {"timings_s", "recording"}
IGNORED_PROVENANCE = {"package_version", "versions", "scenario_source"}


def _strip(report: dict[str, Any]) -> dict[str, Any]:
    out = {k: v for k, v in report.items() if k not in IGNORED_TOP}
    if isinstance(out.get("provenance"), dict):
        out["provenance"] = {
            k: v for k, v in out["provenance"].items() if k not in IGNORED_PROVENANCE
        }
    return out


def differences(a: Any, b: Any, path: str = "") -> list[str]:
    """Key paths where ``a`` and ``b`` differ (exact comparison, floats included)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out: list[str] = []
        for k in sorted(set(a) | set(b), key=str):
            if str(k).endswith("_wall_s"):
                continue
            sub = f"{path}.{k}" if path else str(k)
            if k not in a or k not in b:
                out.append(f"{sub} (only in {'new' if k in b else 'reference'})")
            else:
                out.extend(differences(a[k], b[k], sub))
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path} (length {len(a)} vs {len(b)})"]
        out = []
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            out.extend(differences(x, y, f"{path}[{i}]"))
        return out
    return [] if a == b else [f"{path}: {a!r} vs {b!r}"[:200]]


def main(argv: list[str]) -> int:
    allowed = {argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--allow-new"}
    dirs = [
        a for i, a in enumerate(argv) if a != "--allow-new" and argv[i - 1 : i] != ["--allow-new"]
    ]
    if len(dirs) != 2:
        print(
            "usage: same_reports.py REFERENCE_DIR NEW_DIR [--allow-new KEY.PATH ...]",
            file=sys.stderr,
        )
        return 2
    ref, new = (Path(a) for a in dirs)
    names = sorted(p.name for p in ref.glob("*.json") if p.name != "campaign.json")
    if not names:
        print(f"no reports in {ref}", file=sys.stderr)
        return 2
    bad = 0
    for name in names:
        other = new / name
        if not other.exists():
            print(f"{name}: missing in {new}")
            bad += 1
            continue
        diff = [
            d
            for d in differences(
                _strip(json.loads((ref / name).read_text())), _strip(json.loads(other.read_text()))
            )
            if d not in {f"{k} (only in new)" for k in allowed}
        ]
        print(f"{name}: same" if not diff else f"{name}: {len(diff)} differences: {diff[:5]}")
        bad += bool(diff)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
