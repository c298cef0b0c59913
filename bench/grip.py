"""What the pads press and hold: per part and commanded force, printed as JSON lines.

Each case is :func:`lab.execution.grip_probe.probe_grip` on a shipped scenario's part with the
commanded force: close, turn the part with the hand by the case's pre-turn, then hold while a
torque rising at ``--rate`` times the predicted holding torque per second pushes it back.
Reported: the pads' normal forces and finger motor forces after the squeeze, their peaks and
the largest angle of a loaded contact normal from the finger axis until slip, the load at gross
slip (the part ``--slip-deg`` behind the hand; null: held to ``--max-ratio`` times the
prediction), the Coulomb bound ``mu F w``, friction + form ``F (mu w + 2 c)``
(``lab.models.grip_hold``) and the ratios.

    .venv/bin/python bench/grip.py [--forces 20,60] [--cases m24,cap] [--rate 1.0]
"""

from __future__ import annotations

import argparse
import json

from lab.execution.grip_probe import probe_grip
from lab.paths import SCENARIO_DIR
from lab.scenario import Scenario, load_scenario
from lab.sim.ik import IKSolver

#: Case name -> shipped scenario whose object and pose it uses, and the pre-turn [deg] (the
#: faucet's stop is at 90 deg).
CASES = {
    "m20": ("bolt_m20_steel", 90.0),
    "m24": ("bolt_m24_steel", 90.0),
    "m30": ("bolt_m30_nylon", 90.0),
    "cap": ("bottle_cap", 90.0),
    "tab": ("faucet_to_stop", 60.0),
}


def with_force(name: str, force_n: float) -> Scenario:
    sc = load_scenario(SCENARIO_DIR / f"{name}.yaml")
    return sc.model_copy(update={"grasp": sc.grasp.model_copy(update={"force_n": force_n})})


def rounded(x: object) -> object:
    if isinstance(x, float):
        return round(x, 3)
    if isinstance(x, (list, tuple)):
        return [rounded(v) for v in x]
    return x


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--forces", default="20,60", help="commanded force per pad [N], e.g. 20,60")
    ap.add_argument("--cases", default=",".join(CASES), help=f"of {', '.join(CASES)}")
    ap.add_argument("--rate", type=float, default=1.0, help="torque rise, predicted hold per s")
    ap.add_argument("--slip-deg", type=float, default=2.0, help="gross slip [deg]")
    ap.add_argument("--speed", type=float, default=45.0, help="A7's turn [deg/s]")
    ap.add_argument("--max-ratio", type=float, default=20.0, help="load cap / predicted")
    a = ap.parse_args()
    ik = IKSolver()
    try:
        for case in a.cases.split(","):
            for f in a.forces.split(","):
                name, preturn = CASES[case]
                probe = probe_grip(
                    with_force(name, float(f)),
                    ik,
                    preturn_deg=preturn,
                    speed_deg_s=a.speed,
                    rate=a.rate,
                    max_ratio=a.max_ratio,
                    slip_deg=a.slip_deg,
                )
                row = {"case": case, **{k: rounded(v) for k, v in probe.as_dict().items()}}
                print(json.dumps(row), flush=True)
    finally:
        ik.close()


if __name__ == "__main__":
    main()
