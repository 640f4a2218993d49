"""Gauss-type support points for the Drake feet (numpy only, no Drake).

:func:`pushpose.engines.support.support_points` is the midpoint rule (one point per cell,
error O(1/N) for the friction integral). :func:`gauss_support` puts three points in each
cell instead (the degree-2 rule at barycentric (2/3, 1/6, 1/6) and permutations) of the
same fan of sub-triangles for a polygon; an ellipse gets a polar product rule:
Gauss-Legendre in r^2 (so equal area weight) times equally spaced angles, staggered ring
to ring, mapped onto the ellipse. Each point is one foot, so a rule that reaches the same
friction accuracy with fewer points makes every Drake step cheaper. Weights sum to 1 and
the weighted centre of the points is the centroid (exactly for the polygon rule, by
symmetry for the ellipse).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from pushpose.engines.drake.meshes import base_triangles
from pushpose.engines.support import pressure_support
from pushpose.geometry import EllipseShape, ObjectShape

__all__ = ["gauss_support", "support_rule"]

Array = NDArray[np.float64]

_BARY = np.array([[2 / 3, 1 / 6, 1 / 6], [1 / 6, 2 / 3, 1 / 6], [1 / 6, 1 / 6, 2 / 3]])


def gauss_support(shape: ObjectShape, n: int) -> tuple[Array, Array]:
    """About ``n`` support points (N, 2) in the body frame (m) and weights (N,) summing to 1."""
    if n < 1:
        raise ValueError("need at least one support point")
    if isinstance(shape, EllipseShape):
        rings = max(1, round(math.sqrt(n / (2 * math.pi))))
        m = max(3, round(n / rings))
        x, w = np.polynomial.legendre.leggauss(rings)
        rho = 0.5 * (x + 1.0)  # nodes of r^2 in [0, 1]
        pts, wts = [], []
        for j, (r2, wj) in enumerate(zip(rho, w, strict=True)):
            phi = (np.arange(m) + 0.5 * (j % 2)) * 2 * math.pi / m
            r = math.sqrt(r2)
            pts.append(np.stack([shape.a * r * np.cos(phi), shape.b * r * np.sin(phi)], axis=1))
            wts.append(np.full(m, wj / m))
        points, weights = np.vstack(pts), np.concatenate(wts)
    else:
        from pushpose.engines.support import engine_outline

        tris = base_triangles(engine_outline(shape), max(1, round(n / 3)))  # (T, 3, 2)
        e1, e2 = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
        area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
        points = np.einsum("pk,tkd->tpd", _BARY, tris).reshape(-1, 2)
        weights = np.repeat(area / 3.0, 3)
    weights = weights / weights.sum()
    return points - weights @ points, weights


def support_rule(shape: ObjectShape, pressure, n: int, rule: str) -> tuple[Array, Array]:
    """Support points and weights under ``pressure`` (None: uniform) by ``rule``:
    ``"midpoint"`` (:func:`pushpose.engines.support.pressure_support`) or ``"gauss"``."""
    if rule == "midpoint" or (pressure is not None and pressure.kind == "points"):
        return pressure_support(shape, pressure, n)
    points, weights = gauss_support(shape, n)
    if pressure is None or pressure.kind == "uniform":
        return points, weights
    weights = weights * pressure.density(points)
    weights = weights / weights.sum()
    return points + (np.asarray(pressure.com, dtype=float) - weights @ points), weights
