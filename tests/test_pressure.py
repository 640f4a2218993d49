"""Non-uniform support pressure (``[plane.pressure]``): statics, friction, dynamics, engines.

Oracles, each independent of the code under test:

* uniform pressure: the boundary-integral closed forms (tests/test_friction.py checks them),
  approached by ``points`` supports on a midpoint grid as N grows;
* tripods: loads from statics; a push against the reduced-coordinate oracle (tests/oracle.py)
  driven by a hand-written three-point friction law;
* linear density: closed-form centre of mass and inertia of a rectangle; the friction
  integrals against brute-force area quadrature (a collapsed Gauss fan about the rotation
  centre, or the boundary point nearest it); the push against the oracle written in the
  centre-of-mass frame;
* engines (pymunk, MuJoCo) with the same support points, loads and mass distribution;
* the shifted centre of pressure on the Figure 5 triangle: the documented change of the
  final contact (docs/physics.md);
* scenario validation through ``pushpose.cli.main`` (exit 2, one line naming file and key).
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import oracle  # tests/oracle.py
import pytest
from conftest import bundled

import pushpose
import pushpose.pressure as pressure_mod
from pushpose.analytic.friction import FAR_FIELD, friction_data, friction_integrals
from pushpose.analytic.model import build_model
from pushpose.analytic.solve import solve_push
from pushpose.cli import main
from pushpose.engines.support import pressure_support, support_points
from pushpose.errors import ScenarioError
from pushpose.geometry import EllipseShape, PolygonShape, initial_pose, make_object, rot
from pushpose.pressure import SupportPressure, linear_moments, resolve_pressure, tripod_weights
from pushpose.scenario import PressureSpec

TRI = PolygonShape.from_listed(np.array([[0.0, 0.0], [0.12, 0.0], [0.04, 0.09]]))
ELL = EllipseShape(0.06, 0.035)
#: Tripod legs under the Figure 5 triangle (body frame, m): unequal loads from statics.
LEGS = ((-0.04, -0.025), (0.05, -0.02), (-0.005, 0.05))
#: A density twice as large at the right end: the centre of mass moves 6.2 mm right.
GRADIENT = (10.0, 0.0)


def triangle(s0: float, **pressure) -> pushpose.Scenario:
    sc = dataclasses.replace(bundled("figure5-triangle"), sweep=None).replace_value("start.s0", s0)
    if pressure:
        sc = dataclasses.replace(sc, plane=dataclasses.replace(sc.plane, pressure=PressureSpec(**pressure)))
    return sc


def analytic_contract(sc):
    """Analytic push with poses in the contract's body frame (area centroid)."""
    model = build_model(sc)
    sol = solve_push(model)
    Y = model.to_contract(sol.Y)
    return sol.t, np.column_stack([Y[:, 0], Y[:, 1], np.degrees(Y[:, 2])]), np.degrees(Y[:, 6]), model


# ---------------------------------------------------------------------------------------
# Statics and the mass distribution
# ---------------------------------------------------------------------------------------


def test_uniform_table_is_the_default_and_changes_nothing():
    sc = triangle(0.08)
    explicit = triangle(0.08, kind="uniform")
    assert explicit.plane == sc.plane
    a = pushpose.simulate(sc)
    b = pushpose.simulate(explicit)
    np.testing.assert_array_equal(a.pose, b.pose)
    np.testing.assert_array_equal(a.u, b.u)
    model = build_model(sc)
    assert model.friction.kind == 0 and not np.any(model.com_offset)
    assert model.to_contract(model.y0) is model.y0  # no shift, not even a copy


def test_tripod_loads_follow_from_statics():
    p = resolve_pressure(PressureSpec("points", points=LEGS), TRI)
    w = p.weights
    assert np.all(w > 0) and w.sum() == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(w @ np.array(LEGS), 0.0, atol=1e-16)  # centre of pressure = CoM
    # unequal loads: the legs are not symmetric about the centroid
    assert w.max() - w.min() > 0.05
    assert p.com.tolist() == [0.0, 0.0] and p.gyration_sq == TRI.gyration_sq  # mass stays uniform
    np.testing.assert_allclose(tripod_weights(np.array(LEGS), np.zeros(2)), w, rtol=0, atol=1e-15)


