"""Success rates with 95 % Wilson score intervals, and failure causes from report texts.

Why Wilson: the normal ("Wald") interval collapses to zero width at 0/n and n/n and undercovers
for small n, which is exactly where a campaign's bins live (a handful of runs each); Wilson
stays inside [0, 1] and keeps close to its nominal coverage.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

#: Two-sided 95 % standard normal quantile, Phi^-1(0.975).
Z95 = 1.959963984540054


@dataclass(frozen=True)
class Rate:
    """``passes`` of ``runs`` with the Wilson interval [low, high] of the success rate."""

    passes: int
    runs: int
    low: float
    high: float

    @property
    def rate(self) -> float | None:
        return self.passes / self.runs if self.runs else None

    def as_dict(self) -> dict[str, object]:
        return {
            "passes": self.passes,
            "runs": self.runs,
            "rate": self.rate,
            "ci95": [self.low, self.high] if self.runs else None,
        }


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``k / n``; (0, 1) when ``n`` is 0."""
    if n < 0 or not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got k={k}, n={n}")
    if n == 0:
        return 0.0, 1.0
    p = k / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def rate(passes: int, runs: int) -> Rate:
    lo, hi = wilson(passes, runs)
    return Rate(passes, runs, lo, hi)


#: (cause, pattern) in priority order; a failure text gets the first cause that matches.
CAUSES: tuple[tuple[str, re.Pattern[str]], ...] = tuple(
    (c, re.compile(p, re.IGNORECASE))
    for c, p in (
        ("demonstration infeasible", r"^stage demonstrate failed"),
        ("no feasible approach", r"no feasible approach|plan was rejected"),
        ("unreachable", r"^IK: .*not reachable"),
        ("twist plan", r"^grasp/twist|twist commands|A7 would need"),
        ("collision", r"contact with obstacle|executed clearance|collision"),
        ("slip", r"^slip "),
        ("release disturbance", r"release and retract"),
        ("speed limit", r"speed .* deg/s > .*limit"),
        ("torque limit", r"torque .* data-sheet limit"),
        ("joint range", r"outside its .* range"),
        ("turned angle", r"^turned "),
        ("advance", r"^axial advance"),
        ("end error", r"end error"),
        ("end stop", r"end stop passed"),
        ("regrasps", r"regrasps, expected"),
        ("grip force", r"grip force reached"),
        ("thread coupling", r"thread coupling"),
        ("not judged", r"^not judged"),
        ("recording", r"^recording failed"),
    )
)


def cause_of(failure: str) -> str:
    """The cause group of one failure text of a report (``other`` when none matches)."""
    for cause, pat in CAUSES:
        if pat.search(failure):
            return cause
    return "other"


def causes_of(failures: list[str]) -> list[str]:
    """The distinct causes of a run's failures, in the order first met."""
    out: list[str] = []
    for f in failures:
        c = cause_of(f)
        if c not in out:
            out.append(c)
    return out
