"""Bullet's finger-wall contact normal, step by step, against the exact normals at the same state.

For one sample of a sweep, every step after ``stepSimulation`` records Bullet's finger-wall
contact points (force-weighted normal direction, point on the walls) and, at the engine's
own poses, the exact outward normal of the true ellipse and of the engine's inscribed
polygon (the walls Bullet collides with) at the boundary point nearest the finger centre.
Prints summary lines: the largest and mean |normal error| (deg) against the polygon and the
ellipse over steps with contact, split into time windows, and the tangential offset (m) of
Bullet's contact point from the polygon's nearest point.

Run: .venv/bin/python reports/engines/bullet-ellipse/probe_normals.py SCENARIO.toml SAMPLE [key=value ...]
"""

from __future__ import annotations

import ast
import math
import sys

import numpy as np

import pushpose.engines.bullet.stepping as stepping
from pushpose.engines.bullet._pybullet import pb
from pushpose.engines.bullet.readout import finger_position, object_state
from pushpose.engines.support import engine_outline
from pushpose.geometry import make_object
from pushpose.registry import make_backend
from pushpose.scenario import load_scenario


def nearest_on_polygon(poly: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Nearest point (2,) on the closed polygon ``poly`` (n, 2) to ``p`` (2,)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    t = np.clip(((p - a) * ab).sum(1) / (ab * ab).sum(1), 0.0, 1.0)
    q = a + t[:, None] * ab
    return q[int(np.argmin(((q - p) ** 2).sum(1)))]


def main(argv: list[str]) -> None:
    path, idx, *kv = argv
    settings = {k: ast.literal_eval(v) for k, v in (a.split("=", 1) for a in kv)}
    backend = make_backend("bullet", **settings)
    _, sc = list(load_scenario(path).samples())[int(idx)]
    eff = backend.settings_for(sc)
    obj = make_object(sc.object, file=sc.source)
    poly = engine_outline(obj, int(eff["ellipse_sides"]))
    rows: list[tuple[float, ...]] = []
    original = stepping.contact_forces

    def logged(bm):
        out = original(bm)
        cps = pb.getContactPoints(bm.finger, bm.body, 1, bm.obj_link, physicsClientId=bm.cid)
        fn = sum(c[9] for c in cps)
        if not cps or fn <= 0:
            return out
        (x, y, th), _ = object_state(bm)
        f = np.array(finger_position(bm))
        c, s = math.cos(th), math.sin(th)
        rot = np.array([[c, -s], [s, c]])
        local = rot.T @ (f - np.array([x, y]))
        nb = np.sum([c_[9] * np.array(c_[7][:2]) for c_ in cps], axis=0)  # object's outward
        ang_b = math.atan2(nb[1], nb[0]) - th
        q_poly = nearest_on_polygon(poly, local)
        d_poly = local - q_poly
        ang_p = math.atan2(d_poly[1], d_poly[0])
        s_e = float(obj.s_of_point(local))
        q_ell = obj.point(s_e)
        d_ell = local - q_ell
        ang_e = math.atan2(d_ell[1], d_ell[0])
        pb_w = np.sum([c_[9] * np.array(c_[6][:2]) for c_ in cps], axis=0) / fn  # point on walls
        pb_l = rot.T @ (pb_w - np.array([x, y]))
        tang = np.array([-math.sin(ang_p), math.cos(ang_p)])
        rows.append(
            (
                len(rows),
                math.degrees(math.remainder(ang_b - ang_p, 2 * math.pi)),
                math.degrees(math.remainder(ang_b - ang_e, 2 * math.pi)),
                math.degrees(math.remainder(ang_p - ang_e, 2 * math.pi)),
                float((pb_l - q_poly) @ tang),
                s_e,
                fn,
                len(cps),
            )
        )
        return out

    stepping.contact_forces = logged
    backend.run(sc)
    r = np.array(rows)
    print(f"{path.split('/')[-1]}[{idx}] {settings}: {len(r)} contact steps")
    for lo, hi in ((0, 250), (250, 450), (450, 600), (600, 800), (800, 1000)):
        m = (r[:, 0] >= lo) & (r[:, 0] < hi)
        if not m.any():
            continue
        w = r[m]
        print(
            f"  steps {lo}-{hi}: bullet-vs-polygon normal max {np.abs(w[:, 1]).max():.4f} mean "
            f"{w[:, 1].mean():+.4f} deg; bullet-vs-ellipse max {np.abs(w[:, 2]).max():.4f} mean "
            f"{w[:, 2].mean():+.4f}; polygon-vs-ellipse max {np.abs(w[:, 3]).max():.4f}; point offset "
            f"along tangent max {np.abs(w[:, 4]).max() * 1e3:.4f} mm mean {w[:, 4].mean() * 1e3:+.4f}; "
            f"s {w[:, 5].min():.4f}-{w[:, 5].max():.4f} m; points {int(w[:, 7].max())}"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