@pytest.mark.parametrize("g", [(8.0, 0.0), (0.0, -12.0), (6.0, 9.0)])
def test_linear_density_moments_of_a_rectangle(g):
    a, b = 0.12, 0.07
    rect = PolygonShape.from_listed(np.array([[0, 0], [a, 0], [a, b], [0, b]]) + 0.3)
    com, eta2 = linear_moments(rect, g)
    # rho = 1 + g.p over [-a/2, a/2] x [-b/2, b/2]: c = (gx a^2/12, gy b^2/12); the third
    # moments vanish, so I_origin / m = (a^2 + b^2)/12 and I_cm = I_origin - m |c|^2
    c = np.array([g[0] * a * a / 12, g[1] * b * b / 12])
    np.testing.assert_allclose(com, c, rtol=1e-13, atol=1e-15)
    assert eta2 == pytest.approx((a * a + b * b) / 12 - c @ c, rel=1e-13)
    p = resolve_pressure(PressureSpec("linear", gradient=g), rect)
    assert p.shifted and p.gyration_sq == pytest.approx(eta2, rel=1e-15)


def test_linear_density_moments_of_the_triangle():
    com, eta2 = linear_moments(TRI, GRADIENT)
    # a triangle centred at 0: int p p^T dA = (A / 12) sum_i v_i v_i^T, and c = J g / A
    v = TRI.vertices
    np.testing.assert_allclose(com, (v.T @ v / 12) @ np.array(GRADIENT), rtol=1e-13)
    np.testing.assert_allclose(com, [6.2222222222222e-3, -1.0e-3], rtol=1e-12)
    # against a fine midpoint grid (cell centroids and areas, weighted by the density)
    pts, w = support_points(TRI, 40000)
    rho = w * (1.0 + pts @ np.array(GRADIENT))
    c = rho @ pts / rho.sum()
    i0 = rho @ (pts * pts).sum(1) / rho.sum()
    np.testing.assert_allclose(com, c, atol=1e-6)  # O(h^2): the cells' own second moments
    assert eta2 == pytest.approx(i0 - c @ c, rel=1e-3)


# ---------------------------------------------------------------------------------------
# Friction of the distributions
# ---------------------------------------------------------------------------------------

FIELDS = [((0.01, -0.004), 1.0), ((0.05, 0.02), 1.0), ((0.3, 0.1), 0.5), ((0.0, 0.0), 2.0)]


def _points_data(shape, pts, wts, eps=None):
    p = resolve_pressure(PressureSpec("points", points=tuple(map(tuple, pts)), weights=tuple(wts)), shape)
    if eps is not None:
        p = dataclasses.replace(p, torsion_radius=eps)
    return friction_data(shape, p)


@pytest.mark.parametrize("shape", [TRI, ELL], ids=["triangle", "ellipse"])
def test_uniform_grid_of_points_converges_to_the_closed_form(shape):
    ref = [friction_integrals(shape, np.array(vb), w) for vb, w in FIELDS]
    errs = []
    for n in (75, 300, 1200, 4800):
        d = _points_data(shape, *support_points(shape, n))
        e = 0.0
        for (vb, w), (F, T, Ph) in zip(FIELDS, ref, strict=True):
            f, t, ph = friction_integrals(d, np.array(vb), w)
            e = max(e, np.abs(f - F).max() / shape.area, abs(t - T) / (shape.area * shape.radius()))
            e = max(e, abs(ph - Ph) / Ph)
        errs.append(e)
    # a midpoint rule with a kink at the rotation centre: the error falls about like 1/N
    assert all(b < 0.6 * a for a, b in itertools.pairwise(errs)), errs
    assert errs[-1] < 3e-4 and errs[0] / errs[-1] > 20, errs
    # a pure translation is exact with any points centred on the centroid
    pts, wts = support_points(shape, 75)
    f, t, _ = friction_integrals(_points_data(shape, pts, wts), np.array([0.02, 0.03]), 0.0)
    np.testing.assert_allclose(f, shape.area * np.array([0.02, 0.03]) / math.hypot(0.02, 0.03), rtol=1e-13)
    assert abs(t) < 1e-15


