"""DMP: reproduction, movement_primitives agreement, failure modes, persistence."""

import json

import numpy as np
import pytest

from lab.learn.dmp import DMP
from lab.learn.potentials import FieldSum, Superquadric, VolumeDynamic, make_field


def _interp(t_new, t, Y):
    return np.column_stack([np.interp(t_new, t, Y[:, j]) for j in range(Y.shape[1])])


@pytest.mark.parametrize("form", ["pastor", "ijspeert"])
@pytest.mark.parametrize("weights", ["lwr", "ls"])
def test_reproduces_demonstration(approach_demo, form, weights):
    t, Y = approach_demo
    dmp = DMP(form=form, weights=weights).fit(t, Y)
    r = dmp.rollout(dt=0.002)
    err = np.linalg.norm(r.Y - _interp(r.t, t - t[0], Y), axis=1)
    # LWR (paper Eq. 4) is a local fit and biased between centres; least squares is exact-ish
    assert err.max() < (2e-3 if weights == "lwr" else 5e-4)  # on a ~0.4 m move
    np.testing.assert_allclose(r.Y[0], Y[0])


def test_agrees_with_movement_primitives(mp_dmp, approach_demo):
    """Same formulation: movement_primitives' DMP with smooth_scaling=True is the Pastor form
    ``tau^2 y'' = K(g - y) - D tau y' - K(g - y0)x + f`` with K = alpha_y beta_y, D = alpha_y,
    f = K f_ours; same phase (x(tau) = 0.01), centres and overlap-rule widths, least-squares
    weights. Our targets use np.gradient like theirs, but they zero the last velocity and
    acceleration samples, and they integrate with RK4 at int_dt; the demo ends at rest, so the
    rollouts agree to integration level."""
    t, Y = approach_demo
    t = t - t[0]
    new_goal = Y[-1] + np.array([0.05, -0.1, 0.02])
    ref = mp_dmp.DMP(
        n_dims=3,
        execution_time=float(t[-1]),
        dt=0.001,
        n_weights_per_dim=30,
        int_dt=0.0005,
        smooth_scaling=True,
        alpha_y=25.0,
        beta_y=6.25,
    )
    ref.imitate(t, Y)
    ref.configure(start_y=Y[0], goal_y=new_goal)
    T_ref, Y_ref = ref.open_loop(step_function="rk4")
    ours = DMP(
        n_basis=30, K=156.25, alpha_x=np.log(100.0), weights="ls", overlap=0.8, anchor_start=False
    ).fit(t, Y)
    # (the weights themselves are ill-conditioned at overlap 0.8 and differ; the rollouts not)
    r = ours.rollout(goal=new_goal, dt=0.001)
    Yi = _interp(T_ref, r.t, r.Y)
    assert np.max(np.linalg.norm(Yi - Y_ref, axis=1)) < 1e-3  # 1 mm on a 0.4 m move


def test_start_equals_goal_is_finite_and_stays_for_a_straight_demo():
    t = np.linspace(0, 1, 101)
    loop = np.column_stack([np.sin(2 * np.pi * t) * 0.1, (1 - np.cos(2 * np.pi * t)) * 0.05])
    for form in ("pastor", "ijspeert"):
        dmp = DMP(form=form).fit(t, loop)  # a closed loop: g == y0 in the demo
        r = dmp.rollout(t_end=dmp.settle_time())
        assert np.all(np.isfinite(r.Y))
        np.testing.assert_allclose(r.Y[-1], loop[-1], atol=1e-6)
        if form == "pastor":  # the Pastor form learns the loop shape despite g == y0
            assert np.abs(r.Y[:, 0]).max() > 0.09
        else:  # the known Ijspeert failure: (g - y0) = 0 kills the forcing term
            assert np.abs(r.Y[:, 0]).max() < 1e-9


def test_goal_moved_close_to_start_does_not_overshoot(approach_demo):
    """Pastor form: the difference to the demo rollout is a critically damped response to the
    goal change, so it never exceeds |delta g| (no amplification, no mirrored shape)."""
    t, Y = approach_demo
    dmp = DMP().fit(t, Y)
    base = dmp.rollout(dt=0.001, t_end=dmp.settle_time())
    for frac in (1.0, 0.1, 0.01):
        g = Y[0] + frac * (Y[-1] - Y[0]) * np.array([1.0, 1.0, 0.0]) + [0, 0, 1e-3]
        r = dmp.rollout(goal=g, dt=0.001, t_end=dmp.settle_time())
        dg = np.linalg.norm(g - Y[-1])
        assert np.max(np.linalg.norm(r.Y - base.Y, axis=1)) <= dg * (1 + 1e-6)
        np.testing.assert_allclose(r.Y[-1], g, atol=1e-7)
    # the Ijspeert form scales the shape by (g - y0): a tiny z move amplifies the z bump
    ij = DMP(form="ijspeert").fit(t, Y)
    g = Y[-1].copy()
    g[2] = Y[0, 2] - 1e-3  # z displacement 1 mm instead of 236 mm, same sign
    r = ij.rollout(goal=g)
    assert np.ptp(r.Y[:, 2]) < 2e-3  # the lift is scaled away, a different failure mode


