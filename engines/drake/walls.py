"""The object's side walls as thin boxes (numpy only, no Drake).

Drake computes the point-contact penetration of a sphere against a box in closed form (the
signed distance of the sphere's centre to the box), but of a cylinder or a sphere against a
convex mesh through FCL's Minkowski portal refinement, whose normal is measured off by up to
55 deg when the finger is at a polygon's vertex and by up to 22 deg at some points of an
ellipse (``reports/engines/drake-normal``). So the default walls are boxes, one per edge,
each with its outer face on the edge and extending ``thickness`` inward, for a disc finger
modelled as a sphere:

* :func:`polygon_boxes`: one box per edge of a convex polygon; at a vertex the two boxes
  meet, so a finger around the vertex touches both at the same point with the same normal.
* :func:`ellipse_boxes`: the circumscribed polygon of an ellipse whose ``sides`` tangent
  points have equally spaced outward-normal angles, so its normal is within pi / sides of
  the ellipse's at every contact.

Each box is ``(centre (3,) m, heading rad, size (3,) m)`` in the body frame: the box's local
x along the edge, y its inward depth, z vertical.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["ellipse_boxes", "ellipse_tangent_polygon", "polygon_boxes", "vertex_posts"]

Array = NDArray[np.float64]
WallBox = tuple[Array, float, Array]


def _interior_angles(outline: Array) -> Array:
    """Interior angle (rad) at each vertex of the convex CCW ``outline``."""
    prv, nxt = np.roll(outline, 1, axis=0), np.roll(outline, -1, axis=0)
    u, v = prv - outline, nxt - outline
    cos = (u * v).sum(1) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1))
    return np.arccos(np.clip(cos, -1.0, 1.0))


def polygon_boxes(outline: Array, half_height: float, thickness: float) -> list[WallBox]:
    """One box per edge of the convex CCW ``outline`` ((m, 2) m), ``2 half_height`` tall.

    At a vertex whose interior angle alpha is acute a box reaching the vertex would stick out
    past the next edge by ``thickness cos(alpha)``, so both boxes stop ``thickness / tan(alpha)``
    short of it (see :func:`vertex_posts` for what fills the gap).
    """
    boxes: list[WallBox] = []
    nxt = np.roll(outline, -1, axis=0)
    alpha = _interior_angles(outline)
    cut = np.where(alpha < 0.5 * math.pi, thickness / np.tan(np.maximum(alpha, 1e-9)), 0.0)
    for k, (a, b) in enumerate(zip(outline, nxt, strict=True)):
        e = b - a
        length = float(np.hypot(*e))
        t_hat = e / length
        a2, b2 = a + cut[k] * t_hat, b - cut[(k + 1) % len(outline)] * t_hat
        heading = math.atan2(e[1], e[0])
        inward = np.array([-t_hat[1], t_hat[0]])  # CCW: the interior is to the left
        centre = 0.5 * (a2 + b2) + 0.5 * thickness * inward
        size = np.array([float(np.hypot(*(b2 - a2))), thickness, 2 * half_height])
        boxes.append((np.array([centre[0], centre[1], 0.0]), heading, size))
    return boxes


def vertex_posts(outline: Array, radius: float) -> list[Array]:
    """Centres (2,) m of thin vertical cylinders (``radius``) at the acute vertices of
    ``outline``, each tangent to both edges, so the vertex a shortened box leaves open is
    still there (to within ``radius / sin(alpha / 2)``)."""
    alpha = _interior_angles(outline)
    prv, nxt = np.roll(outline, 1, axis=0), np.roll(outline, -1, axis=0)
    posts = []
    for k in np.flatnonzero(alpha < 0.5 * math.pi):
        u = prv[k] - outline[k]
        v = nxt[k] - outline[k]
        bis = u / np.linalg.norm(u) + v / np.linalg.norm(v)
        bis /= np.linalg.norm(bis)
        posts.append(outline[k] + radius / math.sin(0.5 * alpha[k]) * bis)
    return posts


def ellipse_tangent_polygon(a: float, b: float, sides: int) -> Array:
    """Vertices (sides, 2) m, CCW, of the polygon circumscribing the ellipse x^2/a^2 +
    y^2/b^2 = 1 whose edges touch it where its outward normal is at angles 2 pi k / sides."""
    if sides < 3:
        raise ValueError("a circumscribed polygon needs at least 3 sides")
    phi = 2 * math.pi * np.arange(sides) / sides
    # tangent line k: x cos(phi_k) + y sin(phi_k) = h_k, h the ellipse's support function
    h = np.sqrt((a * np.cos(phi)) ** 2 + (b * np.sin(phi)) ** 2)
    c, s = np.cos(phi), np.sin(phi)
    c2, s2, h2 = np.roll(c, -1), np.roll(s, -1), np.roll(h, -1)
    det = c * s2 - s * c2
    x = (h * s2 - h2 * s) / det
    y = (c * h2 - c2 * h) / det
    return np.stack([x, y], axis=1)  # vertex k between tangent k and k + 1


def ellipse_boxes(a: float, b: float, sides: int, half_height: float, thickness: float) -> list[WallBox]:
    """The boxes of :func:`ellipse_tangent_polygon`'s edges (see :func:`polygon_boxes`)."""
    return polygon_boxes(ellipse_tangent_polygon(a, b, sides), half_height, thickness)