def _soft_points(q, loads, eps, vb, w):
    """The soft point law written out: dissipation sum L_i sqrt(|v_i|^2 + eps^2 w^2)."""
    v = np.stack([vb[0] - w * q[:, 1], vb[1] + w * q[:, 0]], axis=1)
    s = np.sqrt((v * v).sum(1) + (eps * w) ** 2)
    F = (loads[:, None] * v / s[:, None]).sum(0)
    T = (loads * (q[:, 0] * v[:, 1] - q[:, 1] * v[:, 0] + eps * eps * w) / s).sum()
    return F, T, (loads * s).sum()


def test_point_supports_are_the_finite_sums():
    w = tripod_weights(np.array(LEGS), np.zeros(2))
    loads = w * TRI.area
    q = np.array(LEGS)
    rng = np.random.default_rng(3)
    for eps in (0.0, 7e-5):
        d = _points_data(TRI, LEGS, w, eps)
        for _ in range(50):
            vb, om = rng.normal(size=2) * 0.05, rng.normal()
            F, T, Ph = friction_integrals(d, vb, om)
            F0, T0, Ph0 = _soft_points(q, loads, eps, vb, om)
            np.testing.assert_allclose(F, F0, rtol=1e-13, atol=1e-18)
            assert abs(T - T0) <= 1e-12 * abs(T0) + 1e-19
            assert abs(Ph - Ph0) <= 1e-13 * Ph0
        # (Fint, Tint) is the gradient of Phi (what the start from rest relies on)
        vb, om, h = np.array([0.01, -0.02]), 0.7, 1e-7
        F, T, _ = friction_integrals(d, vb, om)
        num = [
            (
                friction_integrals(d, vb + h * e[:2], om + h * e[2])[2]
                - friction_integrals(d, vb - h * e[:2], om - h * e[2])[2]
            )
            / (2 * h)
            for e in np.eye(3)
        ]
        np.testing.assert_allclose(num, [F[0], F[1], T], rtol=1e-6, atol=1e-12)
    # a leg exactly at the rotation centre: zero subgradient (bare), a spinning foot (soft)
    c = q[1]
    vb = np.array([c[1], -c[0]])  # c = J vb / w with w = 1
    F, T, _ = friction_integrals(_points_data(TRI, LEGS, w, 0.0), vb, 1.0)
    assert np.all(np.isfinite(F)) and np.isfinite(T)


def _gauss01(n):
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1), 0.5 * w


def brute_linear(verts, rho0, g, vb, w, n=120):
    """Area quadrature of the weighted direction field: a collapsed Gauss fan about the
    rotation centre when inside, else about the boundary point nearest it."""
    nxt = np.roll(verts, -1, axis=0)
    e = nxt - verts
    nrm = np.stack([e[:, 1], -e[:, 0]], axis=1)
    c = np.array([-vb[1] / w, vb[0] / w])
    if np.all(((c - verts) * nrm).sum(1) < 0):
        apex = c
    else:
        t = np.clip(((c - verts) * e).sum(1) / (e * e).sum(1), 0, 1)
        near = verts + t[:, None] * e
        apex = near[np.argmin(np.linalg.norm(near - c, axis=1))]
    x, wx = _gauss01(n)
    xi, eta = np.meshgrid(x, x, indexing="ij")
    wq = np.outer(wx, wx) * xi
    tot = np.zeros(4)
    for a, b in zip(verts, nxt, strict=True):
        da, db = a - apex, b - apex
        det = da[0] * db[1] - da[1] * db[0]
        p = apex + (xi * (1 - eta))[..., None] * da + (xi * eta)[..., None] * db
        wt = wq * det * (rho0 + p @ g)
        vx, vy = vb[0] - w * p[..., 1], vb[1] + w * p[..., 0]
        sp = np.hypot(vx, vy)
        tot[0] += (wt * vx / sp).sum()
        tot[1] += (wt * vy / sp).sum()
        tot[2] += (wt * (p[..., 0] * vy - p[..., 1] * vx) / sp).sum()
        tot[3] += (wt * sp).sum()
    return tot


def _linear_data(g=(12.0, -5.0), shape=TRI):
    p = resolve_pressure(PressureSpec("linear", gradient=g), shape)
    return p, friction_data(shape, p)


