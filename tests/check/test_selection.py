"""Selection: smallest error among the feasible, ties reported, none feasible as a verdict."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from lab.check.selection import select_candidate


def _c(method: str, error: float, feasible: bool, reasons=()) -> SimpleNamespace:
    return SimpleNamespace(method=method, error_m=error, feasible=feasible, reasons=list(reasons))


def test_smallest_error_among_the_feasible() -> None:
    checks = {
        "none": _c("none", 0.0, False, ["link_7 penetrates obstacle 'lamp'"]),
        "point_static": _c("point_static", 0.020, True),
        "volume_dynamic": _c("volume_dynamic", 0.012, True),
        "steering": _c("steering", 0.005, False, ["A1 at 171.0° exceeds 170° − 2° margin"]),
    }
    sel = select_candidate(checks)
    assert sel.method == "volume_dynamic" and sel.ties == []
    assert sel.reasons[0].startswith("selected volume_dynamic")
    assert any(r.startswith("rejected none: link_7") for r in sel.reasons)


@pytest.mark.parametrize(
    ("errors", "expected", "ties"),
    [((0.01, 0.01 + 5e-7, 0.02), "point_static", ["volume_static"]),
     ((0.01, 0.01 + 5e-6, 0.02), "point_static", [])],
    ids=["tie", "no_tie"],
)  # fmt: skip
def test_ties_go_to_the_method_order_and_are_listed(errors, expected, ties) -> None:
    checks = {
        "volume_static": _c("volume_static", errors[1], True),
        "point_static": _c("point_static", errors[0], True),
        "steering": _c("steering", errors[2], True),
    }
    sel = select_candidate(checks)
    assert sel.method == expected and sel.ties == ties


def test_none_feasible_is_a_verdict_with_reasons() -> None:
    checks = {"none": _c("none", 0.0, False, ["collides"]), "steering": _c("steering", 1.0, False)}
    sel = select_candidate(checks)
    assert sel.method is None and sel.ties == []
    assert sel.reasons == ["no feasible candidate", "none: collides", "steering: failed a check"]
    assert select_candidate({}).method is None
