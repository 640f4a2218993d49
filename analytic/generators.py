"""Random objects, fingers and pushes for the Table 1 reproduction (deterministic seeds).

Every draw takes a :class:`numpy.random.Generator`; a test's generator is seeded from
(base seed, row name, test index), so any test can be rerun alone and a resumed run draws
exactly what an uninterrupted one would.

* Ellipse objects: semi-axes a ~ U(3, 8) cm and b ~ U(0.35, 0.9) a.
* Convex polygons, after the paper's random walks on an arrangement of random lines: draw
  ``n_lines`` ~ U{5..9} lines with normal directions ~ U(0, 2 pi) at distances ~ U(2, 6) cm
  from the origin; the polygon is the arrangement's cell that contains the origin (the
  boundary a walk along the arrangement's edges encloses, turning left at every vertex).
  Cells with an edge shorter than 8 mm, a vertex farther than 10 cm from the origin (nearly
  parallel lines) or fewer than 3 sides are drawn again.
* Ellipse fingers: a ~ U(0.8, 3) cm, b ~ U(0.3, 1) a; line fingers 40 cm long.
* The finger accelerates along +y at a ~ U(0.1, 0.4) m/s^2 for 1 s (the paper's pushes used
  constant accelerations); the initial contact u0 on the finger is drawn where the finger's
  normal is within 50 deg of the motion, and s0 ~ U(0, perimeter) at least 1 mm from any
  vertex. A push that loses contact before its end is drawn again, since the sensor must
  feel contact at every sample time.

Every redraw is a draw that the table does not use. :class:`DrawLog` counts the draws made
for one test and why each unused one was rejected (the keys of :data:`REASONS`), so
``pushpose table1`` can say how its tests were selected.
"""

from __future__ import annotations

import hashlib
import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from pushpose.geometry import make_finger, make_object
from pushpose.scenario import (
    ContactSpec,
    FingerSpec,
    MotionSegment,
    ObjectSpec,
    PlaneSpec,
    Scenario,
    StartSpec,
)

__all__ = ["REASONS", "ROWS", "DrawLog", "draw_scenario", "random_ellipse", "random_polygon", "rng_for"]

#: Why a draw was not used: key -> description (``failed_push:KIND`` carries the
#: :class:`pushpose.errors.BackendError` kind, e.g. ``failed_push:painleve``).
REASONS: dict[str, str] = {
    "polygon_short_edge": "polygon with an edge shorter than 8 mm",
    "polygon_far_vertex": "polygon with a vertex farther than 10 cm from the origin",
    "polygon_few_sides": "line arrangement whose origin cell has fewer than 3 sides",
    "start_near_vertex": "start s0 within 1 mm of a polygon vertex",
    "failed_push": "the analytic push failed (kind after the colon)",
    "push_ended_early": "the push stopped before its end",
    "lost_contact": "the push lost contact before its end",
}


@dataclass
class DrawLog:
    """The draws made for one test: ``draws`` in all (the used one included) and
    ``rejected`` reason -> count of the unused ones."""

    draws: int = 0
    rejected: Counter = field(default_factory=Counter)

    def reject(self, reason: str) -> None:
        self.draws += 1
        self.rejected[reason] += 1

    def as_dict(self) -> dict:
        return {"draws": self.draws, "rejected": dict(sorted(self.rejected.items()))}


#: Table 1 rows: name -> (finger kind, object kind, plane mu range, paper tests, paper successes,
#: paper minutes per test).
ROWS: dict[str, tuple[str, str, tuple[float, float], int, int, float | None]] = {
    "ellipse-ellipse": ("ellipse", "ellipse", (0.0, 0.0), 1000, 978, 1.11),
    "line-ellipse": ("line", "ellipse", (0.0, 0.0), 1000, 975, 1.51),
    "ellipse-polygon": ("ellipse", "polygon", (0.0, 0.0), 200, 189, 5.06),
    "polygon-friction": ("ellipse", "polygon", (0.1, 0.5), 105, 94, 65 * 60 / 105),
}


def rng_for(seed: int, row: str, index: int) -> np.random.Generator:
    """The generator of test ``index`` of ``row``."""
    tag = int.from_bytes(hashlib.sha256(row.encode()).digest()[:4], "little")
    return np.random.default_rng(np.random.SeedSequence([seed, tag, index]))


def random_ellipse(rng: np.random.Generator) -> ObjectSpec:
    a = rng.uniform(0.03, 0.08)
    return ObjectSpec(shape="ellipse", semi_axes=(a, a * rng.uniform(0.35, 0.9)), mass=0.1)


