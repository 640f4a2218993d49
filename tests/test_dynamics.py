"""The analytic contact-motion model: conservation laws, symmetries, the paper's two forms,
the start from rest and contact events. The independent reduced-coordinate formulation is
in ``oracle.py`` / ``test_oracle_agreement.py``."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import bundled, with_plane_mu
from scipy.integrate import simpson

import pushpose
from pushpose.analytic.friction import friction_integrals
from pushpose.analytic.kernels import (
    EDGE,
    FORM_MULTIPLIER,
    FORM_PAPER,
    FS_NONE,
    PAPER_SWITCH,
    SMOOTH,
    VERTEX,
    _gauss_objective,
    contact_dynamics,
    finger_curve,
    initial_accelerations,
    object_curve,
)
from pushpose.analytic.model import build_model
from pushpose.analytic.solve import solve_push
from pushpose.geometry import EllipseShape, rot
from pushpose.scenario import MotionSegment, ObjectSpec, StartSpec


def contact_rhs(t, y, mode, k, model, form, out):
    """dy/dt into ``out`` for a frictionless finger; returns lambda (m/s^2)."""
    return contact_dynamics(t, y, mode, k, FS_NONE, model, form, out)[0]


PAIRS = ["figure5-triangle", "hexagon", "ellipse-ellipse", "line-ellipse", "disc-ellipse"]


def _square(side=0.08):
    return ObjectSpec(shape="polygon", vertices=((0, 0), (side, 0), (side, side), (0, side)), mass=0.1)


def _u_for_normal(finger, n):
    """Finger parameter whose outward normal is n (world), for a disc or an ellipse."""
    nl = rot(-finger.angle) @ n
    if finger.kind == "disc":
        return math.atan2(nl[1], nl[0])
    return math.atan2(nl[1] / finger.a, nl[0] / finger.b)


def _random_state(model, rng, mode, k):
    """A random velocity state whose contact geometry is consistent: in edge and smooth
    modes the normals are opposite (the paper's (6)), which both forms assume."""
    y = model.y0.copy()
    y[3:5] = rng.normal(0, 0.1, 2)
    y[5] = rng.normal(0, 2.0)
    if mode == SMOOTH:
        y[7] += rng.normal(0, 0.3)
    elif mode == EDGE:
        y[7] = rng.uniform(model.shape.S[k], model.shape.S[k + 1])
    (_fkind, _fp, okind, verts, S, *_r) = model.arrays
    _, _, b1x, b1y, _, _ = object_curve(okind, verts, S, mode, k, y[7])
    if model.finger.kind == "line":
        y[6] += rng.normal(0, 0.01)
        if mode != VERTEX:  # the line's normal is fixed: theta follows from s
            nb = np.array([b1y, -b1x])
            nf = model.finger.normal(y[6])
            y[2] = math.atan2(-nf[1], -nf[0]) - math.atan2(nb[1], nb[0])
        return y
    y[2] += rng.normal(0, 0.5)
    if mode == VERTEX:
        y[6] += rng.normal(0, 0.2)
    else:
        nb = rot(y[2]) @ np.array([b1y, -b1x])
        y[6] = _u_for_normal(model.finger, -nb / np.linalg.norm(nb))
    return y


@pytest.mark.parametrize("name", PAIRS)
def test_paper_and_multiplier_forms_agree_where_both_are_well_conditioned(name):
    model = build_model(bundled(name))
    rng = np.random.default_rng(5)
    out_p, out_m = np.zeros(8), np.zeros(8)
    modes = [(model.mode0, model.k0)]
    if model.shape.kind == "polygon":
        modes.append((VERTEX, 1))
    checked = 0
    for mode, k in modes:
        for _ in range(200):
            y = _random_state(model, rng, mode, k)
            t = rng.uniform(0, model.scenario.duration)
            bx, by, b1x, b1y, _, _ = object_curve(
                model.arrays[2], model.arrays[3], model.arrays[4], mode, k, y[7]
            )
            beta_dot = abs(bx * b1x + by * b1y) / (math.hypot(b1x, b1y) + 1e-300)
            if mode != VERTEX and beta_dot < 2 * PAPER_SWITCH * model.shape.radius_of_gyration:
                continue  # near the degenerate case the paper form hands over anyway
            lam_p = contact_rhs(t, y, mode, k, model.arrays, FORM_PAPER, out_p)
            lam_m = contact_rhs(t, y, mode, k, model.arrays, FORM_MULTIPLIER, out_m)
            scale = np.abs(out_m).max() + 1.0
            np.testing.assert_allclose(out_p, out_m, rtol=0, atol=1e-11 * scale)
            assert lam_p == pytest.approx(lam_m, rel=1e-10, abs=1e-11)
            checked += 1
    assert checked >= 100


def test_degenerate_case_is_the_papers_14_and_15():
    """With the contact normal through the centroid (beta'.beta = 0) the multiplier form used
    there reduces to (14) wdot = -(mu g / A eta^2) int p x v_hat and to (15): the tangential
    acceleration from the friction force alone, the normal one from the differentiated
    contact constraint (12)."""
    sc = dataclasses.replace(bundled("hexagon"), object=_square(), start=StartSpec(s0=0.04, u0=90.0))
    model = build_model(sc)
    (_fkind, _fp, okind, verts, S, _fr, eta2, mug_a, *_rest) = model.arrays
    rng = np.random.default_rng(2)
    out = np.zeros(8)
    for _ in range(50):
        y = model.y0.copy()
        y[3:5] = rng.normal(0, 0.1, 2)
        y[5] = rng.normal(0, 1.0)
        bx, by, b1x, b1y, _, _ = object_curve(okind, verts, S, EDGE, model.k0, y[7])
        assert bx * b1x + by * b1y == 0.0  # exactly degenerate
        contact_rhs(0.3, y, EDGE, model.k0, model.arrays, FORM_PAPER, out)
        R = rot(y[2])
        vb = R.T @ y[3:5]
        fint, tint, _ = friction_integrals(model.shape, vb, y[5])
        assert out[5] == pytest.approx(-mug_a * tint / eta2, rel=1e-12, abs=1e-14)  # (14)
        tangent = R @ np.array([b1x, b1y])
        assert out[3:5] @ tangent == pytest.approx(-mug_a * (R @ fint) @ tangent, rel=1e-12, abs=1e-14)


@pytest.mark.parametrize("name", PAIRS)
def test_motion_does_not_depend_on_mass(name):
    sc = bundled(name)
    heavy = dataclasses.replace(sc, object=dataclasses.replace(sc.object, mass=sc.object.mass * 37.0))
    a = pushpose.simulate(sc, "analytic")
    b = pushpose.simulate(heavy, "analytic")
    np.testing.assert_array_equal(a.u, b.u)
    np.testing.assert_array_equal(a.pose, b.pose)
    np.testing.assert_allclose(b.normal_force, 37.0 * a.normal_force, rtol=1e-13)


@pytest.mark.parametrize("formulation", ["paper", "multiplier"])
@pytest.mark.parametrize(
    "obj,start",
    [
        (_square(), StartSpec(s0=0.04, u0=90.0)),  # midpoint of the bottom edge
        # the end of the minor axis, (0, -b): pushing broadside is stable (at the end of the
        # major axis it is unstable, and rounding grows into a turn)
        (
            ObjectSpec(shape="ellipse", semi_axes=(0.05, 0.03)),
            StartSpec(s0=0.75 * EllipseShape(0.05, 0.03).perimeter, u0=90.0),
        ),
    ],
    ids=["square-edge-midpoint", "ellipse-minor-axis"],
)
def test_push_along_a_normal_through_the_centroid_stays_a_translation(obj, start, formulation):
    sc = dataclasses.replace(bundled("hexagon"), object=obj, start=start)
    tr = pushpose.simulate(sc, "analytic", formulation=formulation)
    # exact for the square; the ellipse's start pose and friction quadrature are symmetric
    # only to rounding, which leaves ~1e-9 deg (measured 1.3e-9)
    assert np.abs(tr.theta - tr.theta[0]).max() < 1e-8
    assert np.abs(tr.u - start.u0).max() < 1e-8
    # the object moves with the finger, which accelerates at a_f from rest (to rounding:
    # measured 2e-12 m for the ellipse)
    np.testing.assert_allclose(tr.pose[:, :2] - tr.pose[0, :2], tr.finger, atol=1e-11)
    # normal force m (a_f + mu g) for a pure translation
    assert tr.normal_force[-1] == pytest.approx(sc.object.mass * (0.2 + sc.plane.mu * sc.plane.g), rel=1e-9)


def _energy_balance(sc):
    model = build_model(with_plane_mu(sc, 0.0))
    grid = np.linspace(0.0, sc.duration, 4001)
    sol = solve_push(model, rtol=1e-12, atol=1e-14, t_grid=grid)
    assert len(sol.ev_t) == 0, "pick a push without contact changes for the energy check"
    Y = sol.Y
    ke = 0.5 * (Y[:, 3] ** 2 + Y[:, 4] ** 2 + model.shape.gyration_sq * Y[:, 5] ** 2)
    power = sol.lams * (model.finger.normal(Y[:, 6]) * model.motion.velocity(sol.t)).sum(axis=1)
    work = simpson(power, x=sol.t)
    return ke[-1], work


@pytest.mark.parametrize("name", ["hexagon", "ellipse-ellipse", "line-ellipse", "disc-ellipse"])
def test_frictionless_plane_kinetic_energy_equals_finger_work(name):
    ke, work = _energy_balance(bundled(name))
    assert ke > 0
    assert abs(ke - work) / ke < 1e-6  # measured ~1e-12 (Simpson on 4001 points)


def test_frictionless_plane_energy_triangle():
    sc = dataclasses.replace(bundled("frictionless-triangle"), sweep=None)
    ke, work = _energy_balance(sc)
    assert abs(ke - work) / ke < 1e-6


@pytest.mark.parametrize("name", PAIRS)
def test_default_accuracy_is_better_than_1e_4_degrees(name):
    """Tightening the tolerances by 10^4 moves u by far less than 1e-4 deg: the default is
    converged to that level (measured: ~1e-7 deg)."""
    sc = bundled(name)
    if sc.sweep is not None:
        sc = sc.replace_value("start.s0", 0.08)
    default = pushpose.simulate(sc, "analytic")
    tight = pushpose.simulate(sc, "analytic", rtol=1e-12, atol=1e-14)
    assert len(default) == len(tight)
    assert np.nanmax(np.abs(default.u - tight.u)) < 1e-4 * (
        1 if sc.finger.shape != "line" else math.radians(1) * 0.01
    )
    assert np.abs(default.theta - tight.theta).max() < 1e-4


@pytest.mark.parametrize("name", PAIRS)
@pytest.mark.parametrize("s_shift", [0.0, 0.013, 0.051])
def test_initial_accelerations_solve_the_papers_fixed_point(name, s_shift):
    """The Gauss-principle solution satisfies (17) and (16): the paper's fixed point with the
    friction directions of the acceleration field, and it is the minimum of Psi."""
    sc = bundled(name)
    shape = pushpose.geometry.make_object(sc.object)
    s0 = (sc.start.s0 + s_shift) % shape.perimeter
    model = build_model(sc, s0=s0)
    ax, ay, wdot, lam, iters = initial_accelerations(model.y0, model.mode0, model.k0, model.arrays)
    assert iters >= 0 and lam > 0
    (fkind, fp, okind, verts, S, _fr, eta2, mug_a, *_r) = model.arrays
    _, _, a1x, a1y, _, _, _, _ = finger_curve(fkind, fp, model.y0[6])
    bx, by, b1x, b1y, _, _ = object_curve(okind, verts, S, model.mode0, model.k0, model.y0[7])
    R = rot(model.y0[2])
    r = R @ [bx, by]
    tangent = R @ [b1x, b1y] / math.hypot(b1x, b1y)
    a1 = np.array([a1x, a1y])
    af = model.motion.acc[0]
    a0 = np.array([ax, ay])
    cross = lambda p, q: p[0] * q[1] - p[1] * q[0]  # noqa: E731
    # (17): wdot0 (alpha'.R beta) = alpha' x (a_f - a0)
    assert wdot * (a1 @ r) == pytest.approx(cross(a1, af - a0), abs=1e-12 * np.abs(af).max())
    # (16) with the friction of the acceleration field: a0 (beta'.beta) = eta^2 wdot J t - mu g Gamma0 / A
    fint, tint, _ = friction_integrals(model.shape, R.T @ a0, wdot)
    force = -mug_a * (R @ fint)
    torque = -mug_a * tint
    beta_dot = r @ tangent
    rhs = (
        eta2 * wdot * np.array([-tangent[1], tangent[0]])
        + beta_dot * force
        - torque * np.array([-tangent[1], tangent[0]])
    )
    np.testing.assert_allclose(a0 * beta_dot, rhs, atol=1e-10 * (np.abs(af).max() + mug_a * shape.area))
    # it is the minimum of Psi on the constraint plane
    z = np.array([ax, ay, wdot])
    c = np.array([-a1y, a1x, a1 @ r])
    psi0 = _gauss_objective(z, model.arrays, model.y0[2], mug_a)[0]
    rng = np.random.default_rng(0)
    for _ in range(20):
        d = rng.normal(size=3)
        d -= (d @ c) / (c @ c) * c
        d *= 1e-3 * np.linalg.norm(z) / np.linalg.norm(d)
        assert _gauss_objective(z + d, model.arrays, model.y0[2], mug_a)[0] > psi0


def test_degenerate_start_has_no_initial_rotation():
    """Through the centroid the paper's 2.3 gives wdot0 = 0 and a0 = a_f - (a_f.t / alpha'.t) alpha'."""
    sc = dataclasses.replace(
        bundled("figure5-triangle"),
        sweep=None,
        start=StartSpec(s0=0.12 - 0.12 + 0.05333333333333333, u0=90.0),
    )
    model = build_model(sc)
    ax, ay, wdot, _lam, _ = initial_accelerations(model.y0, model.mode0, model.k0, model.arrays)
    assert abs(wdot) < 1e-12
    np.testing.assert_allclose([ax, ay], model.motion.acc[0], atol=1e-14)


def test_contact_is_lost_when_the_finger_decelerates_and_the_object_slides_to_rest():
    """A square pushed through its centroid, then the finger brakes harder than friction: the
    object separates and slides at the closed-form deceleration mu g until it stops."""
    sc = dataclasses.replace(
        bundled("hexagon"),
        object=_square(),
        start=StartSpec(s0=0.04, u0=90.0),
        motion=(MotionSegment(0.5, (0.0, 0.4)), MotionSegment(0.5, (0.0, -4.0))),
        output_dt=0.005,
    )
    tr = pushpose.simulate(sc, "analytic")
    kinds = [e.kind for e in tr.events]
    assert kinds[0] == "contact_lost"
    t_lost = tr.events[0].t
    assert t_lost == pytest.approx(0.5, abs=1e-9)  # the finger brakes harder than mu g at once
    after = tr.t > t_lost
    assert np.all(tr.contact[after] == "none") and np.all(np.isnan(tr.u[after]))
    v_lost = 0.4 * 0.5
    mug = sc.plane.mu * sc.plane.g
    t_stop = t_lost + v_lost / mug
    moving = after & (tr.t < t_stop)
    y_expected = (
        tr.pose[0, 1] + 0.5 * 0.4 * 0.5**2 + v_lost * (tr.t - t_lost) - 0.5 * mug * (tr.t - t_lost) ** 2
    )
    np.testing.assert_allclose(tr.pose[moving, 1], y_expected[moving], atol=1e-9)
    assert "at_rest" in kinds
    rest = tr.events[kinds.index("at_rest")].t
    assert rest == pytest.approx(t_stop, abs=1e-6)


def test_polygon_contact_slides_onto_a_vertex_with_continuous_motion():
    sc = bundled("figure5-triangle").replace_value("start.s0", 0.1148)
    tr = pushpose.simulate(sc, "analytic")
    kinds = [e.kind for e in tr.events]
    assert kinds[0] == "edge_to_vertex"
    t_ev = tr.events[0].t
    assert tr.events[0].detail == "edge 0 -> vertex 1"
    before, after = tr.t < t_ev, (tr.t > t_ev) & (tr.contact != "none")
    assert np.all(tr.contact[before] == "edge") and np.all(tr.contact[after] == "vertex")
    np.testing.assert_allclose(tr.s[after], 0.12, atol=1e-12)
    # u and theta are continuous across the switch: quadratic fits from either side, on a
    # fine grid around the event, meet there. u's rate jumps (on the edge u turns with the
    # object, on the vertex the vertex also slides over the disc); theta's rate does not.
    model = build_model(sc)
    grid = np.concatenate([[0.0], t_ev + np.linspace(-5e-4, 5e-4, 101)])
    sol = solve_push(model, rtol=1e-12, atol=1e-14, t_grid=grid)
    t, u, th = sol.t[1:] - t_ev, sol.Y[1:, 6], sol.Y[1:, 2]
    left, right = t < -1e-9, t > 1e-9
    for col, smooth_rate in ((u, False), (th, True)):
        pl = np.polyfit(t[left], col[left], 3)
        pr = np.polyfit(t[right], col[right], 3)
        assert abs(pl[3] - pr[3]) < 1e-9
        if smooth_rate:
            assert abs(pl[2] - pr[2]) < 1e-6 * max(1.0, abs(pl[2]))
    rate_jump = np.polyfit(t[right], u[right], 3)[2] - np.polyfit(t[left], u[left], 3)[2]
    assert abs(rate_jump) > 1e-3


def test_the_integrators_tableau_is_scipys_dormand_prince():
    from scipy.integrate._ivp.rk import RK45

    from pushpose.analytic import integrator

    for name in "ABCEP":
        np.testing.assert_array_equal(getattr(integrator, f"_{name}"), getattr(RK45, name))
