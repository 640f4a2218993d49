"""Support points for the Bullet feet: few points, so a quadrature of high degree.

Every foot costs Bullet time (beyond 41 they also need further multibodies, see
:mod:`.model`), so the feet should be few, and how well they stand for the distributed
support decides the push: Bullet on the very points of
its feet agrees with the analytic model on the same points to a few hundredths of a
degree, so the quadrature's error is the backend's (``reports/engines/bullet_error_split.txt``).

* ``"radon"`` (default, :func:`radon_support`): a polygon is cut into the fan of triangles
  from vertex 0, triangle i into k_i^2 congruent sub-triangles (the levels k_i of
  :func:`fan_levels`: the largest cells refined first within the requested n), each
  carrying Radon's 7-point rule (exact for polynomials of degree 5,
  positive weights, all points inside). An ellipse gets :func:`polar_support`, the affine
  image of a polar rule on the unit disc: Gauss-Jacobi nodes in r (weight r, exact to
  degree 2 n_r - 1) times n_phi equally spaced angles (exact for trigonometric degree
  n_phi - 1).
* ``"gauss"`` (the earlier rule, :func:`gauss_support`): the fan of triangles about the
  centroid, each cut into k^2 sub-triangles carrying the 3-point Gauss rule (exact for
  quadratics); an ellipse uses :func:`pushpose.engines.support.support_points` (midpoint
  cells).

A non-uniform pressure reweights the points (linear density) or replaces them (explicit
points), as :func:`pushpose.engines.support.pressure_support` does.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from pushpose.engines.support import support_points
from pushpose.geometry import EllipseShape, ObjectShape, PolygonShape

__all__ = ["RADON7", "bullet_support", "fan_levels", "gauss_support", "polar_support", "radon_support"]

Array = NDArray[np.float64]

_BARY = np.array([[2 / 3, 1 / 6, 1 / 6], [1 / 6, 2 / 3, 1 / 6], [1 / 6, 1 / 6, 2 / 3]])


def _radon7() -> tuple[Array, Array]:
    a1, a2 = (6 - math.sqrt(15)) / 21, (6 + math.sqrt(15)) / 21
    w1, w2 = (155 - math.sqrt(15)) / 1200, (155 + math.sqrt(15)) / 1200
    bary = [[1 / 3, 1 / 3, 1 / 3]]
    for a in (a1, a2):
        bary += [[a, a, 1 - 2 * a], [a, 1 - 2 * a, a], [1 - 2 * a, a, a]]
    return np.array(bary), np.array([9 / 40, w1, w1, w1, w2, w2, w2])


#: Radon's 7-point rule on a triangle: barycentric points (7, 3) and weights (7,) summing
#: to 1, exact for polynomials of degree 5.
RADON7 = _radon7()


def gauss_support(shape: PolygonShape, n: int) -> tuple[Array, Array]:
    """At most ``max(n, 3 * fan triangles)`` Gauss points (N, 2) (body frame, m) and
    weights (N,) summing to 1 for a convex polygon; the points' centroid is the shape's."""
    v = np.asarray(shape.vertices, dtype=float)
    k = max(1, math.floor(math.sqrt(n / (3 * len(v))) + 1e-9))
    pts: list[Array] = []
    wts: list[float] = []
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        area = 0.5 * (a[0] * b[1] - a[1] * b[0])
        for corners in _sub_triangles(np.zeros(2), a, b, k):
            for bc in _BARY:
                pts.append(bc @ corners)
                wts.append(area / k**2 / 3)
    points = np.array(pts)
    weights = np.array(wts) / np.sum(wts)
    return points - weights @ points, weights


def _sub_triangles(a: Array, b: Array, c: Array, k: int):
    """The k^2 congruent sub-triangles (3, 2) of triangle (a, b, c)."""
    for i in range(k):
        for j in range(k - i):
            tris = [((i, j), (i + 1, j), (i, j + 1))]
            if i + j < k - 1:
                tris.append(((i + 1, j), (i + 1, j + 1), (i, j + 1)))
            for tri in tris:
                yield np.array([a + (ii / k) * (b - a) + (jj / k) * (c - a) for ii, jj in tri])


def fan_levels(areas: Array, cells: int) -> list[int]:
    """Subdivision levels k_i (one per fan triangle of ``areas`` (T,), m^2) with
    sum k_i^2 <= ``cells`` (at least 1 each): starting from k_i = 1, the triangle with the
    largest sub-triangle (area_i / k_i^2) whose next level fits is refined, until none fits.
    This keeps the coarsest cell as small as the budget allows; a triangle's or a
    quadrilateral's levels are the uniform k of the largest 7 k^2 T <= 7 cells."""
    k = [1] * len(areas)
    while True:
        used = sum(x * x for x in k)
        fits = [i for i in range(len(k)) if used + 2 * k[i] + 1 <= cells]
        if not fits:
            return k
        i = max(fits, key=lambda j: (areas[j] / k[j] ** 2, -j))
        k[i] += 1


