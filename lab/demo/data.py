"""Demonstration records: what the demonstrator produces and demonstration files hold.

Pure numpy (no pybullet), so loading a user's recorded data does not start a simulator.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from scipy.spatial.transform import Rotation

Phase = Literal["approach", "twist"]
PHASES: tuple[Phase, ...] = ("approach", "twist")


@dataclass(frozen=True, eq=False)
class Demonstration:
    """One demonstration: the robot's measured TCP pose sampled every ``sample_period_s``.

    Attributes
    ----------
    t : (n,) s, from 0 in steps of the sample period.
    position : (n, 3) m, TCP position in the robot base frame.
    quat_xyzw : (n, 4) TCP orientation in the base frame, unit quaternions ``xyzw``.
    phase : ``"approach"`` (start pose to pre-grasp) or ``"twist"`` (turn from the grasp pose).
    meta : ``scenario``, ``frame`` (``"base"``), ``seed``, ``index``, ``sample_period_s`` and
        anything else a file declared; saved with the demonstration.
    truth : ground truth of a generated demonstration (``glitch_indices`` etc.), for tests and
        diagnostics only; never saved, never read by the learner.
    """

    t: np.ndarray
    position: np.ndarray
    quat_xyzw: np.ndarray
    phase: Phase
    meta: dict[str, Any] = field(default_factory=dict)
    truth: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = self.t.shape[0] if self.t.ndim == 1 else -1
        if n < 0 or self.position.shape != (n, 3) or self.quat_xyzw.shape != (n, 4):
            raise ValueError(
                f"Demonstration arrays disagree: t {self.t.shape}, position "
                f"{self.position.shape}, quat_xyzw {self.quat_xyzw.shape}; expected (n,), "
                "(n, 3), (n, 4)"
            )
        if self.phase not in PHASES:
            raise ValueError(f"phase must be one of {PHASES}, got {self.phase!r}")

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def sample_period_s(self) -> float:
        return float(self.meta["sample_period_s"])

    def rpy(self) -> np.ndarray:
        """(n, 3) rad roll, pitch, yaw (scipy extrinsic ``"xyz"``), each channel unwrapped.

        Tool-down poses have roll near ±π, where the raw angle flips sign between samples;
        unwrapping keeps the channel continuous for DTW/GMM.
        """
        rpy = Rotation.from_quat(self.quat_xyzw).as_euler("xyz")
        return np.unwrap(rpy, axis=0)

    def pose6(self) -> np.ndarray:
        """(n, 6) x, y, z (m), roll, pitch, yaw (rad, unwrapped per channel)."""
        return np.hstack([self.position, self.rpy()])

    def same_data(self, other: Demonstration) -> bool:
        """Exactly equal arrays, phase and meta (``truth`` is ignored)."""
        return (
            self.phase == other.phase
            and self.meta == other.meta
            and np.array_equal(self.t, other.t)
            and np.array_equal(self.position, other.position)
            and np.array_equal(self.quat_xyzw, other.quat_xyzw)
        )


@dataclass(frozen=True, eq=False)
class DemoSet:
    """The demonstrations of one scenario: approach ones and twist ones, in index order."""

    approach: tuple[Demonstration, ...]
    twist: tuple[Demonstration, ...]

    def all(self) -> tuple[Demonstration, ...]:
        return self.approach + self.twist

    def lengths(self) -> dict[str, list[int]]:
        return {"approach": [len(d) for d in self.approach], "twist": [len(d) for d in self.twist]}

    def same_data(self, other: DemoSet) -> bool:
        a, b = self.all(), other.all()
        return len(a) == len(b) and all(x.same_data(y) for x, y in zip(a, b, strict=True))
