"""Select the candidate to execute: the smallest error among those that pass every check.

Why it is its own step: the paper executes the candidate with the smallest error; the lab also
says when candidates tie and when none is feasible (a verdict, exit code 1), instead of
hiding either (docs/method.md §Candidate error and selection).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from lab.learn.potentials import METHODS

__all__ = ["METHOD_ORDER", "TIE_TOL_M", "Selection", "select_candidate"]

#: The paper's method order (docs/architecture.md §Report contract names them), used only to
#: break ties.
METHOD_ORDER: tuple[str, ...] = METHODS

#: Mean errors closer than this (m) count as a tie; the tie is broken by the method order.
TIE_TOL_M = 1e-6


@dataclass(frozen=True)
class Selection:
    """The chosen method (``None`` when nothing is feasible), why, and tied methods."""

    method: str | None
    reasons: list[str] = field(default_factory=list)
    ties: list[str] = field(default_factory=list)


def _order(name: str) -> tuple[int, str]:
    return (METHOD_ORDER.index(name) if name in METHOD_ORDER else len(METHOD_ORDER), name)


def select_candidate(checks: Mapping[str, Any]) -> Selection:
    """Pick among :class:`~lab.check.checker.CandidateCheck` values by ``error_m``.

    Ties (within :data:`TIE_TOL_M`) go to the earlier method in the paper's order (``none``,
    ``point_static``, ..., ``volume_dynamic``) and are listed in ``ties``.
    """
    if not checks:
        return Selection(None, ["no feasible candidate: no candidates were checked"], [])
    feasible = sorted(
        (c for c in checks.values() if c.feasible), key=lambda c: (c.error_m, _order(c.method))
    )
    if not feasible:
        reasons = ["no feasible candidate"]
        for name in sorted(checks, key=_order):
            why = "; ".join(checks[name].reasons) or "failed a check"
            reasons.append(f"{name}: {why}")
        return Selection(None, reasons, [])
    best = feasible[0]
    tied = [c for c in feasible if c.error_m - best.error_m <= TIE_TOL_M]
    chosen = min(tied, key=lambda c: _order(c.method))
    ties = [c.method for c in sorted(tied, key=lambda c: _order(c.method)) if c is not chosen]
    reasons = [
        f"selected {chosen.method}: feasible with the smallest mean error "
        f"{chosen.error_m * 1000:.2f} mm ({len(feasible)} of {len(checks)} candidates feasible)"
    ]
    if ties:
        reasons.append(
            f"tie within {TIE_TOL_M * 1e6:g} µm with {', '.join(ties)}: "
            f"chose {chosen.method} by method order"
        )
    rejected = sorted((n for n, c in checks.items() if not c.feasible), key=_order)
    for name in rejected:
        reasons.append(f"rejected {name}: {'; '.join(checks[name].reasons) or 'failed a check'}")
    return Selection(chosen.method, reasons, ties)