def test_linear_friction_against_brute_force_quadrature():
    p, d = _linear_data()
    assert d.kind == 3 and d.area_w.sum() == pytest.approx(TRI.area, rel=1e-14)
    np.testing.assert_allclose(d.verts, TRI.vertices - p.com, rtol=0, atol=1e-17)  # the CoM frame
    rng = np.random.default_rng(0)
    cors = [rng.uniform(-0.06, 0.06, 2) for _ in range(12)]  # inside and just outside
    cors += [rng.uniform(-0.5, 0.5, 2) for _ in range(6)]  # outside, near field
    cors += [d.verts[0], d.verts[2], 0.3 * d.verts[1] + 0.7 * d.verts[2] + [0.0, 0.01]]
    worst = 0.0
    for c in cors:
        w = rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 3.0)
        vb = np.array([c[1] * w, -c[0] * w])  # c = J vb / w
        f, t, ph = friction_integrals(d, vb, w)
        ref = brute_linear(d.verts, d.dens[0], d.dens[1:3], vb, w)
        got = np.array([f[0], f[1], t, ph])
        worst = max(worst, float(np.abs(got - ref).max() / np.abs(ref).max()))
    assert worst < 1e-10, worst


def test_linear_friction_identities_and_far_field_switch():
    _, d = _linear_data()
    # pure translation: the weights sum to the area and are centred on the CoM (origin)
    f, t, ph = friction_integrals(d, np.array([0.3, 0.4]), 0.0)
    np.testing.assert_allclose(f, TRI.area * np.array([0.6, 0.8]), rtol=1e-13)
    assert abs(t) < 1e-17 and ph == pytest.approx(0.5 * TRI.area, rel=1e-13)
    # gradient identity
    vb, om, h = np.array([0.01, -0.02]), 0.7, 1e-7
    F, T, _ = friction_integrals(d, vb, om)
    num = [
        (
            friction_integrals(d, vb + h * e[:2], om + h * e[2])[2]
            - friction_integrals(d, vb - h * e[:2], om - h * e[2])[2]
        )
        / (2 * h)
        for e in np.eye(3)
    ]
    np.testing.assert_allclose(num, [F[0], F[1], T], rtol=1e-7)
    # the closed form and the area rule meet at the far-field switch
    for ang in np.linspace(0.0, 6.0, 7):
        c = FAR_FIELD * d.radius * np.array([math.cos(ang), math.sin(ang)])
        vals = []
        for s in (1 - 1e-9, 1 + 1e-9):
            vb = np.array([c[1], -c[0]]) * s
            f, t, ph = friction_integrals(d, vb, 1.0)
            vals.append(np.array([f[0], f[1], t, ph]))
        assert np.abs(vals[0] - vals[1]).max() / np.abs(vals[0]).max() < 1e-8
    # a zero gradient is the uniform closed form
    _, d0 = _linear_data((0.0, 0.0))
    rng = np.random.default_rng(5)
    for _ in range(200):
        vb, om = rng.normal(size=2) * 0.05, rng.normal()
        a, b = friction_integrals(d0, vb, om), friction_integrals(TRI, vb, om)
        np.testing.assert_allclose(np.r_[a[0], a[1], a[2]], np.r_[b[0], b[1], b[2]], rtol=1e-11, atol=1e-18)


# ---------------------------------------------------------------------------------------
# Dynamics
# ---------------------------------------------------------------------------------------

TIMES = np.linspace(0.0, 1.0, 11)
ROWS = np.rint(TIMES / 0.01).astype(int)


def _leg_speeds(Y, legs):
    th, vx, vy, w = Y[:, 2], Y[:, 3], Y[:, 4], Y[:, 5]
    out = []
    for p in legs:
        rx = np.cos(th) * p[0] - np.sin(th) * p[1]
        ry = np.sin(th) * p[0] + np.cos(th) * p[1]
        out.append(np.hypot(vx - w * ry, vy + w * rx))
    return np.array(out), np.abs(w) * TRI.radius()


