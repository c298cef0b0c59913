"""The learner's boundary: every public entry point refuses a wrong shape or a NaN by name."""

from __future__ import annotations

import numpy as np
import pytest

from lab.learn import (
    DMP,
    GaussianMixtureModel,
    QuaternionDMP,
    Superquadric,
    align_to_reference,
    dtw_path,
    equidistant_delete,
    gmr,
    learn_twist,
    poses_to_matrices,
    remove_spikes,
    transfer_rigid,
    unwrap_angles,
)
from lab.learn.arrays import as_array, as_times

NAN6 = np.full((20, 6), np.nan)
T = np.linspace(0.0, 1.0, 20)
QUATS = np.tile([0.0, 0.0, 0.0, 1.0], (20, 1))


def test_as_array_accepts_and_converts() -> None:
    a = as_array([[1, 2, 3]], "x", ("n", 3))
    assert a.dtype == float and a.shape == (1, 3)
    assert as_array([1.0, 2.0], "x", ("n", "d"), column_if_1d=True).shape == (2, 1)
    assert as_array([1.0, 2.0], "x", ((2, 3),)).shape == (2,)


@pytest.mark.parametrize(
    ("value", "shape", "kw", "message"),
    [
        (np.zeros((4, 2)), ("n", 3), {}, r"x must be a finite \(n, 3\) array, got shape \(4, 2\)"),
        (np.zeros(4), ((2, 3),), {}, r"x must be a finite \(2\|3,\) array, got shape \(4,\)"),
        (np.zeros((0, 3)), ("n", 3), {"min_rows": 1}, r"with at least 1 rows, got shape \(0, 3\)"),
        (np.array([1.0, np.inf]), ("n",), {}, "got a NaN or infinite value"),
    ],
    ids=["width", "choice", "rows", "inf"],
)
def test_as_array_names_what_it_expected(value, shape, kw, message) -> None:
    with pytest.raises(ValueError, match=message):
        as_array(value, "x", shape, **kw)


def test_as_times_wants_strictly_increasing_samples() -> None:
    with pytest.raises(ValueError, match="strictly increasing"):
        as_times([0.0, 0.2, 0.2], "t", 3)
    with pytest.raises(ValueError, match=r"t must be \(4,\) with n >= 3, got shape \(3,\)"):
        as_times([0.0, 0.1, 0.2], "t", 4)


MODEL = GaussianMixtureModel(1).fit(np.random.default_rng(0).normal(size=(50, 2)))

ENTRY_POINTS = {
    "DMP.fit": (lambda: DMP().fit(T, np.full((20, 3), np.nan)), "DMP.fit Y"),
    "DMP.rollout": (
        lambda: DMP().fit(T, np.outer(T, [1.0, 2.0, 3.0])).rollout(goal=[0.0, np.nan, 0.0]),
        "DMP.rollout goal",
    ),
    "QuaternionDMP.fit": (lambda: QuaternionDMP().fit(T, QUATS[:, :3]), "QuaternionDMP.fit Q"),
    "unwrap_angles": (lambda: unwrap_angles(NAN6), "unwrap_angles X"),
    "remove_spikes": (lambda: remove_spikes(NAN6), "remove_spikes X"),
    "equidistant_delete": (lambda: equidistant_delete(NAN6, 10), "equidistant_delete X"),
    "dtw_path": (lambda: dtw_path(NAN6, np.zeros((20, 6))), "dtw_path a"),
    "align_to_reference": (lambda: align_to_reference([np.zeros((20, 6)), NAN6]), r"seqs\[1\]"),
    "GMM.fit": (lambda: GaussianMixtureModel(2).fit(np.zeros(10)), "GMM.fit X"),
    "gmr": (lambda: gmr(MODEL, np.array([0.0, np.nan])), "gmr x_query"),
    "learn_twist": (lambda: learn_twist([np.zeros((20, 5))], rng=0), r"demos\[0\]"),
    "transfer_rigid": (
        lambda: transfer_rigid(np.eye(3), np.eye(4), np.eye(4)[None]),
        "T_start_new",
    ),
    "poses_to_matrices": (lambda: poses_to_matrices(np.zeros((20, 3)), QUATS[:5]), "Q_xyzw"),
    "Superquadric": (
        lambda: Superquadric([0.0, np.nan, 0.0], [0.1, 0.1, 0.1]),
        "Superquadric.center",
    ),
}


@pytest.mark.parametrize("entry", sorted(ENTRY_POINTS))
def test_every_entry_point_validates_at_the_boundary(entry: str) -> None:
    call, name = ENTRY_POINTS[entry]
    with pytest.raises(ValueError, match=f"^{name}.* must be a finite"):
        call()
