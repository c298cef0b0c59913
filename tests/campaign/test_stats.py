"""Wilson intervals against closed forms and scipy; failure texts grouped by cause."""

from __future__ import annotations

import math

import pytest
from scipy.stats import binomtest, norm

from lab.campaign.stats import Z95, cause_of, causes_of, wilson


def test_z_is_the_normal_quantile() -> None:
    assert pytest.approx(norm.ppf(0.975), abs=1e-12) == Z95


@pytest.mark.parametrize("n", [1, 2, 5, 20, 70, 1000])
def test_wilson_closed_forms_at_the_edges(n: int) -> None:
    z2 = Z95**2
    lo, hi = wilson(0, n)
    assert lo == pytest.approx(0.0, abs=1e-15) and hi == pytest.approx(z2 / (n + z2), rel=1e-12)
    lo, hi = wilson(n, n)
    assert hi == pytest.approx(1.0, abs=1e-15) and lo == pytest.approx(n / (n + z2), rel=1e-12)


@pytest.mark.parametrize(("k", "n"), [(1, 3), (7, 7), (59, 70), (3, 20), (500, 1000), (1, 2)])
def test_wilson_matches_scipy(k: int, n: int) -> None:
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    lo, hi = wilson(k, n)
    assert lo == pytest.approx(ci.low, abs=1e-9)
    assert hi == pytest.approx(ci.high, abs=1e-9)


def test_wilson_half_split_is_symmetric_about_one_half() -> None:
    lo, hi = wilson(10, 20)
    assert lo + hi == pytest.approx(1.0)
    assert hi - lo == pytest.approx(
        2 * Z95 * math.sqrt(0.25 / 20 + Z95**2 / 1600) / (1 + Z95**2 / 20)
    )


def test_wilson_rejects_impossible_counts() -> None:
    with pytest.raises(ValueError):
        wilson(3, 2)
    assert wilson(0, 0) == (0.0, 1.0)


@pytest.mark.parametrize(
    ("text", "cause"),
    [
        ("slip 3.10 deg > 2.0 deg allowed", "slip"),
        ("A4 speed 140.2 deg/s > 135.0 deg/s data-sheet limit", "speed limit"),
        ("A2 torque 176.0 Nm at its 176.0 Nm data-sheet limit (saturated)", "torque limit"),
        ("contact with obstacle(s): lamp", "collision"),
        ("executed clearance 4.1 mm to 'lamp' < 10.0 mm margin", "collision"),
        ("no feasible approach candidate: rejected dmp: collides", "no feasible approach"),
        (
            "turned 250.00 deg, target 300.00 deg (off by -50.00 deg > ±3.0 deg allowed)",
            "turned angle",
        ),
        (
            "axial advance -2.000 mm, expected -2.500 mm (off by +0.500 mm > ±0.1 mm allowed)",
            "advance",
        ),
        ("grip force reached 10.0 N of 60.0 N commanded (< 90%)", "grip force"),
        (
            "IK: grasp pose not reachable (residual 3.000 mm, 0.1 deg, within limits True)",
            "unreachable",
        ),
        ("grasp/twist: IK misses the axis by 2.00 mm", "twist plan"),
        ("something new", "other"),
    ],
)
def test_causes(text: str, cause: str) -> None:
    assert cause_of(text) == cause


def test_causes_of_a_run_are_distinct_in_order() -> None:
    fails = ["slip 3 deg > 2 deg allowed", "turned 1 deg, target 9 deg", "slip 4 deg > 2"]
    assert causes_of(fails) == ["slip", "turned angle"]