@pytest.mark.parametrize("s0", [0.03, 0.08])
def test_tripod_push_matches_the_oracle_with_three_point_friction(s0):
    sc = triangle(s0, kind="points", points=LEGS)
    q = np.array(LEGS)
    loads = tripod_weights(q, np.zeros(2)) * TRI.area
    eps = pressure_mod.TORSION_RADIUS * TRI.radius()
    r = oracle.oracle_push(
        sc, TIMES, friction=lambda vb, om: _soft_points(q, loads, eps, vb, om), rtol=1e-10, atol=1e-12
    )
    tr = pushpose.simulate(sc)
    assert np.max(np.abs(r["u"] - tr.u[ROWS])) < 1e-6
    assert np.max(np.abs(r["theta"] - tr.pose[ROWS, 2])) < 1e-6
    assert np.max(np.hypot(r["x"] - tr.pose[ROWS, 0], r["y"] - tr.pose[ROWS, 1])) < 1e-9
    if s0 == 0.03:  # this push pivots on leg 1 for a while: the soft-point branch is exercised
        sol = solve_push(build_model(sc), t_grid=np.linspace(0.0, 1.0, 1001))
        speeds, scale = _leg_speeds(sol.Y[1:], q)
        assert np.mean(speeds[1] < 0.01 * scale[None, :]) > 0.02


def test_tripod_torsion_radius():
    sc = triangle(0.03, kind="points", points=LEGS)
    eps = pressure_mod.TORSION_RADIUS * TRI.radius()
    assert build_model(sc).friction.dens[3] == eps
    explicit = triangle(0.03, kind="points", points=LEGS, torsion_radius=eps / 10)
    assert build_model(explicit).friction.dens[3] == eps / 10
    bare = triangle(0.03, kind="points", points=LEGS, torsion_radius=0.0)
    assert build_model(bare).friction.dens[3] == 0.0
    # this push pivots on a leg for 50 ms: a ten times smaller radius moves u by 0.002 deg
    a = pushpose.simulate(sc)
    b = pushpose.simulate(explicit)
    assert np.max(np.abs(a.u - b.u)) < 0.01


def test_linear_model_works_about_the_centre_of_mass():
    sc = triangle(0.0746, kind="linear", gradient=GRADIENT)
    model = build_model(sc)
    obj = make_object(sc.object)
    c = model.com_offset
    np.testing.assert_allclose(c, linear_moments(obj, GRADIENT)[0], rtol=1e-14)
    x0, y0, th0 = initial_pose(model.finger, obj, sc.start.s0, math.radians(sc.start.u0))
    np.testing.assert_allclose(model.pose0, (x0, y0, th0), rtol=0, atol=1e-15)
    np.testing.assert_allclose(model.y0[:2], np.array([x0, y0]) + rot(th0) @ c, rtol=0, atol=1e-15)
    assert model.arrays[6] == pytest.approx(linear_moments(obj, GRADIENT)[1], rel=1e-15)
    np.testing.assert_allclose(model.arrays[3], obj.vertices - c, atol=1e-17)
    Y = np.random.default_rng(1).normal(size=(5, 8))
    np.testing.assert_allclose(model.to_contract(model.to_kernel(Y)), Y, rtol=0, atol=1e-15)
    # the velocity converts as a rigid body's: the origin's = the CoM's - w J R c
    k = model.to_kernel(Y)
    rc = np.stack(
        [np.cos(Y[:, 2]) * c[0] - np.sin(Y[:, 2]) * c[1], np.sin(Y[:, 2]) * c[0] + np.cos(Y[:, 2]) * c[1]], 1
    )
    np.testing.assert_allclose(
        k[:, 3:5], Y[:, 3:5] + Y[:, 5:6] * np.stack([-rc[:, 1], rc[:, 0]], 1), atol=1e-15
    )


def test_linear_push_matches_the_oracle_in_the_centre_of_mass_frame(monkeypatch):
    sc = triangle(0.0746, kind="linear", gradient=GRADIENT)
    obj = make_object(sc.object)
    p = resolve_pressure(sc.plane.pressure, obj)
    # the oracle's own geometry, in the centre-of-mass frame, with eta^2 = I_cm / m
    shifted = PolygonShape.from_listed(np.asarray(sc.object.vertices))
    object.__setattr__(shifted, "vertices", shifted.vertices - p.com)
    object.__setattr__(shifted, "gyration_sq", p.gyration_sq)
    monkeypatch.setattr(oracle, "make_object", lambda spec, **kw: shifted)
    data = friction_data(obj, p)  # shared, as the oracle shares the uniform friction
    r = oracle.oracle_push(
        sc, TIMES, friction=lambda vb, om: friction_integrals(data, vb, om), rtol=1e-11, atol=1e-13
    )
    _, pose, u, _ = analytic_contract(sc)
    th = np.radians(r["theta"])
    # the oracle's x, y is the centre of mass: back to the area centroid
    x = r["x"] - (np.cos(th) * p.com[0] - np.sin(th) * p.com[1])
    y = r["y"] - (np.sin(th) * p.com[0] + np.cos(th) * p.com[1])
    assert np.max(np.abs(r["u"] - u[ROWS])) < 1e-5  # measured 3e-7 deg
    assert np.max(np.abs(r["theta"] - pose[ROWS, 2])) < 1e-5
    assert np.max(np.hypot(x - pose[ROWS, 0], y - pose[ROWS, 1])) < 1e-8


