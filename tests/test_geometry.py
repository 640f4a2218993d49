"""Shapes, boundary parameters and the initial pose, against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from pushpose.analytic.kernels import finger_curve, object_curve
from pushpose.analytic.model import build_model, finger_params
from pushpose.geometry import (
    DiscFinger,
    EllipseFinger,
    EllipseShape,
    LineFinger,
    PolygonShape,
    rot,
)

TRI = np.array([[0.0, 0.0], [0.12, 0.0], [0.04, 0.09]])


def test_square_area_centroid_gyration():
    a = 0.1
    sq = PolygonShape.from_listed(np.array([[1, 1], [1 + a, 1], [1 + a, 1 + a], [1, 1 + a]]))
    assert sq.area == pytest.approx(a * a, rel=1e-14)
    np.testing.assert_allclose(sq.offset, [1 + a / 2, 1 + a / 2], rtol=1e-14)
    assert sq.gyration_sq == pytest.approx(a * a / 6, rel=1e-13)  # I/m of a square
    assert sq.perimeter == pytest.approx(4 * a, rel=1e-14)


def test_triangle_centroid_and_clockwise_listing_keeps_first_vertex():
    ccw = PolygonShape.from_listed(TRI)
    cw = PolygonShape.from_listed(TRI[::-1].copy())
    np.testing.assert_allclose(ccw.offset, TRI.mean(axis=0), atol=1e-15)
    # s starts at the first listed vertex whatever the orientation
    np.testing.assert_allclose(cw.vertices[0] + cw.offset, TRI[2], atol=1e-15)
    np.testing.assert_allclose(ccw.vertices[0] + ccw.offset, TRI[0], atol=1e-15)
    assert cw.area == pytest.approx(ccw.area, rel=1e-14)
    # gyration of a triangle: (a^2 + b^2 + c^2) / 36 with side lengths a, b, c
    sides = np.linalg.norm(np.roll(TRI, -1, axis=0) - TRI, axis=1)
    assert ccw.gyration_sq == pytest.approx((sides**2).sum() / 36, rel=1e-13)


def test_polygon_boundary_parameter_and_normals():
    p = PolygonShape.from_listed(TRI)
    s = np.linspace(0, p.perimeter, 997, endpoint=False)
    pts = p.point(s)
    np.testing.assert_allclose(p.s_of_point(pts), s, atol=1e-14)
    n = p.normal(s)
    # outward: normal points away from the centroid
    assert np.all((pts * n).sum(axis=1) > 0)


@pytest.mark.parametrize("a,b", [(0.06, 0.035), (0.02, 0.05), (0.04, 0.04)])
def test_ellipse_arc_length(a, b):
    e = EllipseShape(a, b)
    exact, _ = integrate.quad(
        lambda t: math.hypot(a * math.sin(t), b * math.cos(t)),
        0,
        2 * math.pi,
        epsabs=1e-14,
        epsrel=1e-13,
        limit=200,
    )
    assert e.perimeter == pytest.approx(exact, rel=1e-12)
    for t in (0.3, 1.9, 4.0):
        st, _ = integrate.quad(lambda x: math.hypot(a * math.sin(x), b * math.cos(x)), 0, t, epsabs=1e-16)
        assert float(e.arc_length(t)) == pytest.approx(st, rel=1e-12)
        assert float(e.param_of_s(st)) == pytest.approx(t, abs=1e-13)
    s = np.linspace(0, e.perimeter, 101, endpoint=False)
    np.testing.assert_allclose(e.s_of_point(e.point(s)), s, atol=1e-12)
    # curvature at (a, 0) is a / b^2
    assert float(e.curvature(0.0)) == pytest.approx(a / b**2, rel=1e-12)
    assert e.area == pytest.approx(math.pi * a * b)
    assert e.gyration_sq == pytest.approx((a * a + b * b) / 4)


@pytest.mark.parametrize(
    "finger",
    [
        DiscFinger(angle=0.3, radius=0.012),
        EllipseFinger(angle=-0.7, a=0.02, b=0.01),
        LineFinger(angle=0.4, length=0.1),
    ],
    ids=["disc", "ellipse", "line"],
)
def test_compiled_finger_curve_matches_geometry_and_derivatives(finger):
    fkind = {"disc": 0, "ellipse": 1, "line": 2}[finger.kind]
    fp = finger_params(finger)
    h = 1e-6
    for u in (-0.4, 0.2, 1.3):
        ax, ay, a1x, a1y, a2x, a2y, nx, ny = finger_curve(fkind, fp, u)
        np.testing.assert_allclose([ax, ay], finger.point(u), atol=1e-15)
        np.testing.assert_allclose([nx, ny], finger.normal(u), atol=1e-15)
        plus = np.array(finger_curve(fkind, fp, u + h))
        minus = np.array(finger_curve(fkind, fp, u - h))
        np.testing.assert_allclose([a1x, a1y], (plus[:2] - minus[:2]) / (2 * h), atol=1e-9)
        np.testing.assert_allclose([a2x, a2y], (plus[2:4] - minus[2:4]) / (2 * h), atol=1e-8)
        assert abs(a1x * nx + a1y * ny) < 1e-15  # the normal is normal
        assert finger.u_of_point(finger.point(u)) == pytest.approx(u, abs=1e-12)


def test_compiled_object_curve_matches_geometry():
    p = PolygonShape.from_listed(TRI)
    verts = np.ascontiguousarray(p.vertices)
    for s in (0.01, 0.15, 0.3):
        k = p.edge_of(s)
        bx, by, b1x, b1y, _, _ = object_curve(0, verts, p.S, 0, k, s)
        np.testing.assert_allclose([bx, by], p.point(s), atol=1e-15)
        np.testing.assert_allclose([b1y, -b1x], p.normal(s), atol=1e-15)
    e = EllipseShape(0.05, 0.03)
    ab = np.array([[0.05, 0.03]])
    for t in (0.2, 2.5):
        bx, by, *_ = object_curve(1, ab, np.zeros(2), 2, 0, t)
        np.testing.assert_allclose([bx, by], e.point(e.arc_length(t)), atol=1e-14)


@pytest.mark.parametrize(
    "name", ["figure5-triangle", "hexagon", "ellipse-ellipse", "line-ellipse", "disc-ellipse"]
)
def test_initial_pose_touches_with_opposite_normals(name):
    from conftest import bundled

    sc = bundled(name)
    m = build_model(sc)
    x, y, th = m.y0[:3]
    u0 = m.y0[6]
    contact_f = m.finger.point(u0)
    contact_b = np.array([x, y]) + rot(th) @ m.shape.point(sc.start.s0)
    np.testing.assert_allclose(contact_f, contact_b, atol=1e-15)
    n_obj = rot(th) @ m.shape.normal(sc.start.s0)
    np.testing.assert_allclose(n_obj, -m.finger.normal(u0), atol=1e-14)
    # no overlap: every finger boundary point lies outside the object (body frame)
    uu = (
        np.linspace(-m.finger.length / 2, m.finger.length / 2, 2001)
        if m.finger.kind == "line"
        else np.linspace(0, 2 * np.pi, 2001)
    )
    body = (m.finger.point(uu) - [x, y]) @ rot(th)
    if m.shape.kind == "ellipse":
        level = (body[:, 0] / m.shape.a) ** 2 + (body[:, 1] / m.shape.b) ** 2
        assert level.min() > 1 - 1e-9
    else:
        depth = ((body[:, None, :] - m.shape.vertices[None]) * m.shape.normals[None]).sum(-1).max(axis=1)
        assert depth.min() > -1e-12
