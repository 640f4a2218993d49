"""Does Chipmunk find every disc-polygon overlap on an n-gon ellipse? An independent check.

For the disc-ellipse scenario's ellipse (a = 0.05, b = 0.03 m) as an inscribed n-gon and its
disc finger (r = 0.01 m), finger centres are drawn at random (seed 1) at a true overlap depth
d in [1e-6, 1e-3] m off a random point of the polygon's boundary (along that facet's
outward normal, so the polygon's closest feature is that facet), and pymunk's
``Shape.shapes_collide`` is asked for the contact. Printed per n: the count of misses (no
contact point although they overlap by d) and the worst error of the reported depth against
the closed-form depth. Run: .venv/bin/python reports/engines/pymunk-ellipse/probe_collide.py
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from pushpose.engines.support import engine_outline
from pushpose.geometry import EllipseShape

A, B, R, TRIALS = 0.05, 0.03, 0.01, 4000


def main() -> None:
    rng = np.random.default_rng(1)
    shape = EllipseShape(A, B)
    for n in (128, 256, 512, 1024, 2048):
        verts = engine_outline(shape, n)
        body = pymunk.Body(body_type=pymunk.Body.STATIC)
        poly = pymunk.Poly(body, [tuple(v) for v in verts])
        poly.cache_bb()  # a shape outside a space has no world vertices until this
        misses, worst = 0, 0.0
        for _ in range(TRIALS):
            i = int(rng.integers(n))
            p, q = verts[i], verts[(i + 1) % n]
            e = q - p
            nrm = np.array([e[1], -e[0]]) / math.hypot(*e)  # outward (CCW polygon)
            x = p + rng.uniform(0.05, 0.95) * e
            d = 10 ** rng.uniform(-6, -3)
            c = x + (R - d) * nrm
            fb = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            fb.position = (float(c[0]), float(c[1]))
            circ = pymunk.Circle(fb, R)
            circ.cache_bb()
            cps = circ.shapes_collide(poly)
            if not cps.points:
                misses += 1
            else:
                worst = max(worst, abs(-cps.points[0].distance - d))
        print(f"n = {n}: {misses} of {TRIALS} overlaps missed, worst depth error {worst:.3g} m", flush=True)


if __name__ == "__main__":
    main()
