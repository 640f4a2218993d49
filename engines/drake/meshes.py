"""Surface meshes the Drake backend writes for its geometry (numpy only, no Drake).

* :func:`prism_obj`: a closed prism of a convex outline, for the object's side walls (the
  finger touches them; Drake uses a mesh as its convex hull for point contact).
* :func:`base_triangles` / :func:`plate_obj`: a thin closed plate whose bottom face is the
  outline cut into the fan sub-triangles of :func:`pushpose.engines.support.support_points`
  (each fan triangle about the centroid into k^2 congruent pieces, k chosen so every piece
  has about the same area). In Drake's hydroelastic contact of a rigid mesh with a compliant
  half-space each bottom triangle becomes one contact polygon with its own friction point
  at its centroid, so the plate's friction is the midpoint rule of the support points.

All coordinates are in metres in the object's body frame (centroid at the origin).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

__all__ = ["base_triangles", "plate_obj", "prism_obj", "write_obj"]

Array = NDArray[np.float64]


def base_triangles(outline: Array, n: int) -> Array:
    """About ``n`` triangles tiling the convex ``outline`` ((m, 2) CCW): shape (T, 3, 2).

    The fan of triangles (0, A, B) over the outline's edges, each split into k^2 congruent
    sub-triangles; their centroids are exactly the points of ``support_points`` for a polygon.
    """
    if n < 1:
        raise ValueError("need at least one base triangle")
    nxt = np.roll(outline, -1, axis=0)
    areas = 0.5 * (outline[:, 0] * nxt[:, 1] - outline[:, 1] * nxt[:, 0])
    total = areas.sum()
    tris: list[Array] = []
    for a_vec, b_vec, area in zip(outline, nxt, areas, strict=True):
        k = max(1, round(math.sqrt(n * area / total)))

        def p(i: float, j: float, a_vec: Array = a_vec, b_vec: Array = b_vec, k: int = k) -> Array:
            return (i / k) * a_vec + (j / k) * b_vec

        for i in range(k):
            for j in range(k - i):
                tris.append(np.stack([p(i, j), p(i + 1, j), p(i, j + 1)]))
                if i + j <= k - 2:
                    tris.append(np.stack([p(i + 1, j), p(i + 1, j + 1), p(i, j + 1)]))
    return np.array(tris)


def write_obj(path: Path, vertices: Array, faces: NDArray[np.int_]) -> Path:
    """Write a Wavefront OBJ (vertices (V, 3) m, faces (F, 3) zero-based, CCW outward)."""
    lines = [f"v {x:.12g} {y:.12g} {z:.12g}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def prism_obj(path: Path, outline: Array, z_lo: float, z_hi: float) -> Path:
    """A closed prism of the convex ``outline`` ((m, 2) CCW) between heights z_lo < z_hi."""
    m = len(outline)
    lo = np.column_stack([outline, np.full(m, z_lo)])
    hi = np.column_stack([outline, np.full(m, z_hi)])
    verts = np.vstack([lo, hi])
    faces = []
    for i in range(m):
        j = (i + 1) % m
        faces += [(i, j, m + j), (i, m + j, m + i)]
    faces += [(0, k + 1, k) for k in range(1, m - 1)]  # bottom, facing down
    faces += [(m, m + k, m + k + 1) for k in range(1, m - 1)]  # top, facing up
    return write_obj(path, verts, np.array(faces, dtype=int))


def plate_obj(path: Path, outline: Array, n: int, z_lo: float, z_hi: float) -> tuple[Path, int]:
    """A closed plate of ``outline`` between z_lo < z_hi with a bottom face of about ``n``
    triangles (:func:`base_triangles`); returns the path and the number of bottom triangles."""
    tris = base_triangles(outline, n)
    verts: list[Array] = []
    faces: list[tuple[int, int, int]] = []
    for tri in tris:  # bottom: reversed, so the normal points down
        base = len(verts)
        verts += [np.array([x, y, z_lo]) for x, y in tri]
        faces.append((base, base + 2, base + 1))
    m = len(outline)
    v0 = len(verts)
    verts += [np.array([x, y, z_lo]) for x, y in outline]
    verts += [np.array([x, y, z_hi]) for x, y in outline]
    for i in range(m):
        j = (i + 1) % m
        faces += [(v0 + i, v0 + j, v0 + m + j), (v0 + i, v0 + m + j, v0 + m + i)]
    faces += [(v0 + m, v0 + m + k, v0 + m + k + 1) for k in range(1, m - 1)]
    write_obj(path, np.array(verts), np.array(faces, dtype=int))
    return path, len(tris)
