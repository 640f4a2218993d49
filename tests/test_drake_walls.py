"""The Drake backend's wall boxes and the contact normals Drake reports for them.

Oracles: closed-form geometry (the tangent polygon's edges touch the ellipse where its
normal has the given angle; a convex polygon contains its boxes) and the exact contact
normal of a disc against a polygon's edge or vertex, which Drake's closed-form sphere-box
penetration must reproduce while FCL's portal refinement (the convex-mesh path) does not.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

from pushpose.engines.drake.walls import ellipse_boxes, ellipse_tangent_polygon, polygon_boxes, vertex_posts

TRIANGLE = np.array([[0.0, 0.0], [0.12, 0.0], [0.04, 0.09]]) - np.array([0.16, 0.09]) / 3


def _corners(centre, heading, size):
    c, s = math.cos(heading), math.sin(heading)
    ex, ey = np.array([c, s]) * size[0] / 2, np.array([-s, c]) * size[1] / 2
    return [centre[:2] + i * ex + j * ey for i in (-1, 1) for j in (-1, 1)]


def _inside(poly, p, tol=1e-12):
    nxt = np.roll(poly, -1, axis=0)
    e = nxt - poly
    return bool(np.all(e[:, 0] * (p[1] - poly[:, 1]) - e[:, 1] * (p[0] - poly[:, 0]) >= -tol))


def test_tangent_polygon_touches_the_ellipse_at_the_normal_angles():
    a, b, m = 0.05, 0.03, 64
    v = ellipse_tangent_polygon(a, b, m)
    for k in range(m):
        phi = 2 * math.pi * (k + 1) / m  # edge from vertex k to k + 1 lies on tangent k + 1
        n = np.array([math.cos(phi), math.sin(phi)])
        t = math.atan2(b * math.sin(phi), a * math.cos(phi))
        touch = np.array([a * math.cos(t), b * math.sin(t)])
        # both ends on the tangent line n . x = n . touch, the touch point between them
        np.testing.assert_allclose(v[[k, (k + 1) % m]] @ n, touch @ n, rtol=0, atol=1e-15)
        d = v[(k + 1) % m] - v[k]
        s = (touch - v[k]) @ d / (d @ d)
        assert 0.0 < s < 1.0
    assert len(ellipse_boxes(a, b, m, 0.005, 0.002)) == m


def test_polygon_boxes_stay_inside_the_outline_and_face_its_edges():
    boxes = polygon_boxes(TRIANGLE, 0.005, 2e-5)
    for k, (centre, heading, size) in enumerate(boxes):
        for p in _corners(centre, heading, size):  # no corner sticks out at an acute vertex
            assert _inside(TRIANGLE, p)
        a, b = TRIANGLE[k], TRIANGLE[(k + 1) % 3]
        e = (b - a) / np.linalg.norm(b - a)
        n_in = np.array([-e[1], e[0]])
        assert (centre[:2] - a) @ n_in == pytest.approx(1e-5, abs=1e-15)  # outer face on the edge
    # every vertex of this triangle is acute: one post each, tangent to both edges
    posts = vertex_posts(TRIANGLE, 1e-6)
    assert len(posts) == 3
    for k, c in enumerate(posts):
        for a, b in ((TRIANGLE[k - 1], TRIANGLE[k]), (TRIANGLE[k], TRIANGLE[(k + 1) % 3])):
            e = (b - a) / np.linalg.norm(b - a)
            assert (c - a) @ np.array([-e[1], e[0]]) == pytest.approx(1e-6, rel=1e-9)


def _normal_errors(kind: str) -> np.ndarray:
    """Errors (deg) of Drake's summed-force normal for a 1 cm disc 3 um deep around the
    triangle's vertices (39 directions each between the two edge normals)."""
    pytest.importorskip("pydrake")
    from pydrake.geometry import (
        Box,
        Convex,
        Cylinder,
        FramePoseVector,
        GeometryFrame,
        GeometryInstance,
        ProximityProperties,
        SceneGraph,
        Sphere,
    )
    from pydrake.math import RigidTransform, RotationMatrix

    from pushpose.engines.drake.meshes import prism_obj

    r, depth = 0.01, 3e-6
    sg = SceneGraph()
    src = sg.RegisterSource("t")
    fo, ff = sg.RegisterFrame(src, GeometryFrame("o")), sg.RegisterFrame(src, GeometryFrame("f"))

    def add(frame, X, shape, name):
        gid = sg.RegisterGeometry(src, frame, GeometryInstance(X, shape, name))
        sg.AssignRole(src, gid, ProximityProperties())

    if kind == "convex":
        mesh = prism_obj(Path(tempfile.mkdtemp()) / "w.obj", TRIANGLE, -0.005, 0.005)
        add(fo, RigidTransform(), Convex(str(mesh)), "w")
        add(ff, RigidTransform(), Cylinder(r, 0.02), "finger")
    else:
        for k, (c, heading, size) in enumerate(polygon_boxes(TRIANGLE, 0.005, 2e-5)):
            add(fo, RigidTransform(RotationMatrix.MakeZRotation(heading), c), Box(*size), f"w{k}")
        for k, c in enumerate(vertex_posts(TRIANGLE, 1e-6)):
            add(fo, RigidTransform([c[0], c[1], 0.0]), Cylinder(1e-6, 0.01), f"p{k}")
        add(ff, RigidTransform(), Sphere(r), "finger")
    ctx = sg.CreateDefaultContext()
    errors = []
    for k in range(3):
        a, b, c2 = TRIANGLE[k - 1], TRIANGLE[k], TRIANGLE[(k + 1) % 3]
        n1 = np.array([(b - a)[1], -(b - a)[0]])
        n2 = np.array([(c2 - b)[1], -(c2 - b)[0]])
        p1, p2 = math.atan2(n1[1], n1[0]), math.atan2(n2[1], n2[0])
        p2 += 2 * math.pi if p2 < p1 else 0.0
        for ph in np.linspace(p1, p2, 41)[1:-1]:
            n = np.array([math.cos(ph), math.sin(ph)])
            c = b + (r - depth) * n
            poses = FramePoseVector()
            poses.set_value(fo, RigidTransform())
            poses.set_value(ff, RigidTransform([c[0], c[1], 0.0]))
            sg.get_source_pose_port(src).FixValue(ctx, poses)
            q = sg.get_query_output_port().Eval(ctx)
            f = np.zeros(2)
            for pr in q.ComputePointPairPenetration():
                nh = np.asarray(pr.nhat_BA_W)[:2]
                f += pr.depth * (-nh if q.inspector().GetName(pr.id_B) == "finger" else nh)
            assert f @ f > 0, "no contact"
            errors.append(abs(math.degrees(math.atan2(n[0] * f[1] - n[1] * f[0], n @ f))))
    return np.array(errors)


def test_sphere_box_normals_are_exact_around_a_vertex_where_the_mesh_path_is_not():
    # measured: boxes worst 0.072 deg (the vertex sits within 1e-6 / sin(alpha/2) m of the
    # post's axis); the convex prism with a cylinder finger (FCL's portal refinement) a
    # median 23.6 deg, worst 55 deg
    boxes = _normal_errors("boxes")
    assert boxes.max() < 0.2
    convex = _normal_errors("convex")
    assert np.median(convex) > 10.0