def test_analytic_outputs_are_in_the_contract_frame():
    """Needs ``solution_to_trajectory`` to convert the kernel states with ``model.to_contract``."""
    sc = triangle(0.0746, kind="linear", gradient=GRADIENT)
    tr = pushpose.simulate(sc)
    _, pose, _, model = analytic_contract(sc)
    x0, y0, th0 = model.pose0
    np.testing.assert_allclose(tr.pose[0], [x0, y0, math.degrees(th0)], atol=1e-12)
    np.testing.assert_allclose(tr.pose, pose, atol=1e-12)
    assert not any(e.kind == "recontact" for e in tr.events)


def test_shifted_centre_of_pressure_changes_the_contact_motion():
    """Figure 5 triangle, density 1 + 10 x (the centre of mass 6.2 mm towards the heavier
    vertex): the final contact moves by -6.7 deg at s0 = 0.0746 (docs/physics.md)."""
    s0 = 0.0746
    uni = pushpose.simulate(triangle(s0))
    lin = pushpose.simulate(triangle(s0, kind="linear", gradient=GRADIENT))
    du = lin.u[-1] - uni.u[-1]
    assert -8.0 < du < -5.0, du
    # the centre of mass moved the other way turns the contact the other way (+3.6 deg)
    mir = pushpose.simulate(triangle(s0, kind="linear", gradient=(-10.0, 0.0)))
    assert 2.0 < mir.u[-1] - uni.u[-1] < 5.0


# ---------------------------------------------------------------------------------------
# Engines: the same points, loads and mass distribution
# ---------------------------------------------------------------------------------------


def _engine_errors(sc, backend):
    _, pose, u, _ = analytic_contract(sc)
    tr = pushpose.simulate(sc, backend=backend)
    ok = np.isfinite(u) & np.isfinite(tr.u)
    return (
        float(np.max(np.abs(u[ok] - tr.u[ok]))),
        float(abs(pose[-1, 2] - tr.pose[-1, 2])),
        float(np.hypot(*(pose[-1, :2] - tr.pose[-1, :2]))),
        tr,
    )


@pytest.mark.parametrize(
    ("backend", "pressure", "u_bound"),
    [
        ("pymunk", dict(kind="points", points=LEGS), 0.05),
        ("mujoco", dict(kind="points", points=LEGS), 0.3),
        ("pymunk", dict(kind="linear", gradient=GRADIENT), 0.1),
        ("mujoco", dict(kind="linear", gradient=GRADIENT), 0.3),
    ],
    ids=["pymunk-tripod", "mujoco-tripod", "pymunk-linear", "mujoco-linear"],
)
def test_engines_agree_with_the_analytic_model(backend, pressure, u_bound):
    sc = triangle(0.0746, **pressure)
    du, dth, dpos, tr = _engine_errors(sc, backend)
    assert du < u_bound and dth < u_bound, (du, dth)
    assert dpos < 5e-4, dpos
    assert tr.meta["support_pressure"] == pressure["kind"]
    if pressure["kind"] == "points":
        assert tr.meta["support_points"] == 3


