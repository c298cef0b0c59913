"""The twist's GMM scan: several initialisations per K by default, never worse than one."""

import numpy as np

from lab.learn.gmm import N_INIT
from lab.learn.twist import learn_twist


def _demos(seed: int) -> list[np.ndarray]:
    """Ten tremor-noisy 300 deg twists of 75-93 samples (x, y, z m; alpha, beta, gamma rad)."""
    rng = np.random.default_rng(seed)
    demos = []
    for _ in range(10):
        n = int(rng.integers(75, 94))
        p = 3 * np.linspace(0, 1, n) ** 2 - 2 * np.linspace(0, 1, n) ** 3
        X = np.column_stack(
            [
                0.4 + 0.003 * p,
                0.1 + 0 * p,
                0.3 - 0.003 * p,
                np.pi - 0.05 + 0 * p,
                0 * p,
                np.deg2rad(300.0) * p,
            ]
        )
        demos.append(X + rng.normal(0, 1, X.shape) * [3e-4, 3e-4, 3e-4, 4e-3, 4e-3, 4e-3])
    return demos


def test_the_default_scan_uses_several_inits_and_beats_one_at_every_k():
    demos = _demos(4)
    several = learn_twist(demos, rng=0)
    one = learn_twist(demos, rng=0, n_init=1)
    assert N_INIT > 1
    assert several.bic.keys() == one.bic.keys()
    # K = 1 has a single partition; above it the k-bins run is one of the N_INIT runs
    assert several.bic[1] == one.bic[1]
    for k in several.bic:
        assert several.bic[k] <= one.bic[k] + 1e-8
    assert several.bic[several.n_components] == min(several.bic.values())
