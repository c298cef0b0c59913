"""faucet_obstacle: the six planned candidates through the checker (lab.learn.plan_candidates).

The DMP is fitted on a minimum-jerk straight demonstration from the start to the teaching
pre-grasp (the taught copy is shifted by ``teach_offset_m``) and generalised to the real one.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lab.check import check_candidates, select_candidate
from lab.learn.approach import plan_candidates
from lab.learn.dmp import DMP
from lab.learn.potentials import METHODS, Superquadric


def _straight_demo_dmp(sc) -> DMP:
    """A DMP taught on a minimum-jerk line from the start to the teaching pre-grasp."""
    T0, Tg = sc.T_base_start(), sc.T_base_pregrasp()
    t = np.arange(0.0, 4.5 + 1e-9, sc.demonstrator.sample_period_s)
    s = t / t[-1]
    mj = 10 * s**3 - 15 * s**4 + 6 * s**5
    taught = Tg[:3, 3] + np.asarray(sc.demonstrator.teach_offset_m)
    Y = T0[:3, 3] + mj[:, None] * (taught - T0[:3, 3])
    cfg = sc.learner.dmp
    return DMP(n_basis=cfg.n_basis, K=cfg.K, alpha_x=cfg.alpha_x, form=cfg.form).fit(t, Y)


@pytest.fixture(scope="module")
def faucet_checks(faucet, ik):
    sc = faucet
    T0, Tg = sc.T_base_start(), sc.T_base_pregrasp()
    dmp = _straight_demo_dmp(sc)
    obstacles = [
        Superquadric(
            center=np.asarray(o.position_m),
            semi_axes=np.asarray(o.semi_axes_m),
            exponents=np.asarray(o.exponents),
            rotation=o.matrix()[:3, :3],
        )
        for o in sc.obstacles
    ]
    cands = plan_candidates(
        dmp, T0[:3, 3], Tg[:3, 3], obstacles, sc.learner.potentials.as_dicts(), 0.002
    )
    quat = Rotation.from_matrix(T0[:3, :3]).as_quat()
    return cands, check_candidates(sc, cands, quat, ik)


def test_all_six_candidates_are_reported(faucet_checks) -> None:
    cands, checks = faucet_checks
    assert list(checks) == list(METHODS)
    for m, c in checks.items():
        assert c.method == m and c.error_m == cands[m].error_m
        assert c.min_clearance_m is not None and c.min_clearance_link is not None
        assert c.feasible == (not c.reasons)


def test_plain_dmp_is_flagged_as_colliding_with_the_lamp(faucet_checks) -> None:
    _, checks = faucet_checks
    none = checks["none"]
    assert not none.collision_free and not none.feasible
    assert none.min_clearance_obstacle == "lamp" and none.min_clearance_m < 0.0


def test_on_the_bare_lamp_the_tcp_only_fields_fail_and_the_selection_says_why(faucet_checks):
    """Planned around the bare lamp, the volume fields keep only the TCP point off it, not the
    gripper: they fail with the plain path and the point fields that do not bend enough. The
    point static field, summed over the lamp's 26 boundary points, bends the path widely enough
    for the whole tool; without it nothing would be feasible, and the selection names every
    infeasible candidate's reasons."""
    _, checks = faucet_checks
    feasible = {m for m, c in checks.items() if c.feasible}
    assert feasible <= {"point_static"}, feasible
    sel = select_candidate({m: c for m, c in checks.items() if m not in feasible})
    assert sel.method is None and sel.reasons[0] == "no feasible candidate"
    assert [r.split(":")[0] for r in sel.reasons[1:]] == [m for m in METHODS if m not in feasible]


def test_fields_that_keep_the_tcp_outside_still_let_the_gripper_hit(faucet_checks) -> None:
    """A real finding: C > 0 along the TCP path is not clearance for the arm."""
    cands, checks = faucet_checks
    tcp_clear = [m for m, c in cands.items() if c.min_C > 0]
    assert tcp_clear, "expected some field to keep the TCP point outside the lamp"
    for m in tcp_clear:
        c = checks[m]
        assert c.min_clearance_link in ("gripper_base", "finger_left", "finger_right", "link_7")


@pytest.fixture(scope="module")
def planned_checks(faucet, ik):
    """The pipeline's planning: obstacles grown by ``learner.obstacle_inflation_m``."""
    from lab.learn.demos import superquadrics

    sc = faucet
    T0, Tg = sc.T_base_start(), sc.T_base_pregrasp()
    dmp = _straight_demo_dmp(sc)
    grown = superquadrics(sc, grow_m=sc.learner.obstacle_inflation_m)
    cands = plan_candidates(
        dmp, T0[:3, 3], Tg[:3, 3], grown, sc.learner.potentials.as_dicts(), 0.002
    )
    quat = Rotation.from_matrix(T0[:3, :3]).as_quat()
    return check_candidates(sc, cands, quat, ik)


def test_with_the_tool_envelope_a_field_clears_the_lamp_but_must_also_reach_its_goal(
    planned_checks,
):
    """On this straight demonstration only volume_static's path keeps the whole tool clear,
    and it settles 11.9 % short of the pre-grasp: clear is not enough, it is not feasible.
    Whatever is feasible, the smallest error wins."""
    checks = planned_checks
    assert not checks["none"].feasible and not checks["none"].collision_free
    vs = checks["volume_static"]
    assert vs.collision_free and vs.min_clearance_m >= 0.01
    assert not vs.reaches_goal and not vs.feasible and vs.end_error_pct > 10.0
    feasible = {m: c.error_m for m, c in checks.items() if c.feasible}
    sel = select_candidate(checks)
    assert sel.method == (min(feasible, key=feasible.get) if feasible else None)