def test_mujoco_feet_carry_the_loads_and_the_mass_moves():
    mujoco = pytest.importorskip("mujoco")
    from pushpose.engines import mujoco as mb

    for pressure, n in (
        (PressureSpec("points", points=LEGS), 3),
        (PressureSpec("linear", gradient=GRADIENT), 256),
    ):
        p = resolve_pressure(pressure, TRI)
        pm = mb.build_model(TRI, {}, mass=0.1, plane_mu=0.3, pressure=p)
        d = mujoco.MjData(pm.model)
        mb.settle(pm, d, 0.1)
        loads = mb.support_normal_forces(pm, d)
        assert pm.n_support == pytest.approx(n, rel=0.1)
        np.testing.assert_allclose(loads, 0.1 * 9.81 * pm.weights, rtol=2e-3, atol=1e-6)
        np.testing.assert_allclose(pm.weights @ pm.points, p.com, atol=1e-15)
        # composite mass, centre of mass and inertia about it of object + feet
        m = pm.model
        mujoco.mj_forward(m, d)
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
        ids = [body] + [i for i in range(m.nbody) if m.body_parentid[i] == body]
        mass = m.body_mass[ids]
        pos = np.array(
            [m.body_pos[i][:2] + m.body_ipos[i][:2] if i != body else m.body_ipos[i][:2] for i in ids]
        )
        com = mass @ pos / mass.sum()
        inertia = sum(
            m.body_inertia[i][2] + mi * float((q - com) @ (q - com))
            for i, mi, q in zip(ids, mass, pos, strict=True)
        )
        np.testing.assert_allclose(com, p.com, atol=1e-9)
        assert mass.sum() == pytest.approx(0.1, rel=2e-6)
        assert inertia == pytest.approx(0.1 * p.gyration_sq, rel=1e-5)


def test_pressure_support_for_engines():
    p = resolve_pressure(PressureSpec("linear", gradient=GRADIENT), TRI)
    pts, w = pressure_support(TRI, p, 512)
    assert w.sum() == pytest.approx(1.0) and np.all(w > 0)
    np.testing.assert_allclose(w @ pts, p.com, atol=1e-15)
    # the loads follow the density: heavier on the right
    assert w[pts[:, 0] > 0.03].mean() > 1.5 * w[pts[:, 0] < -0.03].mean()
    pts, w = pressure_support(TRI, resolve_pressure(PressureSpec("points", points=LEGS), TRI), 512)
    assert len(pts) == 3 and w @ pts == pytest.approx(np.zeros(2), abs=1e-16)
    pts0, w0 = support_points(TRI, 300)
    pts1, w1 = pressure_support(TRI, None, 300)
    np.testing.assert_array_equal(pts0, pts1)
    np.testing.assert_array_equal(w0, w1)


def test_support_pressure_value_is_plain_data():
    p = resolve_pressure(None, ELL)
    assert isinstance(p, SupportPressure) and p.kind == "uniform" and not p.shifted
    assert p.density(np.zeros((3, 2))).tolist() == [1.0, 1.0, 1.0]


# ---------------------------------------------------------------------------------------
# Scenario validation: exit 2, one line naming file and key
# ---------------------------------------------------------------------------------------

BASE = """
name = "case"
[object]
shape = "{shape}"
{geometry}
[finger]
shape = "disc"
radius = 0.01
[plane]
mu = 0.3
[plane.pressure]
{pressure}
[start]
s0 = 0.05
u0 = 90.0
[motion]
acceleration = [0.0, 0.1]
duration = 0.2
"""
POLY = "vertices = [[0.0, 0.0], [0.12, 0.0], [0.04, 0.09]]"  # centroid (0.0533, 0.03)
LEGS_TOML = 'kind = "points"\npoints = [[-0.04, -0.025], [0.05, -0.02], [-0.005, 0.05]]'
ELLIPSE = "semi_axes = [0.06, 0.035]"