def random_polygon(
    rng: np.random.Generator,
    *,
    min_edge: float = 0.008,
    max_radius: float = 0.1,
    log: DrawLog | None = None,
) -> ObjectSpec:
    """The origin's cell in an arrangement of random lines (see the module docstring);
    every cell drawn again is counted in ``log``."""
    log = log if log is not None else DrawLog()
    while True:
        n = int(rng.integers(5, 10))
        phi = rng.uniform(0, 2 * math.pi, n)
        d = rng.uniform(0.02, 0.06, n)
        normals = np.stack([np.cos(phi), np.sin(phi)], axis=1)
        # walk: vertices of the cell {p : n_i . p <= d_i} are intersections of pairs of
        # lines that satisfy every other constraint; order them by angle
        verts = []
        for i in range(n):
            for j in range(i + 1, n):
                m = np.array([normals[i], normals[j]])
                if abs(np.linalg.det(m)) < 1e-9:
                    continue
                p = np.linalg.solve(m, [d[i], d[j]])
                if np.all(normals @ p <= d + 1e-12):
                    verts.append(p)
        if len(verts) < 3:
            log.reject("polygon_few_sides")
            continue
        v = np.array(verts)
        v = v[np.argsort(np.arctan2(v[:, 1], v[:, 0]))]
        keep = [v[0]]
        for p in v[1:]:
            if np.linalg.norm(p - keep[-1]) > 1e-9:
                keep.append(p)
        v = np.array(keep)
        edges = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)
        radius = np.linalg.norm(v, axis=1).max()
        if len(v) < 3:
            log.reject("polygon_few_sides")
        elif edges.min() < min_edge:
            log.reject("polygon_short_edge")
        elif radius > max_radius:
            log.reject("polygon_far_vertex")
        else:
            return ObjectSpec(shape="polygon", vertices=tuple(map(tuple, v.round(12))), mass=0.1)


def random_finger(rng: np.random.Generator, kind: str) -> FingerSpec:
    if kind == "line":
        return FingerSpec(shape="line", length=0.4)
    a = rng.uniform(0.008, 0.03)
    return FingerSpec(shape="ellipse", semi_axes=(a, a * rng.uniform(0.3, 1.0)))


def draw_scenario(
    row: str, rng: np.random.Generator, *, duration: float = 1.0, log: DrawLog | None = None
) -> Scenario:
    """One random Table 1 test of ``row`` whose push keeps contact to the end; ``log``
    counts every draw made (the one returned included) and why the others were rejected."""
    from pushpose.analytic.kernels import FREE
    from pushpose.analytic.model import build_model
    from pushpose.analytic.solve import solve_push
    from pushpose.errors import BackendError

    log = log if log is not None else DrawLog()
    finger_kind, object_kind, (mu_lo, mu_hi), *_ = ROWS[row]
    for _ in range(200):
        obj = random_ellipse(rng) if object_kind == "ellipse" else random_polygon(rng, log=log)
        finger = random_finger(rng, finger_kind)
        shape = make_object(obj)
        fing = make_finger(finger)
        acc = (0.0, float(rng.uniform(0.1, 0.4)))
        if finger_kind == "line":
            u0 = float(rng.uniform(-0.05, 0.05))
        else:
            # contact where the finger's normal is within 50 deg of the motion (+y)
            while True:
                u = rng.uniform(0, 2 * math.pi)
                n = fing.normal(u)
                if n[1] > math.cos(math.radians(50)):
                    break
            u0 = math.degrees(u)
        s0 = float(rng.uniform(0, shape.perimeter))
        if object_kind == "polygon" and np.min(np.abs(shape.S - s0)) < 1e-3:
            log.reject("start_near_vertex")
            continue
        mu = float(rng.uniform(mu_lo, mu_hi)) if mu_hi > 0 else 0.0
        sc = Scenario(
            name=f"{row}",
            object=obj,
            finger=finger,
            plane=PlaneSpec(mu=mu),
            contact=ContactSpec(mu=0.0),
            start=StartSpec(s0=s0, u0=u0),
            motion=(MotionSegment(duration=duration, acceleration=acc),),
        )
        try:
            sol = solve_push(build_model(sc), t_grid=np.linspace(0, duration, 11))
        except BackendError as exc:
            log.reject(f"failed_push:{exc.kind or 'numerical'}")
            continue
        if len(sol.t) < 11:
            log.reject("push_ended_early")
        elif np.any(sol.modes == FREE):
            log.reject("lost_contact")
        else:
            log.draws += 1
            return sc
    raise RuntimeError(f"could not draw a {row} push that keeps contact")
