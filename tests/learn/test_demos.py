"""The learner's view of the demonstrations (cleaned, averaged) and of the obstacles."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lab.learn.demos import approach_demo, superquadrics
from lab.paths import SCENARIO_DIR
from lab.scenario import load_scenario

FAUCET = SCENARIO_DIR / "faucet_obstacle.yaml"


def test_superquadrics_keep_rotation_and_shape() -> None:
    sc = load_scenario(FAUCET)
    (sq,) = superquadrics(sc)
    ob = sc.obstacles[0]
    np.testing.assert_allclose(sq.center, ob.position_m)
    np.testing.assert_allclose(
        sq.rotation, Rotation.from_euler("z", 30, degrees=True).as_matrix(), atol=1e-12
    )
    assert float(sq.C(np.asarray(ob.position_m))) == pytest.approx(-1.0)
    # a point on the rotated first semi-axis lies on the surface
    p = np.asarray(ob.position_m) + sq.rotation[:, 0] * ob.semi_axes_m[0]
    assert float(sq.C(p)) == pytest.approx(0.0, abs=1e-9)


def test_superquadrics_grow_every_semi_axis() -> None:
    sc = load_scenario(FAUCET)
    (sq,) = superquadrics(sc, grow_m=0.02)
    np.testing.assert_allclose(sq.semi_axes, np.asarray(sc.obstacles[0].semi_axes_m) + 0.02)


def _demo(t: np.ndarray, P: np.ndarray) -> SimpleNamespace:
    Q = np.tile(Rotation.from_euler("x", 180, degrees=True).as_quat(), (len(t), 1))
    rpy = np.unwrap(Rotation.from_quat(Q).as_euler("xyz"), axis=0)
    return SimpleNamespace(t=t, pose6=lambda: np.hstack([P, rpy]))


def test_approach_demo_single_is_passed_through() -> None:
    t = np.arange(45) * 0.1
    P = np.column_stack([np.linspace(0, 0.3, 45), np.zeros(45), 0.5 - 0.1 * t / t[-1]])
    tt, Y, Q, n_out = approach_demo([_demo(t, P)])
    np.testing.assert_allclose(tt, t)
    np.testing.assert_allclose(Y, P, atol=1e-12)
    assert n_out == 0
    np.testing.assert_allclose(np.abs(Q[:, 0]), 1.0, atol=1e-12)


def test_approach_demo_removes_a_glitch() -> None:
    t = np.arange(45) * 0.1
    P = np.column_stack([np.linspace(0, 0.3, 45), np.zeros(45), np.full(45, 0.5)])
    bad = P.copy()
    bad[20, 1] += 0.01  # a 10 mm sensor spike
    _, Y, _, n_out = approach_demo([_demo(t, bad)])
    assert n_out >= 1
    assert abs(Y[20, 1]) < 1e-3


def test_approach_demo_averages_on_normalised_time() -> None:
    ta, tb = np.arange(41) * 0.1, np.arange(51) * 0.1
    Pa = np.column_stack([np.linspace(0, 0.2, 41)] * 3)
    Pb = np.column_stack([np.linspace(0, 0.4, 51)] * 3)
    t, Y, _, _ = approach_demo([_demo(ta, Pa), _demo(tb, Pb)])
    assert len(t) == 46  # the median length
    assert t[-1] == pytest.approx(4.5)  # the mean duration
    np.testing.assert_allclose(Y[-1], [0.3] * 3)
    np.testing.assert_allclose(Y[:, 0], np.linspace(0, 0.3, 46), atol=1e-12)