BAD = [
    (
        "zero weight",
        POLY,
        LEGS_TOML + "\nweights = [1.0, 0.0, 1.0]",
        "plane.pressure.weights[1]",
        "> 0",
    ),
    (
        "negative weight",
        POLY,
        LEGS_TOML + "\nweights = [1.0, 1.0, -1.0]",
        "plane.pressure.weights[2]",
        "> 0",
    ),
    (
        "weights off the CoM",
        POLY,
        LEGS_TOML + "\nweights = [1.0, 1.0, 1.0]",
        "plane.pressure.weights",
        "centre of mass",
    ),
    (
        "weights count",
        POLY,
        LEGS_TOML + "\nweights = [1.0, 1.0]",
        "plane.pressure.weights",
        "one weight per support point",
    ),
    (
        "pressure not positive",
        POLY,
        'kind = "linear"\ngradient = [20.0, 0.0]',
        "plane.pressure.gradient",
        "must stay > 0",
    ),
    (
        "point outside",
        POLY,
        'kind = "points"\npoints = [[-0.04, -0.025], [0.05, -0.02], [-0.005, 0.07]]',
        "plane.pressure.points[2]",
        "outside the object",
    ),
    (
        "two points",
        POLY,
        'kind = "points"\npoints = [[-0.04, -0.025], [0.05, -0.02]]',
        "plane.pressure.points",
        "at least 3",
    ),
    (
        "collinear",
        POLY,
        'kind = "points"\npoints = [[-0.02, 0.0], [0.0, 0.0], [0.02, 0.0]]',
        "plane.pressure.points",
        "collinear",
    ),
    (
        "CoM outside the tripod",
        POLY,
        'kind = "points"\npoints = [[0.01, -0.02], [0.05, -0.02], [0.02, 0.01]]',
        "plane.pressure.points",
        "outside the triangle",
    ),
    (
        "4 points without weights",
        POLY,
        'kind = "points"\npoints = [[0.01, -0.02], [0.05, -0.02], [0.02, 0.01], [-0.04, -0.025]]',
        "plane.pressure.weights",
        "statically indeterminate",
    ),
    (
        "linear ellipse",
        ELLIPSE,
        'kind = "linear"\ngradient = [5.0, 0.0]',
        "plane.pressure.kind",
        "polygons only",
    ),
    ("unknown kind", POLY, 'kind = "parabolic"', "plane.pressure.kind", "must be one of"),
    ("no kind", POLY, "gradient = [5.0, 0.0]", "plane.pressure.kind", "missing required value"),
    (
        "stray key",
        POLY,
        'kind = "points"\npoints = [[-0.04, -0.025], [0.05, -0.02], [-0.005, 0.05]]\ngradient = [1.0, 0.0]',
        "plane.pressure.gradient",
        "unknown key",
    ),
    ("missing gradient", POLY, 'kind = "linear"', "plane.pressure.gradient", "missing required value"),
    (
        "negative torsion radius",
        POLY,
        LEGS_TOML + "\ntorsion_radius = -1e-4",
        "plane.pressure.torsion_radius",
        ">= 0",
    ),
    (
        "torsion radius on linear",
        POLY,
        'kind = "linear"\ngradient = [5.0, 0.0]\ntorsion_radius = 1e-4',
        "plane.pressure.torsion_radius",
        "unknown key",
    ),
    (
        "bad point",
        POLY,
        'kind = "points"\npoints = [[-0.04, -0.025], [0.05], [-0.005, 0.05]]',
        "plane.pressure.points[1]",
        "two numbers",
    ),
]


@pytest.mark.parametrize(
    ("geometry", "pressure", "key", "reason"), [b[1:] for b in BAD], ids=[b[0] for b in BAD]
)
def test_bad_pressure_tables_exit_2_naming_file_and_key(tmp_path, capsys, geometry, pressure, key, reason):
    shape = "ellipse" if geometry == ELLIPSE else "polygon"
    path = tmp_path / "case.toml"
    path.write_text(BASE.format(shape=shape, geometry=geometry, pressure=pressure))
    out = tmp_path / "out.csv"
    code = main(["simulate", str(path), "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1, err
    assert str(path) in err and f": {key}: " in err and reason in err, err
    assert not out.exists()


def test_good_pressure_tables_run(tmp_path, capsys):
    for pressure in (
        LEGS_TOML,
        LEGS_TOML
        + "\nweights = [0.36501901140684411, 0.3231939163498099, 0.311787072243346]\ntorsion_radius = 5e-5",
        'kind = "linear"\ngradient = [10.0, -4.0]',
        'kind = "points"\npoints = [[-0.02, -0.01], [0.02, -0.01], [0.02, 0.01], [-0.02, 0.01]]',
    ):
        path = tmp_path / "case.toml"
        path.write_text(BASE.format(shape="polygon", geometry=POLY, pressure=pressure))
        out = tmp_path / "out.csv"
        assert main(["simulate", str(path), "--out", str(out)]) == 0, capsys.readouterr().err
        assert out.exists()


def test_pressure_cannot_be_swept():
    sc = triangle(0.05)
    with pytest.raises(ScenarioError, match=r"cannot vary 'plane\.pressure'"):
        pressure_mod.validate_pressure(sc.replace_value("plane.pressure", 1.0))
