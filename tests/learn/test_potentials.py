"""Coupling terms: phi = -grad U by finite differences, shapes, steering vs movement_primitives."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lab.learn.potentials import (
    FIELD_METHODS,
    FieldSum,
    PointDynamic,
    PointStatic,
    Steering,
    Superquadric,
    VolumeDynamic,
    VolumeStatic,
    _sq_kernel,
    boundary_points,
    field_parameters,
    make_field,
)
from lab.scenario import Potentials

#: The paper's Table 2 (the scenario schema's defaults).
TABLE2 = Potentials().as_dicts()


def _rot2(a: float) -> np.ndarray:
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


SHAPES = {
    "ellipse2d": Superquadric([-0.5, 0.7], [0.3, 0.2]),
    "rot_box2d": Superquadric([0.1, -0.2], [0.3, 0.15], [2, 3], _rot2(0.7)),
    "ellipsoid3d": Superquadric([0.2, -0.1, 0.4], [0.3, 0.2, 0.25]),
    "rot_superquadric3d": Superquadric(
        [0.2, -0.1, 0.4],
        [0.3, 0.2, 0.25],
        [1, 2, 3],
        Rotation.from_rotvec([0.3, -0.5, 0.8]).as_matrix(),
    ),
}


def _fd_grad(f, y: np.ndarray, h: float = 1e-6) -> np.ndarray:
    g = np.zeros_like(y)
    for i in range(y.size):
        e = np.zeros_like(y)
        e[i] = h
        g[i] = (f(y + e) - f(y - e)) / (2 * h)
    return g


@pytest.mark.parametrize("name", list(SHAPES), ids=list(SHAPES))
def test_superquadric_gradient_and_hessian_match_finite_differences(name):
    """The gradient, and the Hessian products the volume_dynamic kernel uses (H v and H g)."""
    sq = SHAPES[name]
    ev = _sq_kernel(sq)
    rng = np.random.default_rng(1)
    Y = sq.center + rng.uniform(-0.6, 0.6, size=(20, sq.dim))
    h = 1e-6
    for y in Y:
        g = sq.grad_C(y)
        np.testing.assert_allclose(g, _fd_grad(sq.C, y), rtol=1e-6, atol=1e-6)
        v = rng.normal(size=sq.dim)
        out = ev(*np.pad(y, (0, 3 - sq.dim)), *np.pad(v, (0, 3 - sq.dim)))
        for k, u in ((4, v), (7, g)):  # H u by central differences of the gradient along u
            e = h / np.linalg.norm(u)  # a step of h metres along u
            Hu_fd = (sq.grad_C(y + e * u) - sq.grad_C(y - e * u)) / (2 * e)
            scale = 1.0 + np.abs(Hu_fd).max()
            np.testing.assert_allclose(out[k : k + sq.dim], Hu_fd, rtol=1e-5, atol=1e-5 * scale)
    # vectorised over a batch equals one at a time
    np.testing.assert_allclose(sq.C(Y), [sq.C(y) for y in Y])
    assert sq.C(sq.center) == pytest.approx(-1.0)


def _terms(shape: Superquadric):
    return {
        "point_static": PointStatic(shape.center, p0=0.6, eta=1.0),
        "point_dynamic": PointDynamic(shape.center, lam=0.2, beta=2.0),
        "point_dynamic_beta1": PointDynamic(shape.center, lam=0.5, beta=1.0),
        "volume_static": VolumeStatic(shape, A=10.0, eta=1.0),
        "volume_dynamic": VolumeDynamic(shape, lam=10.0, beta=2.0, eta=0.5),
        "volume_dynamic_eta1": VolumeDynamic(shape, lam=10.0, beta=2.0, eta=1.0),
    }


CASES = [(s, t) for s in SHAPES for t in _terms(SHAPES["ellipse2d"])]


@pytest.mark.parametrize(("shape", "term"), CASES, ids=[f"{t}-{s}" for s, t in CASES])
def test_phi_is_minus_gradient_of_potential(shape, term):
    sq = SHAPES[shape]
    field = _terms(sq)[term]
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(400):
        y = sq.center + rng.uniform(-0.7, 0.7, sq.dim)
        v = rng.normal(size=sq.dim)
        if sq.C(y) < 0.05:
            continue
        U = field.potential(y, v)
        if U == 0.0:
            continue
        # stay away from the switching surfaces (cos theta = 0, p = p0) for the FD stencil
        fd = -_fd_grad(lambda z, v=v: field.potential(z, v), y, h=1e-7)
        if not np.all(np.isfinite(fd)):
            continue
        phi = field.phi(y, v)
        np.testing.assert_allclose(phi, fd, rtol=2e-5, atol=1e-6 * (1 + np.abs(fd).max()))
        checked += 1
        if checked >= 25:
            break
    assert checked >= 10, "too few active states sampled"


@pytest.mark.parametrize("shape", list(SHAPES), ids=list(SHAPES))
@pytest.mark.parametrize("cls", [VolumeStatic, VolumeDynamic], ids=["static", "dynamic"])
def test_local_and_global_kernels_agree(shape, cls):
    """The fast kernel in the obstacle frame equals the general kernel rotated back."""
    sq = SHAPES[shape]
    f = cls(sq, **TABLE2["volume_static" if cls is VolumeStatic else "volume_dynamic"])
    R, c = f.frame()
    kg, kl = f.kernel(), f.kernel(local=True)
    rng = np.random.default_rng(3)
    for _ in range(30):
        y = np.zeros(3)
        v = np.zeros(3)
        y[: sq.dim] = sq.center + rng.uniform(-0.8, 0.8, sq.dim)
        v[: sq.dim] = rng.normal(size=sq.dim)
        a_g = np.array(kg(*y, *v))
        a_l = np.array(kl(*((y - c) @ R), *(v @ R)))
        np.testing.assert_allclose(a_g[3], a_l[3], rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(a_g[:3], R @ a_l[:3], rtol=1e-9, atol=1e-9)
        assert a_g[3] == pytest.approx(sq.C(y[: sq.dim]), rel=1e-12, abs=1e-12)


def test_steering_matches_movement_primitives_3d():
    """Same formula as movement_primitives' obstacle_avoidance_acceleration_3d, which has no
    cut-off at pi/2, so compare only states with the angle below pi/2."""
    ct = pytest.importorskip("movement_primitives.dmp._coupling_terms")
    obstacle_avoidance_acceleration_3d = ct.obstacle_avoidance_acceleration_3d

    o = np.array([0.3, -0.2, 0.5])
    st = Steering(o, gamma=20.0, beta=3.0)
    rng = np.random.default_rng(5)
    n = 0
    while n < 30:
        y, v = rng.normal(size=3), rng.normal(size=3)
        if (o - y) @ v <= 0:
            continue
        ref = obstacle_avoidance_acceleration_3d(y, v, o, gamma=20.0, beta=3.0)
        np.testing.assert_allclose(st.phi(y, v), ref, rtol=1e-6, atol=1e-9)
        n += 1


def test_steering_does_no_work_and_turns_away_on_both_sides_in_2d():
    st = Steering([0.0, 0.0], gamma=20.0, beta=3.0)
    v = np.array([1.0, 0.0])
    for side in (+1.0, -1.0):
        y = np.array([-0.5, side * 0.1])  # obstacle ahead, slightly to one side
        a = st.phi(y, v)
        assert a @ v == pytest.approx(0.0, abs=1e-12)
        assert np.sign(a[1]) == side  # pushed further to its own side, away from o
    assert np.all(st.phi(np.array([0.5, 0.1]), v) == 0.0)  # moving away: no term
    assert math.isnan(st.potential(np.zeros(2), v))


def test_fields_vanish_at_zero_velocity_and_point_static_outside_p0():
    sq = SHAPES["ellipsoid3d"]
    y = sq.center + np.array([0.5, 0.0, 0.0])
    for f in (
        PointDynamic(sq.center, **TABLE2["point_dynamic"]),
        Steering(sq.center, **TABLE2["steering"]),
        VolumeDynamic(sq, **TABLE2["volume_dynamic"]),
    ):
        assert np.all(f.phi(y, np.zeros(3)) == 0.0)
    assert np.all(PointStatic(sq.center, p0=0.1, eta=1.0).phi(y, np.ones(3)) == 0.0)


def test_field_sum_adds_terms_and_reports_min_C():
    a = Superquadric([0.0, 0.0, 0.0], [0.1, 0.1, 0.1])
    b = Superquadric([1.0, 0.0, 0.0], [0.2, 0.1, 0.1])
    fs = make_field("volume_static", [a, b], TABLE2["volume_static"])
    assert isinstance(fs, FieldSum)
    y, v = np.array([0.5, 0.3, 0.0]), np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(
        fs.phi(y, v),
        VolumeStatic(a, 10.0, 1.0).phi(y, v) + VolumeStatic(b, 10.0, 1.0).phi(y, v),
        rtol=1e-12,
    )
    c = fs.kernel()(*y, *v)[3]
    assert c == pytest.approx(min(a.C(y), b.C(y)))
    assert fs.potential(y, v) == pytest.approx(
        VolumeStatic(a, 10.0, 1.0).potential(y, v) + VolumeStatic(b, 10.0, 1.0).potential(y, v)
    )


@pytest.mark.parametrize("name", ["ellipsoid3d", "rot_superquadric3d", "ellipse2d", "rot_box2d"])
def test_point_methods_see_points_on_the_obstacle_boundary(name):
    sq = SHAPES[name]
    pts = boundary_points(sq)
    assert pts.shape == ((26, 3) if sq.dim == 3 else (16, 2))
    np.testing.assert_allclose(sq.C(pts), 0.0, atol=1e-9)  # on the surface
    np.testing.assert_allclose(pts.mean(axis=0), sq.center, atol=1e-9)  # all around it
    terms = make_field("point_static", [sq], TABLE2["point_static"]).terms
    np.testing.assert_array_equal(np.array([t.o for t in terms]), pts)


@pytest.mark.parametrize("method", ["point_static", "point_dynamic", "steering"])
@pytest.mark.parametrize("name", ["rot_superquadric3d", "rot_box2d"])
def test_point_set_kernel_equals_the_sum_of_its_terms(method, name):
    sq = SHAPES[name]
    params = {**TABLE2[method], **({"p0": 0.4} if method == "point_static" else {})}
    field = make_field(method, [sq], params)
    plain = FieldSum(field.terms)
    rng = np.random.default_rng(3)
    d = sq.dim
    for _ in range(40):
        y = sq.center + rng.uniform(-0.6, 0.6, d)
        v = rng.normal(size=d)
        np.testing.assert_allclose(field.phi(y, v), plain.phi(y, v), rtol=1e-9, atol=1e-12)
    assert np.any(field.phi(sq.center + 0.35, np.full(d, -1.0)) != 0.0)


def test_make_field_names_and_errors():
    sq = SHAPES["ellipsoid3d"]
    assert make_field("none", [sq], None) is None
    kinds = {m: type(make_field(m, [sq], TABLE2[m])).__name__ for m in FIELD_METHODS}
    assert kinds == {
        "point_static": "PointSetSum",  # one point term per boundary point
        "point_dynamic": "PointSetSum",
        "steering": "PointSetSum",
        "volume_static": "VolumeStatic",
        "volume_dynamic": "VolumeDynamic",
    }
    ps = make_field("point_static", [sq], {"p0": 0.3, "eta": 2.0})
    assert len(ps.terms) == 26 and {t.p0 for t in ps.terms} == {0.3}
    assert make_field("volume_dynamic", [sq], TABLE2["volume_dynamic"]).eta == 0.5
    assert {m: field_parameters(m) for m in FIELD_METHODS} == {
        m: tuple(p) for m, p in TABLE2.items()
    }  # the schema gives exactly the terms' parameters
    with pytest.raises(ValueError, match="unknown field method"):
        make_field("potential", [sq], None)
    with pytest.raises(ValueError, match=r"'steering' takes the parameters \('gamma', 'beta'\)"):
        make_field("steering", [sq], {"p0": 1.0})
    with pytest.raises(ValueError, match="got \\['gamma'\\]"):
        make_field("steering", [sq], {"gamma": 1.0})


@pytest.mark.parametrize(
    "kwargs",
    [
        {"center": [0, 0, 0], "semi_axes": [0.1, 0.0, 0.1]},
        {"center": [0, 0, 0], "semi_axes": [0.1, 0.1, 0.1], "exponents": [1, 1.5, 1]},
        {"center": [0, 0, 0], "semi_axes": [0.1, 0.1]},
        {"center": [0, 0, 0], "semi_axes": [0.1, 0.1, 0.1], "rotation": np.diag([1, 1, -1])},
        {"center": [0, 0, 0, 0], "semi_axes": [0.1, 0.1, 0.1, 0.1]},
    ],
    ids=["zero_axis", "non_integer_exponent", "dim_mismatch", "reflection", "4d"],
)
def test_superquadric_rejects_bad_input(kwargs):
    with pytest.raises(ValueError, match="Superquadric"):
        Superquadric(**kwargs)
