"""Bullet's finger-wall normal on the backend's walls, with no dynamics: prism, flat, mesh.

The backend's walls (``engines.bullet.model._walls_shape``: the convex hull of the
outline's prism, half-height 5 mm ("prism") or 10 um ("flat")), and for comparison a
triangle mesh of the prism's side facets (two triangles each, ``GEOM_FORCE_CONCAVE_TRIMESH``;
not a backend option), are put in a bare ``p.DIRECT`` client with the finger's sphere
(radius 1 cm, centre in the walls' mid-plane) at 400 positions, each 50 um into contact
(an ellipse: along its normal over a quarter; a polygon: along the true normal of points
spread over the boundary). ``getClosestPoints`` gives Bullet's normal and
distance; the oracle is the closed-form nearest point of the same polygon (the inscribed
``sides``-gon for an ellipse). Prints, per case, the largest and RMS normal error (deg)
and the largest distance error (m).

Run: .venv/bin/python reports/engines/bullet-ellipse/probe_walls_normal.py
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as p

from pushpose.engines.bullet.model import _walls_shape
from pushpose.engines.bullet.settings import FLAT_HALF, WALL_HALF
from pushpose.engines.support import engine_outline
from pushpose.geometry import EllipseShape, make_object
from pushpose.scenario import load_scenario

R = 0.01
GAP = -5e-5


def nearest_on_polygon(poly: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Nearest point (2,) on the closed polygon ``poly`` (n, 2) to ``q`` (2,)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    t = np.clip(((q - a) * ab).sum(1) / (ab * ab).sum(1), 0.0, 1.0)
    c = a + t[:, None] * ab
    return c[int(np.argmin(((c - q) ** 2).sum(1)))]


def centres(shape, n: int = 400) -> np.ndarray:
    """Finger centres (n, 2): at distance R + GAP from the true boundary, along its normal."""
    if isinstance(shape, EllipseShape):
        phi = np.linspace(0.001, math.pi / 2 - 0.001, n)
        q = np.stack([shape.a * np.cos(phi), shape.b * np.sin(phi)], 1)
        nrm = np.stack([shape.b * np.cos(phi), shape.a * np.sin(phi)], 1)
    else:
        s = np.linspace(0.0, shape.perimeter, n, endpoint=False) + 1e-4
        q = np.array([shape.point(v) for v in s])
        nrm = np.array([shape.normal(v) for v in s])
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    return q + nrm * (R + GAP)


def _mesh(cid: int, shape, half: float, sides: int) -> int:
    """A triangle mesh of the side facets of the outline's prism (half-height ``half``)."""
    outline = engine_outline(shape, sides)
    n = len(outline)
    verts = [[float(q[0]), float(q[1]), z] for z in (-half, half) for q in outline]
    tris = []
    for i in range(n):
        j = (i + 1) % n
        tris += [i, j, n + j, i, n + j, n + i]
    return p.createCollisionShape(
        p.GEOM_MESH, vertices=verts, indices=tris, flags=p.GEOM_FORCE_CONCAVE_TRIMESH, physicsClientId=cid
    )


def errors(shape, sides: int, kind: str) -> tuple[float, float, float]:
    """(max |normal error| deg, RMS deg, max |distance error| m) of ``kind`` walls."""
    cid = p.connect(p.DIRECT)
    try:
        half = FLAT_HALF if kind == "flat" else WALL_HALF
        walls = _mesh(cid, shape, half, sides) if kind == "mesh" else _walls_shape(cid, shape, half, sides)
        body = p.createMultiBody(0.0, walls, -1, [0, 0, 0], physicsClientId=cid)
        p.changeDynamics(body, -1, collisionMargin=1e-6, physicsClientId=cid)
        sphere = p.createCollisionShape(p.GEOM_SPHERE, radius=R, physicsClientId=cid)
        finger = p.createMultiBody(0.0, sphere, -1, [1, 1, 0], physicsClientId=cid)
        poly = engine_outline(shape, sides)
        err, dist = [], []
        for c in centres(shape):
            p.resetBasePositionAndOrientation(finger, [c[0], c[1], 0], [0, 0, 0, 1], physicsClientId=cid)
            k = min(p.getClosestPoints(finger, body, 0.05, physicsClientId=cid), key=lambda k: k[8])
            d = c - nearest_on_polygon(poly, c)
            e = math.atan2(k[7][1], k[7][0]) - math.atan2(d[1], d[0])
            err.append(math.degrees(math.remainder(e, 2 * math.pi)))
            dist.append(k[8] - (np.linalg.norm(d) - R))
    finally:
        p.disconnect(cid)
    e = np.abs(np.array(err))
    return float(e.max()), float(np.sqrt((e**2).mean())), float(np.abs(dist).max())


def main() -> None:
    ellipse = make_object(load_scenario("scenarios/disc-ellipse.toml").object)
    polygons = [
        (name, make_object(sc.object, file=sc.source))
        for name in ("figure5-triangle", "hexagon", "tripod-triangle")
        for sc in [load_scenario(f"scenarios/{name}.toml")]
    ]
    for kind in ("prism", "flat", "mesh"):
        for sides in (8, 16, 32, 64, 128, 256, 512, 1024, 2048):
            mx, rms, dd = errors(ellipse, sides, kind)
            print(
                f"disc-ellipse's ellipse, {sides:4d}-gon, {kind}: normal error max {mx:.4f} "
                f"rms {rms:.4f} deg, "
                f"distance error max {dd:.2e} m",
                flush=True,
            )
        for name, shape in polygons:
            mx, rms, dd = errors(shape, 3, kind)
            print(
                f"{name}, {kind}: normal error max {mx:.4f} rms {rms:.4f} deg, distance error max {dd:.2e} m",
                flush=True,
            )


if __name__ == "__main__":
    main()
