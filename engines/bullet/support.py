"""Support points for the Bullet feet: Gauss points of a polygon's sub-triangles.

Bullet's multibody caps the number of links, so the feet must be few: a polygon is cut into
the fan of triangles about its centroid, each fan triangle into k^2 congruent sub-triangles,
and each sub-triangle carries the 3-point Gauss rule (barycentric (2/3, 1/6, 1/6) and its
permutations, exact for quadratics), each point a third of the sub-triangle's area. An
ellipse uses :func:`pushpose.engines.support.support_points` (midpoint cells).
A non-uniform pressure reweights the points (linear density) or replaces them (explicit
points), as :func:`pushpose.engines.support.pressure_support` does.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from pushpose.engines.support import support_points
from pushpose.geometry import ObjectShape, PolygonShape

__all__ = ["bullet_support", "gauss_support"]

Array = NDArray[np.float64]

_BARY = np.array([[2 / 3, 1 / 6, 1 / 6], [1 / 6, 2 / 3, 1 / 6], [1 / 6, 1 / 6, 2 / 3]])


def gauss_support(shape: PolygonShape, n: int) -> tuple[Array, Array]:
    """At most ``max(n, 3 * fan triangles)`` Gauss points (N, 2) (body frame, m) and
    weights (N,) summing to 1 for a convex polygon; the points' centroid is the shape's."""
    v = np.asarray(shape.vertices, dtype=float)
    k = max(1, math.floor(math.sqrt(n / (3 * len(v))) + 1e-9))
    pts: list[Array] = []
    wts: list[float] = []
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        area = 0.5 * (a[0] * b[1] - a[1] * b[0])
        for i in range(k):
            for j in range(k - i):
                tris = [((i, j), (i + 1, j), (i, j + 1))]
                if i + j < k - 1:
                    tris.append(((i + 1, j), (i + 1, j + 1), (i, j + 1)))
                for tri in tris:
                    corners = np.array([(ii / k) * a + (jj / k) * b for ii, jj in tri])
                    for bc in _BARY:
                        pts.append(bc @ corners)
                        wts.append(area / k**2 / 3)
    points = np.array(pts)
    weights = np.array(wts) / np.sum(wts)
    return points - weights @ points, weights


def bullet_support(shape: ObjectShape, pressure, n: int) -> tuple[Array, Array]:
    """Support points (N, 2) and weights (N,) under the resolved ``pressure`` (None: uniform)."""
    kind = "uniform" if pressure is None else pressure.kind
    if kind == "points":
        return np.array(pressure.points, dtype=float), np.array(pressure.weights, dtype=float)
    if isinstance(shape, PolygonShape):
        points, weights = gauss_support(shape, n)
    else:
        points, weights = support_points(shape, n)
    if kind == "linear":
        weights = weights * pressure.density(points)
        weights = weights / weights.sum()
        points = points + (np.asarray(pressure.com, dtype=float) - weights @ points)
    return points, weights
