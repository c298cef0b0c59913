"""Tilted fixtures: variants of a scenario at other tilts and axes, under many seeds.

    .venv/bin/python bench/tilts.py [--base scenarios/bolt_m20_tilted.yaml]
                                    [--tilts 15,20,25,30] [--axes +x,-x,+y,-y]
                                    [--seeds 1-10] [--jobs 2] [--log FILE.jsonl]
                                    [--summarise FILE.jsonl]

A tilted fixture must work at any orientation the arm can reach, not only at the shipped
15 deg. Each variant is the ``--base`` file (the tilted M20 unless told; a cap, held by
friction alone, is the harder case) with its fixture tilted by the angle about the base axis
(``rpy_deg``, replacing the file's own), the rest of the file unchanged except ``expect.regrasps``,
dropped: how many grips the turn needs depends on the wrist's posture at the tilt. The
variants are written to a temporary folder and run by ``bench/seeds.py`` (every variant under
each seed, spawn pool, JSON-lines log). The table gives per variant and seed how the run ended:
passed; refused (the lab said why before any physics step, ``lab run`` exit 1); bad input (the
file was refused on load, exit 2: e.g. a fixture the arm cannot reach); failed (executed and
judged failed), with each distinct reason and the seeds it came under; and the largest
executed joint torque as a percentage of its data-sheet limit (how close the arm came to
saturating a joint).
"""

from __future__ import annotations

import argparse
import copy
import json
import re
import sys
import tempfile
from pathlib import Path
from typing import Any

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "bench"))
from seeds import parse_seeds, run_rows  # noqa: E402

BASE = REPO / "scenarios" / "bolt_m20_tilted.yaml"
#: rpy index and sign of each tilt axis (a tilt about the base +x is roll, about +y pitch).
AXES = {"+x": (0, 1.0), "-x": (0, -1.0), "+y": (1, 1.0), "-y": (1, -1.0)}
OUTCOMES = ("passed", "refused", "bad input", "failed")
#: A reason is shown up to this many characters (the whole one is in the log).
REASON_CHARS = 160


def variant_name(tilt_deg: float, axis: str) -> str:
    """``tilt_20_py`` for 20 deg about +y (``n`` for a negative axis)."""
    sign = "p" if axis[0] == "+" else "n"
    return f"tilt_{tilt_deg:g}_{sign}{axis[1]}".replace(".", "p")


def variant(base: dict[str, Any], tilt_deg: float, axis: str) -> dict[str, Any]:
    """The base scenario (parsed YAML) with its fixture tilted ``tilt_deg`` about ``axis``."""
    out = copy.deepcopy(base)
    index, sign = AXES[axis]
    rpy = [0.0, 0.0, 0.0]
    rpy[index] = sign * tilt_deg
    out["name"] = variant_name(tilt_deg, axis)
    out["description"] = f"{base['description']}; fixture tilted {tilt_deg:g} deg about {axis}"
    out["object"]["pose"]["rpy_deg"] = rpy
    expect = out.get("expect") or {}
    expect.pop("regrasps", None)
    if expect:
        out["expect"] = expect
    else:
        out.pop("expect", None)
    return out


def write_variants(
    folder: Path, tilts: list[float], axes: list[str], base_file: Path = BASE
) -> list[str]:
    """Write one YAML file per (tilt, axis) of ``base_file`` into ``folder``; their paths."""
    base = yaml.safe_load(base_file.read_text())
    files = []
    for tilt in tilts:
        for axis in axes:
            doc = variant(base, tilt, axis)
            path = folder / f"{doc['name']}.yaml"
            path.write_text(yaml.safe_dump(doc, sort_keys=False))
            files.append(str(path))
    return files


def outcome(row: dict[str, Any]) -> str:
    """How one run ended: one of ``OUTCOMES``."""
    if row.get("bad_input"):
        return "bad input"
    if row["passed"]:
        return "passed"
    return "failed" if row.get("executed", True) else "refused"


def _shape(reason: str) -> str:
    """A reason with its numbers blanked: the same refusal under two seeds (other times,
    other angles) counts once."""
    return re.sub(r"\d+(\.\d+)?", "#", reason)


def table(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per variant: the count of each outcome, the largest executed joint torque as a fraction
    of its limit, and each reason (as first seen, up to ``REASON_CHARS``) with its seeds."""
    out: dict[str, dict[str, Any]] = {}
    for r in sorted(rows, key=lambda r: (r["scenario"], r["seed"])):
        v = out.setdefault(
            r["scenario"],
            {"runs": 0, **dict.fromkeys(OUTCOMES, 0), "torque_pct": None, "reasons": {}},
        )
        kind = outcome(r)
        v["runs"] += 1
        v[kind] += 1
        if r.get("torque_fraction") is not None:
            pct = 100.0 * r["torque_fraction"]
            v["torque_pct"] = max(v["torque_pct"] or 0.0, pct)
        reasons = [r["bad_input"]] if kind == "bad input" else [*r["failures"], *r["bugs"]]
        for reason in reasons:
            text = f"{kind}: {reason}"
            v["reasons"].setdefault(_shape(text), [text[:REASON_CHARS], []])[1].append(r["seed"])
    for v in out.values():
        v["reasons"] = dict(v["reasons"].values())
    return out


def format_table(summary: dict[str, dict[str, Any]]) -> str:
    """The summary as a fixed-width text table, reasons indented under their variant."""
    head = f"{'variant':14s} {'runs':>4s} " + " ".join(f"{k:>9s}" for k in OUTCOMES)
    head += f" {'max torque':>10s}"
    lines = [head, "-" * len(head)]
    for name, v in sorted(summary.items()):
        counts = " ".join(f"{v[k]:>9d}" for k in OUTCOMES)
        pct = "-" if v["torque_pct"] is None else f"{v['torque_pct']:.0f} %"
        lines.append(f"{name:14s} {v['runs']:>4d} {counts} {pct:>10s}")
        for reason, seeds in v["reasons"].items():
            lines.append(f"    {reason}  [seeds {','.join(map(str, seeds))}]")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--base", type=Path, default=BASE, help="the scenario file to tilt")
    p.add_argument("--tilts", default="15,20,25,30", help="tilt angles [deg], comma-separated")
    p.add_argument("--axes", default="+x,-x,+y,-y", help=f"of {', '.join(AXES)}")
    p.add_argument("--seeds", default="1-10", help="e.g. 1-10 or 1,4,9")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--log", type=Path, default=None, help="append each run's row (JSON lines)")
    p.add_argument("--summarise", type=Path, default=None, help="only summarise this log")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = p.parse_args(argv)
    axes = [a.strip() for a in args.axes.split(",")]
    bad = [a for a in axes if a not in AXES]
    if bad:
        p.error(f"--axes {','.join(bad)}: expected some of {', '.join(AXES)}")
    if args.summarise is not None:
        lines = args.summarise.read_text().splitlines()
        rows = [json.loads(line) for line in lines if line.strip()]
    else:
        tilts = [float(t) for t in args.tilts.split(",")]
        with tempfile.TemporaryDirectory(prefix="tilts-") as tmp:
            files = write_variants(Path(tmp), tilts, axes, args.base)
            rows = run_rows(files, parse_seeds(args.seeds), args.jobs, args.log)
    summary = table(rows)
    if args.json:
        json.dump(summary, sys.stdout, indent=1, ensure_ascii=False)
        print()
    else:
        print(f"seeds {args.seeds}: {sum(outcome(r) == 'passed' for r in rows)}/{len(rows)} passed")
        print(format_table(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
