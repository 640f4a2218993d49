"""Coulomb friction at the finger contact: limits, conservation laws, transitions, and a
sticking push against an independent rolling formulation."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
from conftest import bundled
from scipy.integrate import cumulative_simpson, solve_ivp
from scipy.optimize import minimize_scalar

import pushpose
from pushpose.analytic.friction import friction_integrals
from pushpose.analytic.model import build_model
from pushpose.analytic.solve import solve_push
from pushpose.geometry import rot
from pushpose.scenario import ContactSpec, MotionSegment, PlaneSpec

TIGHT = {"rtol": 1e-12, "atol": 1e-14}


def _triangle(s0: float, mu_c: float, *, mu: float = 0.3, duration: float = 1.0):
    sc = dataclasses.replace(bundled("figure5-triangle"), sweep=None).replace_value("start.s0", s0)
    return dataclasses.replace(
        sc,
        contact=ContactSpec(mu=mu_c),
        plane=PlaneSpec(mu=mu),
        motion=(MotionSegment(duration, (0.0, 0.2)),),
    )


@pytest.mark.parametrize("s0", [0.05, 0.08, 0.2, 0.3])
def test_vanishing_finger_friction_reproduces_the_frictionless_model(s0):
    free = pushpose.simulate(_triangle(s0, 0.0), "analytic", **TIGHT)
    tiny = pushpose.simulate(_triangle(s0, 1e-12), "analytic", **TIGHT)
    assert set(tiny.extra["finger_contact"]) <= {"slide"}
    assert np.abs(tiny.u - free.u).max() < 1e-9
    assert np.abs(tiny.theta - free.theta).max() < 1e-9


def _dense(sc, n=4001):
    """A fine grid with points 1e-9 s either side of every event, so that quadratures of
    the contact force, which jumps where sliding turns into sticking, stay accurate."""
    model = build_model(sc)
    grid = np.linspace(0.0, sc.duration, n)
    first = solve_push(model, t_grid=grid, **TIGHT)
    extra = np.concatenate([first.ev_t - 1e-9, first.ev_t + 1e-9]) if len(first.ev_t) else np.array([])
    grid = np.unique(np.concatenate([grid, extra[(extra > 0) & (extra < sc.duration)]]))
    return model, solve_push(model, t_grid=grid, **TIGHT)


def _cumint(f, t, breaks):
    """Cumulative integral of samples f (n, ...) on t, by Simpson's rule on each piece
    between the event times ``breaks`` (where f may jump) and the trapezoid rule across the
    2e-9 s gaps that straddle them."""
    cut = [0] + [int(np.searchsorted(t, b)) for b in breaks] + [len(t)]
    out = np.zeros_like(f, dtype=float)
    total = np.zeros(f.shape[1:])
    for a, b in itertools.pairwise(cut):
        if b - a < 2:
            continue
        if a > 0:  # across the gap before this piece
            total = total + 0.5 * (f[a - 1] + f[a]) * (t[a] - t[a - 1])
        piece = cumulative_simpson(f[a:b], x=t[a:b], axis=0, initial=0.0)
        out[a:b] = total + piece
        total = out[b - 1]
    return out


def _contact_quantities(model, sol):
    """Finger force per unit mass (n, 2), contact point (n, 2), slip velocity (n,)."""
    Y = sol.Y
    nf = model.finger.normal(Y[:, 6])
    alpha = model.finger.point(Y[:, 6])
    h = 1e-7
    tangent = (model.finger.point(Y[:, 6] + h) - model.finger.point(Y[:, 6] - h)) / (2 * h)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    force = sol.lams[:, None] * nf + sol.phis[:, None] * tangent
    cf = model.motion.position(sol.t)
    vf = model.motion.velocity(sol.t)
    point = cf + alpha
    r = point - Y[:, :2]
    v_point = Y[:, 3:5] + Y[:, 5:6] * np.stack([-r[:, 1], r[:, 0]], axis=1)
    slip = ((v_point - vf) * tangent).sum(axis=1)
    return force, point, slip, vf


@pytest.mark.parametrize("s0,mu_c", [(0.04, 0.2), (0.2, 0.213), (0.05, 0.213), (0.17, 0.2)])
def test_energy_balance_with_dissipation_at_the_finger(s0, mu_c):
    """Frictionless plane: kinetic energy = finger work - friction dissipation at the finger."""
    model, sol = _dense(_triangle(s0, mu_c, mu=0.0))
    assert not np.any(sol.modes == 3)
    force, _point, slip, vf = _contact_quantities(model, sol)
    Y = sol.Y
    ke = 0.5 * (Y[:, 3] ** 2 + Y[:, 4] ** 2 + model.shape.gyration_sq * Y[:, 5] ** 2)
    work = _cumint((force * vf).sum(axis=1), sol.t, sol.ev_t)
    dissipated = _cumint(mu_c * sol.lams * np.abs(slip), sol.t, sol.ev_t)
    assert dissipated[-1] > 1e-3 * ke[-1] or mu_c * np.abs(slip).max() < 1e-9
    np.testing.assert_allclose(ke[-1], work[-1] - dissipated[-1], rtol=1e-6)


def test_momentum_balance_through_stick_slip_transitions():
    """Frictionless plane: the object's momentum and angular momentum about the origin change
    exactly by the finger's impulse and its moment, through every transition."""
    model, sol = _dense(_triangle(0.07, 0.2, mu=0.0))
    assert not np.any(sol.modes == 3)
    kinds = [int(k) for k in sol.ev_kind]
    assert 7 in kinds and 6 in kinds  # slide -> stick and stick -> slide both happen
    force, point, _slip, _vf = _contact_quantities(model, sol)
    Y = sol.Y
    impulse = _cumint(force, sol.t, sol.ev_t)
    np.testing.assert_allclose(Y[:, 3:5], impulse, atol=1e-7 * np.abs(impulse).max())
    moment = point[:, 0] * force[:, 1] - point[:, 1] * force[:, 0]
    ang = Y[:, 0] * Y[:, 4] - Y[:, 1] * Y[:, 3] + model.shape.gyration_sq * Y[:, 5]
    ang_impulse = _cumint(moment, sol.t, sol.ev_t)
    np.testing.assert_allclose(ang, ang_impulse, atol=1e-7 * np.abs(ang_impulse).max())


