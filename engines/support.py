"""Distributed support points that carry an object's weight in the engine backends.

Uniform pressure over the footprint is approximated by N weighted points, each at the
centroid of a small cell of the footprint and carrying the cell's area as weight:

* a polygon is cut into a fan of triangles about the centroid, and each fan triangle into
  k^2 congruent sub-triangles, with k chosen so every cell has about the same area;
* an ellipse is the affine image of the unit disc cut into rings of equal width, each ring
  into sectors of about the same area (so cells are near-square).

The points' centroid is exactly the shape's, and a friction integral over them is a
midpoint rule of the area integral: its error falls as O(1/N) as N grows.

A non-uniform support pressure (``[plane.pressure]``, :func:`pressure_support`) changes the
weights: explicit support points carry their own loads, and a linear density 1 + g.p
weights each cell by its load (area times the density at its centroid, exact for a linear
density), with the points shifted by the (tiny) difference between their weighted centre
and the exact centre of mass, so the loads stay centred on it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from pushpose.geometry import EllipseShape, ObjectShape, PolygonShape

__all__ = ["ELLIPSE_SIDES", "engine_outline", "pressure_support", "support_points"]

Array = NDArray[np.float64]

#: An ellipse becomes a regular-parameter polygon with this many sides in the engines
#: (inscribed; its area is within 0.03 % of the ellipse's, its outline within 4e-5 of the
#: semi-major axis).
ELLIPSE_SIDES = 128


def engine_outline(shape: ObjectShape, sides: int = ELLIPSE_SIDES) -> Array:
    """The convex outline an engine uses for ``shape``: (n, 2) CCW, body frame, metres.

    A polygon is used as it is; an ellipse becomes an inscribed ``sides``-gon.
    """
    if isinstance(shape, PolygonShape):
        return np.array(shape.vertices, dtype=float)
    if isinstance(shape, EllipseShape):
        t = np.linspace(0.0, 2 * math.pi, sides, endpoint=False)
        return np.stack([shape.a * np.cos(t), shape.b * np.sin(t)], axis=1)
    raise TypeError(f"unsupported shape {type(shape).__name__}")


def support_points(shape: ObjectShape, n: int) -> tuple[Array, Array]:
    """About ``n`` support points and weights for ``shape``.

    Returns ``points`` (N, 2) in the body frame (m) and ``weights`` (N,) summing to 1,
    proportional to the area each point represents. N is close to, not always equal to, n.
    """
    if n < 1:
        raise ValueError("need at least one support point")
    if isinstance(shape, EllipseShape):
        return _ellipse_support(shape, n)
    outline = engine_outline(shape)
    nxt = np.roll(outline, -1, axis=0)
    areas = 0.5 * (outline[:, 0] * nxt[:, 1] - outline[:, 1] * nxt[:, 0])
    total = areas.sum()
    pts: list[Array] = []
    wts: list[Array] = []
    for a_vec, b_vec, area in zip(outline, nxt, areas, strict=True):
        k = max(1, round(math.sqrt(n * area / total)))
        # sub-triangle centroids of the triangle (0, A, B) split into k^2 congruent pieces
        i, j = np.meshgrid(np.arange(k), np.arange(k), indexing="ij")
        up = i + j <= k - 1
        iu, ju = i[up], j[up]
        c_up = np.stack([(iu + 1 / 3), (ju + 1 / 3)], axis=1) / k
        down = i + j <= k - 2
        idn, jdn = i[down], j[down]
        c_dn = np.stack([(idn + 2 / 3), (jdn + 2 / 3)], axis=1) / k
        bary = np.vstack([c_up, c_dn])  # coordinates along A and B
        pts.append(bary[:, :1] * a_vec + bary[:, 1:] * b_vec)
        wts.append(np.full(len(bary), area / k**2))
    points = np.vstack(pts)
    weights = np.concatenate(wts)
    weights = weights / weights.sum()
    # remove the (tiny, polygonisation-free) centroid offset of the discrete set
    points = points - weights @ points
    return points, weights


def _ellipse_support(shape: EllipseShape, n: int) -> tuple[Array, Array]:
    rings = max(1, round(math.sqrt(n / math.pi)))
    pts: list[Array] = []
    wts: list[Array] = []
    for j in range(rings):
        r0, r1 = j / rings, (j + 1) / rings
        m = max(1, round((2 * j + 1) * n / rings**2))
        half = math.pi / m
        # centroid radius of an annular sector of angle 2 * half
        rc = (2.0 / 3.0) * (r1**3 - r0**3) / (r1**2 - r0**2) * math.sin(half) / half
        phi = (np.arange(m) + 0.5) * 2 * half + j * 0.5 * half  # stagger the rings
        pts.append(np.stack([shape.a * rc * np.cos(phi), shape.b * rc * np.sin(phi)], axis=1))
        wts.append(np.full(m, (r1**2 - r0**2) * half))
    points = np.vstack(pts)
    weights = np.concatenate(wts)
    weights = weights / weights.sum()
    return points - weights @ points, weights


def pressure_support(shape: ObjectShape, pressure, n: int) -> tuple[Array, Array]:
    """Support points (N, 2) in the body frame (m) and weights (N,) summing to 1 under the
    resolved ``pressure`` (a :class:`pushpose.pressure.SupportPressure`; None: uniform).

    Uniform: :func:`support_points`. ``points``: the scenario's own points and loads (N is
    theirs, ``n`` is ignored). ``linear``: the uniform cells weighted by their loads; the
    weighted centre is the centre of mass ``pressure.com``.
    """
    kind = "uniform" if pressure is None else pressure.kind
    if kind == "uniform":
        return support_points(shape, n)
    if kind == "points":
        return np.array(pressure.points, dtype=float), np.array(pressure.weights, dtype=float)
    if kind == "linear":
        points, weights = support_points(shape, n)
        weights = weights * pressure.density(points)
        weights = weights / weights.sum()
        return points + (np.asarray(pressure.com, dtype=float) - weights @ points), weights
    raise ValueError(f"unknown pressure kind {kind!r}")