def test_no_acceleration_jump_at_start(approach_demo):
    t, Y = approach_demo
    dmp = DMP().fit(t, Y)
    g = Y[-1] + np.array([0.1, -0.15, 0.05])
    r = dmp.rollout(goal=g, dt=0.001)
    amax = np.abs(r.A).max()
    assert np.linalg.norm(r.A[0]) < 0.02 * amax
    assert np.abs(np.diff(r.A, axis=0)).max() < 0.1 * amax  # no step larger than 10 % per ms
    # without the start anchor the LWR bias at x = 1 shows up as a jump K f(1) / tau^2
    plain = DMP(anchor_start=False).fit(t, Y).rollout(goal=g, dt=0.001)
    assert np.linalg.norm(plain.A[0]) > 10 * np.linalg.norm(r.A[0])
    np.testing.assert_allclose(r.V[0], 0.0)


@pytest.mark.parametrize("field", ["none", "volume_dynamic", "point_static"])
def test_result_does_not_depend_on_dt(approach_demo, field):
    t, Y = approach_demo
    dmp = DMP().fit(t, Y)
    ob = Superquadric(Y[100] + [0.0, 0.0, -0.03], [0.05, 0.05, 0.04])
    params = {"none": None, "point_static": {"p0": 0.1, "eta": 1e-3}}
    cpl = make_field(field, [ob], params.get(field, {"lam": 10.0, "beta": 2.0, "eta": 0.5}))
    runs = {dt: dmp.rollout(dt=dt, coupling=cpl) for dt in (0.0005, 0.001, 0.004)}
    fine = runs[0.0005]
    for dt, r in runs.items():
        err = np.max(np.linalg.norm(_interp(fine.t, r.t, r.Y) - fine.Y, axis=1))
        tol = 2e-5 if field == "none" else 2e-3 * dt / 0.004
        assert err < tol, (dt, err)


def test_temporal_scaling_stretches_time(approach_demo):
    t, Y = approach_demo
    dmp = DMP().fit(t, Y)
    a = dmp.rollout(dt=0.001)
    b = dmp.rollout(dt=0.002, tau=2 * dmp.tau_)
    np.testing.assert_allclose(b.Y, a.Y, atol=1e-9)
    np.testing.assert_allclose(b.V, a.V / 2, atol=1e-9)


def test_local_frame_integration_equals_global(approach_demo):
    """Integrating in a rotated obstacle's frame (fast path) = the general kernel."""
    from scipy.spatial.transform import Rotation

    t, Y = approach_demo
    dmp = DMP().fit(t, Y)
    R = Rotation.from_rotvec([0.4, -0.2, 0.9]).as_matrix()
    sq = Superquadric(Y[100] + [0, 0, -0.03], [0.06, 0.04, 0.05], [1, 2, 1], R)
    f = VolumeDynamic(sq, lam=10.0, beta=2.0, eta=0.5)
    fast = dmp.rollout(coupling=f)
    slow = dmp.rollout(coupling=FieldSum([f, VolumeDynamic(sq, lam=0.0, beta=2.0, eta=0.5)]))
    np.testing.assert_allclose(fast.Y, slow.Y, atol=1e-9)
    assert fast.min_C == pytest.approx(slow.min_C, abs=1e-9)
    assert fast.min_C == pytest.approx(np.min(sq.C(fast.Y)), abs=1e-12)


def test_roundtrip_json(approach_demo):
    t, Y = approach_demo
    dmp = DMP(n_basis=20, form="ijspeert", weights="ls").fit(t, Y)
    back = DMP.from_dict(json.loads(json.dumps(dmp.to_dict())))
    np.testing.assert_array_equal(back.rollout().Y, dmp.rollout().Y)
    with pytest.raises(ValueError, match="schema"):
        DMP.from_dict({"schema": "other"})


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"n_basis": 1}, "n_basis"),
        ({"K": -1.0}, "K"),
        ({"form": "schaal"}, "form"),
        ({"weights": "gp"}, "weights"),
        ({"overlap": 1.5}, "overlap"),
    ],
    ids=["n_basis", "K", "form", "weights", "overlap"],
)
def test_constructor_rejects_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        DMP(**kwargs)


def test_fit_and_rollout_reject_bad_input(approach_demo):
    t, Y = approach_demo
    with pytest.raises(ValueError, match="increasing"):
        DMP().fit(t[::-1], Y)
    with pytest.raises(ValueError, match="before fit"):
        DMP().rollout()
    dmp = DMP().fit(t, Y)
    with pytest.raises(ValueError, match="shape"):
        dmp.rollout(goal=[0.0, 0.0])
    with pytest.raises(ValueError, match="dt"):
        dmp.rollout(dt=0.0)
    with pytest.raises(ValueError, match="coupling"):
        steering = {"gamma": 20.0, "beta": 3.0}
        dmp.rollout(coupling=make_field("steering", [Superquadric([0, 0], [1, 1])], steering))