def test_transitions_are_events_and_the_cone_holds():
    tr = pushpose.simulate(_triangle(0.08, 0.5), "analytic")
    kinds = [e.kind for e in tr.events]
    assert "slide_to_stick" in kinds and "stick_to_slide" in kinds
    fc = tr.extra["finger_contact"]
    assert fc[0] == "slide" and "stick" in set(fc)
    # |tangential force| <= mu_c * normal force everywhere, = while sliding
    tf, nf = tr.extra["tangential_force"], tr.normal_force
    assert np.all(np.abs(tf) <= 0.5 * nf * (1 + 1e-9) + 1e-12)
    sliding = fc == "slide"
    np.testing.assert_allclose(np.abs(tf[sliding]), 0.5 * nf[sliding], rtol=1e-12)


def test_start_from_rest_picks_the_one_consistent_mode():
    # small friction cannot hold the contact: it starts sliding; large friction sticks
    slide = pushpose.simulate(_triangle(0.2, 0.05), "analytic")
    stick = pushpose.simulate(_triangle(0.2, 1.0), "analytic")
    assert slide.extra["finger_contact"][0] == "slide"
    assert stick.extra["finger_contact"][0] == "stick"
    assert abs(stick.extra["tangential_force"][0]) <= 1.0 * stick.normal_force[0]


# --- an independent formulation of a sticking push: the rolling constraint imposed directly


def _rolling_oracle(sc, times):
    """Disc finger rolling without slip on a polygon edge: one coordinate theta, with the
    edge parameter sigma = sigma0 - r (theta - theta0); x = c_f(t) - R(theta) w, w = e0 +
    sigma t + r n (body frame). d'Alembert: (|A|^2 + eta^2) theta'' = A.(F - c_f'' - A'
    theta'^2) + tau with A = dx/dtheta. Start from rest by Gauss's principle in theta''."""
    model = build_model(sc)
    shape, r = model.shape, sc.finger.radius
    k = model.k0
    e0, t_e, n_e = shape.vertices[k], shape.tangents[k], shape.normals[k]
    theta0 = model.y0[2]
    sigma0 = sc.start.s0 - shape.S[k]
    eta2 = shape.gyration_sq
    mug_a = sc.plane.mu * sc.plane.g / shape.area
    J = np.array([[0.0, -1.0], [1.0, 0.0]])

    def geometry(th):
        w = e0 + (sigma0 - r * (th - theta0)) * t_e + r * n_e
        R = rot(th)
        A = -J @ R @ w + r * R @ t_e
        dA = R @ w + 2 * r * J @ R @ t_e
        return R, w, A, dA

    def friction(th, v, om):
        if v @ v + om * om == 0.0:
            return np.zeros(2), 0.0
        R = rot(th)
        fint, tint, _ = friction_integrals(shape, R.T @ v, om)
        return -mug_a * (R @ fint), -mug_a * tint

    af = model.motion.acceleration(0.0)

    def psi(thdd):  # Gauss at rest
        R, _w, A, _ = geometry(theta0)
        a = A * thdd + af
        _, _, phi = friction_integrals(shape, R.T @ a, thdd)
        return 0.5 * (a @ a + eta2 * thdd * thdd) + mug_a * phi

    thdd0 = minimize_scalar(psi, bounds=(-100, 100), method="bounded", options={"xatol": 1e-12}).x

    def rhs(t, y):
        th, om = y
        _R, _w, A, dA = geometry(th)
        v = A * om + model.motion.velocity(t)
        F, tau = friction(th, v, om)
        acc = (A @ (F - model.motion.acceleration(t) - dA * om * om) + tau) / (A @ A + eta2)
        return [om, acc]

    d = 1e-7
    sol = solve_ivp(
        rhs,
        (d, times[-1]),
        [theta0 + 0.5 * thdd0 * d * d, thdd0 * d],
        method="DOP853",
        rtol=1e-12,
        atol=1e-14,
        dense_output=True,
    )
    th = np.concatenate([[theta0], sol.sol(times[1:])[0]])
    u = model.y0[6] + (th - theta0)  # on an edge the disc's contact turns with the object
    return np.degrees(th), np.degrees(u)


