"""Each grip's figures from the object's angle and advance at its start and end."""

from __future__ import annotations

import math

import pytest

from lab.execution.run_figures import GripSpan, grip_figures


def test_each_grip_turns_advances_and_the_next_grip_finds_the_part_where_it_was_left() -> None:
    d = math.radians
    grips = [
        GripSpan((0.0, 0.0), (d(-180.0), -0.0015), d(0.4)),
        GripSpan((d(-180.2), -0.0015), (d(-360.0), -0.0030), d(0.1)),
    ]
    out = grip_figures(grips, theta_end=d(-360.5), sign=-1.0)  # a left-turning thread
    assert [g["turned_deg"] for g in out] == pytest.approx([180.0, 179.8])
    assert [g["advance_mm"] for g in out] == pytest.approx([-1.5, -1.5])
    assert [g["slip_deg"] for g in out] == pytest.approx([0.4, 0.1])
    # between the grips: the regrasp moved the part 0.2 deg; after the last, the retract 0.5 deg
    assert [g["regrasp_disturbance_deg"] for g in out] == pytest.approx([0.2, 0.5])
