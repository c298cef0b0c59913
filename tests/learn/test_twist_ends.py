"""GMR's boundary overshoot on a steep twist, and the end anchoring that removes it."""

from __future__ import annotations

import numpy as np
import pytest

from lab.learn import learn_twist


def _ramp_demos(seed: int, n_demos: int = 10) -> list[np.ndarray]:
    """Twists that rest at both ends and turn exactly -300 deg with uneven speed."""
    rng = np.random.default_rng(seed)
    demos = []
    for _ in range(n_demos):
        n = int(rng.integers(75, 94))
        s = np.linspace(0.0, 1.0, n)
        warp = s + 0.08 * np.sin(2 * np.pi * s) * rng.uniform(-1, 1)
        progress = 0.5 - 0.5 * np.cos(np.pi * np.clip(warp, 0, 1))  # at rest at both ends
        X = np.zeros((n, 6))
        X[:, :3] = np.array([-0.68, 0.07, 0.30]) + rng.normal(0, 2e-4, (n, 3))
        X[:, 2] += -0.0029 * progress
        X[:, 3] = np.pi + rng.normal(0, 1e-3, n)
        X[:, 4] = rng.normal(0, 1e-3, n)
        X[:, 5] = np.radians(-300.0) * progress + rng.normal(0, 2e-3, n)
        demos.append(X)
    return demos


@pytest.mark.parametrize("seed", [0, 1, 2], ids=lambda s: f"seed{s}")
def test_anchored_twist_turns_what_the_demonstrations_turn(seed: int) -> None:
    demos = _ramp_demos(seed)
    plain = learn_twist(demos, rng=np.random.default_rng(seed), anchor_ends=False)
    anchored = learn_twist(demos, rng=np.random.default_rng(seed))
    turn = [np.degrees(m[-1, 5] - m[0, 5]) for m in (plain.mean, anchored.mean)]
    demo_turn = np.mean([np.degrees(d[-1, 5] - d[0, 5]) for d in demos])
    assert abs(turn[1] - demo_turn) < 0.5, turn
    # The anchoring corrects a real bias (recorded), not noise, and keeps the rate statistics.
    assert abs(turn[0] - demo_turn) > abs(turn[1] - demo_turn)
    assert np.allclose(
        plain.stats["peak_to_peak"]["gmr"], anchored.stats["peak_to_peak"]["gmr"], rtol=1e-9
    )
    assert np.any(anchored.end_correction != 0.0)


def test_no_anchoring_where_the_offset_is_within_the_scatter() -> None:
    demos = _ramp_demos(3)
    skill = learn_twist(demos, rng=np.random.default_rng(3))
    ends = np.stack([np.stack([a[0], a[-1]]) for a in skill.aligned])
    stderr = ends.std(axis=0) / np.sqrt(len(demos))
    corrected = skill.end_correction != 0.0
    assert np.all(np.abs(skill.end_correction[corrected]) > 3 * stderr[corrected])
