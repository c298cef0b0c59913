"""The joint limits an exported trajectory is timed under, and the ones it is judged against.

Speeds are the data sheet's (:func:`lab.models.robot.robot_description`). The data sheet gives
no acceleration limits; the lab takes the bound its executor already times its paths with: no
joint gains more than its data-sheet speed per :data:`lab.execution.paths.ACCEL_RAMP_S`
(A1: 98 °/s per 0.25 s = 392 °/s²), docs/export.md §Limits. An export is timed to
``checks.speed_fraction`` of both (the margin for a real controller's tracking overshoot); a
trajectory file is refused only past the limits themselves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lab.execution.paths import ACCEL_RAMP_S
from lab.models.robot import RobotDescription, robot_description
from lab.scenario import Scenario


@dataclass(frozen=True, eq=False)
class ExportLimits:
    """Per-joint limits over A1..A7: ``velocity`` rad/s (data sheet), ``acceleration`` rad/s²
    (lab choice), ``fraction`` of both that the export is timed to."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    fraction: float

    @property
    def timing_velocity(self) -> np.ndarray:
        return self.fraction * self.velocity

    @property
    def timing_acceleration(self) -> np.ndarray:
        return self.fraction * self.acceleration

    def as_dict(self) -> dict[str, object]:
        """The limits in the certificate's units (deg, deg/s, deg/s²)."""
        return {
            "joints": list(self.names),
            "position_deg": [
                [float(a), float(b)]
                for a, b in zip(np.degrees(self.lower), np.degrees(self.upper), strict=True)
            ],
            "velocity_deg_s": np.degrees(self.velocity).tolist(),
            "acceleration_deg_s2": np.degrees(self.acceleration).tolist(),
            "acceleration_source": f"lab choice: data-sheet speed per {ACCEL_RAMP_S:g} s "
            "(docs/export.md §Limits)",
            "speed_fraction": self.fraction,
        }


def export_limits(scenario: Scenario, robot: RobotDescription | None = None) -> ExportLimits:
    """The robot's limits with the scenario's ``checks.speed_fraction``."""
    r = robot_description() if robot is None else robot
    return ExportLimits(
        names=r.axis_names,
        lower=np.asarray(r.lower, dtype=float),
        upper=np.asarray(r.upper, dtype=float),
        velocity=np.asarray(r.max_speed, dtype=float),
        acceleration=np.asarray(r.max_speed, dtype=float) / ACCEL_RAMP_S,
        fraction=float(scenario.checks.speed_fraction),
    )