def radon_support(shape: PolygonShape, n: int) -> tuple[Array, Array]:
    """Radon 7-point points (N, 2) (body frame, m) and weights (N,) summing to 1 for a
    convex polygon: fan triangle i cut into k_i^2 sub-triangles, the k_i from
    :func:`fan_levels` with N = 7 sum k_i^2 <= n (every k_i = 1 when even that exceeds
    n); the points' weighted centroid is the shape's."""
    v = np.asarray(shape.vertices, dtype=float)
    fan = [(v[0], v[m], v[m + 1]) for m in range(1, len(v) - 1)]
    areas = np.array(
        [0.5 * abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])) for a, b, c in fan]
    )
    levels = fan_levels(areas, n // 7)
    bary, wb = RADON7
    pts: list[Array] = []
    wts: list[Array] = []
    for (a, b, c), area, k in zip(fan, areas, levels, strict=True):
        for corners in _sub_triangles(a, b, c, k):
            pts.append(bary @ corners)
            wts.append(wb * area / k**2)
    points = np.vstack(pts)
    weights = np.concatenate(wts)
    weights = weights / weights.sum()
    return points - weights @ points, weights


def polar_support(shape: EllipseShape, n: int) -> tuple[Array, Array]:
    """Polar-rule points (N, 2) (body frame, m) and weights (N,) summing to 1 for an
    ellipse: n_r = max(1, round(sqrt(n) / 2)) Gauss-Jacobi radii (weight r on [0, 1]) times
    n_phi = n // n_r angles (phi_j = 2 pi j / n_phi), N = n_r n_phi <= n (n >= 3)."""
    from scipy.special import roots_jacobi

    n_r = max(1, round(math.sqrt(n) / 2))
    n_phi = n // n_r
    if n_phi < 3:
        raise ValueError("the polar rule needs at least 3 angles")
    x, wx = roots_jacobi(n_r, 0.0, 1.0)
    r, wr = (1.0 + x) / 2.0, wx / wx.sum()
    phi = 2.0 * math.pi * np.arange(n_phi) / n_phi
    rr, pp = np.meshgrid(r, phi, indexing="ij")
    points = np.stack([shape.a * rr * np.cos(pp), shape.b * rr * np.sin(pp)], axis=-1).reshape(-1, 2)
    weights = np.repeat(wr / n_phi, n_phi)
    return points, weights / weights.sum()


def bullet_support(shape: ObjectShape, pressure, n: int, rule: str = "radon") -> tuple[Array, Array]:
    """Support points (N, 2) and weights (N,) under the resolved ``pressure`` (None:
    uniform), by ``rule`` ("radon" or "gauss", see the module docstring)."""
    kind = "uniform" if pressure is None else pressure.kind
    if kind == "points":
        return np.array(pressure.points, dtype=float), np.array(pressure.weights, dtype=float)
    if rule not in ("radon", "gauss"):
        raise ValueError(f"unknown support rule {rule!r}")
    if isinstance(shape, PolygonShape):
        points, weights = radon_support(shape, n) if rule == "radon" else gauss_support(shape, n)
    elif isinstance(shape, EllipseShape) and rule == "radon":
        points, weights = polar_support(shape, n)
    else:
        points, weights = support_points(shape, n)
    if kind == "linear":
        weights = weights * pressure.density(points)
        weights = weights / weights.sum()
        points = points + (np.asarray(pressure.com, dtype=float) - weights @ points)
    return points, weights
