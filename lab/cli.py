"""The ``lab`` command line: list, run (grows into the full pipeline), replay."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from lab.scenario import ScenarioError, load_scenario


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="lab", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run scenarios end to end")
    run.add_argument("scenarios", nargs="+", type=Path)
    run.add_argument("--out", type=Path, default=Path("recordings"))
    run.add_argument("--seed", type=int, default=None)
    run.add_argument("--no-record", action="store_true")
    sub.add_parser("list", help="list the scenarios")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "list":
            from lab.paths import SCENARIO_DIR

            for f in sorted(SCENARIO_DIR.glob("*.yaml")):
                sc = load_scenario(f)
                print(f"{sc.name:18s} {sc.description}")
            return 0
        scenarios = [load_scenario(f, seed=args.seed) for f in args.scenarios]
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from lab.sim.ik import IKSolver

    with IKSolver() as ik:
        for sc in scenarios:
            T = sc.T_base_pregrasp()
            from scipy.spatial.transform import Rotation

            res = ik.solve(T[:3, 3], Rotation.from_matrix(T[:3, :3]).as_quat())
            print(f"{sc.name}: pre-grasp IK residual {res.position_error_m * 1e3:.4f} mm")
    return 0
