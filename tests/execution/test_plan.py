"""The ideal twist that tests and benches execute instead of a learned one."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lab.execution import ideal_twist
from lab.learn.transfer import transfer_rigid

from .conftest import scenario


def test_ideal_twist_moves_back_onto_its_start_by_the_eq12_transfer() -> None:
    sc = scenario("bolt_m30_nylon")
    _, T = ideal_twist(sc)
    T_taught_start = T[0].copy()
    T_taught_start[:3, 3] += [0.02, -0.03, 0.0]
    shifted = T.copy()
    shifted[:, :3, 3] += [0.02, -0.03, 0.0]
    back = transfer_rigid(T[0], T_taught_start, shifted)
    np.testing.assert_allclose(back, T, atol=1e-12)


@pytest.mark.parametrize("name", ["bolt_m24_steel", "faucet_obstacle"])
def test_ideal_twist_turns_by_the_task_and_advances_by_the_thread(name: str) -> None:
    sc = scenario(name)
    t, T = ideal_twist(sc, duration_s=2.0, sample_period_s=0.1)
    assert t[0] == 0.0 and t[-1] == pytest.approx(2.0) and T.shape == (t.size, 4, 4)
    np.testing.assert_allclose(T[0], sc.T_base_grasp(), atol=1e-12)
    axis = sc.T_base_object()[:3, 2]
    advance = (T[-1, :3, 3] - T[0, :3, 3]) @ axis
    assert advance == pytest.approx(sc.expected_advance_m, abs=1e-12)
    R = Rotation.from_matrix(T[-1, :3, :3] @ T[0, :3, :3].T)
    angle = math.degrees(float(R.as_rotvec() @ axis))
    expected = (sc.turn_sign * sc.task.turn_deg + 180.0) % 360.0 - 180.0
    assert angle == pytest.approx(expected, abs=1e-9)
