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

Drake sums the point pairs of every box the finger overlaps, so a finger pressed ``delta``
into an edge within ``sqrt(2 r delta)`` of a vertex (finger radius ``r``) also overlaps the
neighbouring edge's box at the vertex: a second pair whose normal leans towards that edge,
where the rigid polygon has the edge's normal only (``reports/engines/drake-heldout``). So
:func:`nearest_wall` gives the one box of the polygon's nearest feature to the finger centre
(``walls = "tangent"``): the nearest edge's box, or at a vertex a box whose face is
perpendicular to the vertex-to-centre direction; Drake's box-sphere query then returns the
convex polygon's exact penetration depth and normal.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "edge_box",
    "ellipse_boxes",
    "ellipse_tangent_polygon",
    "nearest_wall",
    "polygon_boxes",
    "vertex_posts",
]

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
        t_hat = (b - a) / float(np.hypot(*(b - a)))
        a2, b2 = a + cut[k] * t_hat, b - cut[(k + 1) % len(outline)] * t_hat
        boxes.append(edge_box(a2, b2, half_height, thickness))
    return boxes


def edge_box(a: Array, b: Array, half_height: float, thickness: float) -> WallBox:
    """The box whose outer face is the segment from ``a`` to ``b`` ((2,) m, CCW order),
    ``thickness`` deep inward (to the left of a -> b) and ``2 half_height`` tall."""
    e = b - a
    length = float(np.hypot(*e))
    t_hat = e / length
    inward = np.array([-t_hat[1], t_hat[0]])  # CCW: the interior is to the left
    centre = 0.5 * (a + b) + 0.5 * thickness * inward
    size = np.array([length, thickness, 2 * half_height])
    return np.array([centre[0], centre[1], 0.0]), math.atan2(e[1], e[0]), size


def on_edge(outline: Array, k: int, centre: Array) -> bool:
    """Whether edge ``k`` of the convex CCW ``outline`` ((m, 2) m) is still the nearest feature
    to ``centre`` ((2,) m): ``centre`` is outside the edge's line and projects inside the edge
    (the polygon lies behind that line, so the foot is its nearest point). Plain floats: it
    runs before every step."""
    ax, ay = float(outline[k, 0]), float(outline[k, 1])
    m = len(outline)
    ex, ey = float(outline[(k + 1) % m, 0]) - ax, float(outline[(k + 1) % m, 1]) - ay
    rx, ry = float(centre[0]) - ax, float(centre[1]) - ay
    along = rx * ex + ry * ey
    return 0.0 < along < ex * ex + ey * ey and rx * ey - ry * ex > 0.0


def nearest_wall(
    outline: Array, centre: Array, half_height: float, thickness: float, vertex_length: float
) -> tuple[int, WallBox]:
    """The one wall box of the convex CCW ``outline`` ((m, 2) m) for a finger centred at
    ``centre`` ((2,) m, body frame, outside the outline): ``(k, box)`` with ``k`` the nearest
    edge's index and ``box`` its :func:`edge_box` (no cut: it is the only box), or ``k = -1``
    at a vertex (the nearest point is an end of its edge) and ``box`` ``vertex_length`` long,
    centred on the vertex, its outer face perpendicular to the vertex-to-centre direction.
    Either way the box's nearest point to ``centre`` is the polygon's, at the same distance."""
    a = outline
    e = np.roll(outline, -1, axis=0) - a
    rel = centre - a
    t = np.clip((rel * e).sum(1) / (e * e).sum(1), 0.0, 1.0)
    gap = rel - t[:, None] * e
    k = int(np.argmin((gap * gap).sum(1)))
    if 0.0 < t[k] < 1.0:
        return k, edge_box(a[k], a[k] + e[k], half_height, thickness)
    vertex = a[k] + t[k] * e[k]
    n = gap[k] / float(np.hypot(*gap[k]))
    half = 0.5 * vertex_length * np.array([-n[1], n[0]])  # along the tangent, CCW
    return -1, edge_box(vertex - half, vertex + half, half_height, thickness)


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
