"""Support-friction integrals against closed forms and brute-force area quadrature.

The brute-force oracle integrates the velocity-direction field itself over the area,
with exact boundaries: polygons as fans of triangles (apex at the rotation centre when it
is inside, so the direction field is smooth in collapsed Gauss coordinates), ellipses in
polar coordinates about the rotation centre (inside) or the centre (outside). It shares
nothing with the boundary-integral closed forms under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pushpose.analytic.friction import FAR_FIELD, friction_data, friction_integrals
from pushpose.geometry import EllipseShape, PolygonShape

TRI = PolygonShape.from_listed(np.array([[0.0, 0.0], [0.12, 0.0], [0.04, 0.09]]))
HEX = PolygonShape.from_listed(
    np.array([[math.cos(k * math.pi / 3), math.sin(k * math.pi / 3)] for k in range(6)]) * 0.05
)
ELL = EllipseShape(0.06, 0.035)


def _field(p, vb, w):
    v = np.stack([vb[0] - w * p[..., 1], vb[1] + w * p[..., 0]], axis=-1)
    sp = np.linalg.norm(v, axis=-1)
    vhat = v / sp[..., None]
    return vhat, p[..., 0] * vhat[..., 1] - p[..., 1] * vhat[..., 0], sp


def _gauss01(n):
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1), 0.5 * w


def brute_polygon(shape: PolygonShape, vb, w, n=160):
    v = shape.vertices
    c = np.array([-vb[1] / w, vb[0] / w]) if w != 0 else np.array([np.inf, np.inf])
    inside = np.all(((c - v) * shape.normals).sum(1) < 0)
    apex = c if inside else np.zeros(2)
    x, wx = _gauss01(n)
    xi, eta = np.meshgrid(x, x, indexing="ij")
    wxy = np.outer(wx, wx)
    total = np.zeros(4)
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        da, db = a - apex, b - apex
        det = da[0] * db[1] - da[1] * db[0]
        p = apex + (xi * (1 - eta))[..., None] * da + (xi * eta)[..., None] * db
        wt = wxy * xi * det
        vh, tq, sp = _field(p, vb, w)
        total += [(wt * vh[..., 0]).sum(), (wt * vh[..., 1]).sum(), (wt * tq).sum(), (wt * sp).sum()]
    return total


def brute_ellipse(shape: EllipseShape, vb, w, n_r=64, n_phi=4096):
    a, b = shape.a, shape.b
    c = np.array([-vb[1] / w, vb[0] / w])
    x, wx = _gauss01(n_r)
    phi = (np.arange(n_phi) + 0.5) * 2 * math.pi / n_phi
    if (c[0] / a) ** 2 + (c[1] / b) ** 2 < 1:
        e = np.stack([np.cos(phi), np.sin(phi)], axis=1)
        # ray c + rho e meets the ellipse where A rho^2 + 2 B rho + C = 0
        A = (e[:, 0] / a) ** 2 + (e[:, 1] / b) ** 2
        B = c[0] * e[:, 0] / a**2 + c[1] * e[:, 1] / b**2
        C = (c[0] / a) ** 2 + (c[1] / b) ** 2 - 1
        rho_max = (-B + np.sqrt(B * B - A * C)) / A
        rho = x[:, None] * rho_max[None, :]
        p = c + rho[..., None] * e[None, :, :]
        wt = (wx[:, None] * rho_max[None, :]) * rho * (2 * math.pi / n_phi)
    else:
        r = x[:, None] * np.ones(n_phi)[None, :]
        p = np.stack([a * r * np.cos(phi), b * r * np.sin(phi)], axis=-1)
        wt = wx[:, None] * r * a * b * (2 * math.pi / n_phi)
    vh, tq, sp = _field(p, vb, w)
    return np.array([(wt * vh[..., 0]).sum(), (wt * vh[..., 1]).sum(), (wt * tq).sum(), (wt * sp).sum()])


def _ours(shape, vb, w):
    f, t, ph = friction_integrals(shape, np.asarray(vb, float), w)
    return np.array([f[0], f[1], t, ph])


def _rel(ours, ref, shape):
    # force components scale with A, torque and Phi with A * size (times speed for Phi)
    size = shape.radius()
    scale = np.array([shape.area, shape.area, shape.area * size, 0.0])
    scale[3] = abs(ref[3])
    return np.abs(ours - ref) / scale


def test_disc_spinning_about_its_centre():
    r = 0.05
    disc = EllipseShape(r, r)
    _, t, _ = friction_integrals(disc, np.zeros(2), 1.0)
    assert t / disc.area == pytest.approx(2 * r / 3, rel=1e-12)


def test_square_spinning_about_its_centre():
    a = 0.08
    sq = PolygonShape.from_listed(np.array([[0, 0], [a, 0], [a, a], [0, a]]))
    for w in (1.0, -2.5):
        f, t, _ = friction_integrals(sq, np.zeros(2), w)
        assert t / sq.area == pytest.approx(
            math.copysign(a * (math.sqrt(2) + math.asinh(1)) / 6, w), rel=1e-12
        )
        np.testing.assert_allclose(f, 0.0, atol=1e-15)


@pytest.mark.parametrize("shape", [TRI, HEX, ELL], ids=["triangle", "hexagon", "ellipse"])
@pytest.mark.parametrize("w", [0.0, 1e-12, -1e-9])
def test_translation_limit(shape, w):
    vb = np.array([0.03, -0.04])
    f, t, ph = friction_integrals(shape, vb, w)
    np.testing.assert_allclose(f, shape.area * vb / np.linalg.norm(vb), rtol=1e-9)
    assert abs(t) <= 1e-9 * shape.area * shape.radius()
    assert ph == pytest.approx(shape.area * np.linalg.norm(vb), rel=1e-9)


def _cases(shape, rng, n=12):
    """Velocity fields with rotation centres inside, near the boundary, outside and far."""
    out = []
    radius = shape.radius()
    for dist in (0.2, 0.9, 1.0, 1.05, 3.0, 25.0, 40.0, 500.0):
        for _ in range(max(1, n // 8)):
            ang = rng.uniform(0, 2 * math.pi)
            c = dist * radius * np.array([math.cos(ang), math.sin(ang)]) * rng.uniform(0.9, 1.1)
            w = rng.choice([-1.0, 1.0]) * rng.uniform(0.3, 3.0)
            vb = np.array([c[1] * w, -c[0] * w])  # c = J vb / w
            out.append((vb, w))
    return out


@pytest.mark.parametrize("shape", [TRI, HEX], ids=["triangle", "hexagon"])
def test_polygon_against_brute_force_area_quadrature(shape):
    rng = np.random.default_rng(7)
    worst = 0.0
    for vb, w in _cases(shape, rng):
        err = _rel(_ours(shape, vb, w), brute_polygon(shape, vb, w), shape).max()
        worst = max(worst, err)
    # measured worst ~1e-12 (brute force converged); the requirement is 1e-4
    assert worst < 1e-9


def test_ellipse_against_brute_force_area_quadrature():
    rng = np.random.default_rng(11)
    worst = 0.0
    for vb, w in _cases(ELL, rng):
        err = _rel(_ours(ELL, vb, w), brute_ellipse(ELL, vb, w), ELL).max()
        worst = max(worst, err)
    assert worst < 1e-7


@pytest.mark.parametrize("offset", [0.0, 1e-6, 1e-3, -1e-6, -1e-3])
def test_ellipse_rotation_centre_at_the_boundary(offset):
    """The boundary integrand has a kink where c touches the ellipse; the graded panels keep
    the rule accurate right there. With c on or outside the boundary the brute-force rule
    (polar about the centre) converges only as O(h^2), measured 5.4e-9 at this resolution
    and falling 4x per doubling; with c inside it agrees to 1e-15."""
    t = 0.7
    n = np.array([ELL.b * math.cos(t), ELL.a * math.sin(t)])
    n /= np.linalg.norm(n)
    c = np.array([ELL.a * math.cos(t), ELL.b * math.sin(t)]) + offset * ELL.radius() * n
    w = 1.3
    vb = np.array([c[1] * w, -c[0] * w])
    fine = {"n_r": 256, "n_phi": 16384} if offset >= 0 else {}
    err = _rel(_ours(ELL, vb, w), brute_ellipse(ELL, vb, w, **fine), ELL).max()
    assert err < 1e-8


@pytest.mark.parametrize("shape", [TRI, HEX, ELL], ids=["triangle", "hexagon", "ellipse"])
def test_continuous_across_the_far_field_switch(shape):
    d = friction_data(shape)
    w = 0.8
    for ang in (0.1, 2.0, 4.0):
        e = np.array([math.cos(ang), math.sin(ang)])
        vals = []
        for f in (1 - 1e-12, 1 + 1e-12):
            c = FAR_FIELD * d.radius * f * e
            vals.append(_ours(d, np.array([c[1] * w, -c[0] * w]), w))
        np.testing.assert_allclose(vals[0][:3], vals[1][:3], rtol=1e-9, atol=1e-9 * shape.area * d.radius)


@pytest.mark.parametrize("shape", [TRI, ELL], ids=["triangle", "ellipse"])
def test_force_and_torque_are_the_gradient_of_the_dissipation(shape):
    """Phi = int |v_p| dA has gradient (Fint, Tint) in (vb, omega): the identity Gauss's
    principle relies on."""
    rng = np.random.default_rng(3)
    for vb, w in _cases(shape, rng, n=8):
        f, t, _ = friction_integrals(shape, vb, w)
        h = 1e-7 * (np.linalg.norm(vb) + abs(w) * shape.radius())
        grad = []
        for dv in (np.array([h, 0, 0]), np.array([0, h, 0]), np.array([0, 0, h / shape.radius()])):
            up = friction_integrals(shape, vb + dv[:2], w + dv[2])[2]
            dn = friction_integrals(shape, vb - dv[:2], w - dv[2])[2]
            grad.append((up - dn) / (2 * np.linalg.norm(dv)))
        np.testing.assert_allclose(grad[:2], f, atol=2e-6 * shape.area)
        assert grad[2] == pytest.approx(t, abs=2e-6 * shape.area * shape.radius())