@pytest.mark.parametrize("s0", [0.3, 0.05])
def test_a_sticking_push_matches_the_rolling_formulation(s0):
    sc = _triangle(s0, 1.5, duration=0.6)
    tr = pushpose.simulate(sc, "analytic", **TIGHT)
    assert set(tr.extra["finger_contact"]) == {"stick"} and not tr.events
    th, u = _rolling_oracle(sc, tr.t)
    assert np.abs(tr.theta - th).max() < 1e-6
    assert np.abs(tr.u - u).max() < 1e-6


def test_the_start_decision_matches_an_independent_check_of_every_mode():
    """Each candidate start from rest is checked here against Coulomb's law directly: the
    mode start_from_rest picks must be the only consistent one."""
    from pushpose.analytic.kernels import (
        FS_STICK,
        START_OK,
        _slide_start,
        _stick_start,
        initial_accelerations,
        start_from_rest,
    )

    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(30):
        s0, mu_c = float(rng.uniform(0.01, 0.33)), float(rng.uniform(0.02, 1.5))
        if np.min(np.abs(np.array([0.0, 0.12, 0.2404, 0.3389]) - s0)) < 2e-3:
            continue
        m = build_model(_triangle(s0, mu_c))
        args = (m.y0, m.mode0, m.k0, m.arrays)
        *_acc, lam, phi, fs, status = start_from_rest(*args)
        assert status == START_OK
        ax, ay, wd, lam0, _ = initial_accelerations(*args)
        st = _stick_start(*args)
        consistent = []
        if st[5] and st[3] > 0 and abs(st[4]) <= mu_c * st[3]:
            consistent.append(FS_STICK)
        for sgn in (1.0, -1.0):
            sl = _slide_start(*args, sgn, np.array([ax, ay, wd]), lam0)
            if sl[5] and sl[3] > 0 and sgn * sl[4] > 0:
                consistent.append(int(sgn))
        assert consistent == [fs]
        assert abs(phi) <= mu_c * lam * (1 + 1e-12)
        checked += 1
    assert checked >= 20


def test_sliding_that_would_pull_the_contact_in_is_flagged_painleve():
    """With a huge coefficient, sliding one way makes the friction moment outweigh the normal
    force in the contact constraint (the denominator of lambda changes sign): the kernel
    flags it, and the integrator stops with a Painleve-type BackendError instead of going on."""
    from pushpose.analytic.kernels import FORM_MULTIPLIER, FS_SLIDE_NEG, FS_SLIDE_POS, contact_dynamics

    m = build_model(_triangle(0.08, 50.0))
    y = m.y0.copy()
    y[3:6] = (0.01, 0.05, 0.5)
    out = np.zeros(8)
    flags = [
        contact_dynamics(0.1, y, m.mode0, m.k0, fs, m.arrays, FORM_MULTIPLIER, out)[3]
        for fs in (FS_SLIDE_POS, FS_SLIDE_NEG)
    ]
    assert sorted(flags) == [0.0, 1.0]
    ok = [
        contact_dynamics(
            0.1, y, m.mode0, m.k0, fs, build_model(_triangle(0.08, 0.2)).arrays, FORM_MULTIPLIER, out
        )[3]
        for fs in (FS_SLIDE_POS, FS_SLIDE_NEG)
    ]
    assert ok == [1.0, 1.0]
