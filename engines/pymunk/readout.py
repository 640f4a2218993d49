"""Reading the finger contact out of pymunk's arbiters, and the true ellipse's contact point."""

from __future__ import annotations

import math

import numpy as np

from pushpose.engines.contact_rows import EllipseLookup
from pushpose.geometry import EllipseShape, ObjectShape, PolygonShape

__all__ = [
    "CONTACT_GAP_TOL",
    "VERTEX_TOL_M",
    "EllipsePoint",
    "arbiter_geometry",
    "arbiter_impulse",
    "feature_name",
    "smooth_contact",
]

#: A contact point closer than this to a polygon vertex is a vertex contact, m.
VERTEX_TOL_M = 1e-6
#: An arbiter without impulse counts as contact while the true gap is below this, m.
CONTACT_GAP_TOL = 1e-6


def arbiter_geometry(arbiter, finger_shape, out: list) -> None:
    """Append ((normal into the object, contact point on the object, overlap), the arbiter)
    for the finger's arbiter: the arbiter is kept so that the step's impulse is read from it
    after the solve (:func:`arbiter_impulse`), without a second pass over the arbiters."""
    a, b = arbiter.shapes
    if a is not finger_shape and b is not finger_shape:
        return
    cps = arbiter.contact_point_set
    if not cps.points:
        return
    nx, ny = cps.normal  # from shapes[0] to shapes[1]
    pt = min(cps.points, key=lambda p: p.distance)
    if a is finger_shape:
        out.append((((nx, ny), (pt.point_b.x, pt.point_b.y), -pt.distance), arbiter))
    else:
        out.append((((-nx, -ny), (pt.point_a.x, pt.point_a.y), -pt.distance), arbiter))


def arbiter_impulse(arbiter) -> tuple[float, float]:
    """The total impulse (N s, world frame) of ``arbiter`` in the step that found it, read
    after that step's solve (Chipmunk's ``cpArbiterTotalImpulse``)."""
    v = arbiter.total_impulse
    return v.x, v.y


def feature_name(obj: ObjectShape, s: float) -> str:
    if isinstance(obj, PolygonShape):
        return f"edge {obj.edge_of(float(np.mod(s, obj.perimeter)))}"
    return "boundary"


class EllipsePoint:
    """:meth:`~pushpose.geometry.EllipseShape.point` of one arc length ``s`` in Python floats:
    the shape's Newton iteration on s(t) (``param_of_s``) with the same operations in the
    same order (``math``'s cos and sin give numpy's float64 bits on the machines measured, as
    :class:`~pushpose.engines.contact_rows.EllipseLookup` relies on; the hypotenuse and the
    arc length through numpy's and scipy's own functions, the complete integral computed
    once), so the same numbers without numpy's per-call cost on 0-d arrays."""

    def __init__(self, shape: EllipseShape):
        from scipy import special

        self.a, self.b = float(shape.a), float(shape.b)
        self.perimeter = float(shape.perimeter)
        self._ellipeinc = special.ellipeinc
        if self.a >= self.b:
            self._m = 1.0 - (self.b / self.a) ** 2
            self._complete = special.ellipe(self._m)
        else:
            self._m = 1.0 - (self.a / self.b) ** 2
            self._complete = None

    def arc_length(self, t: float) -> float:
        """Arc length (m) from (a, 0) to the parametric angle ``t`` (rad)."""
        if self._complete is not None:
            return float(self.a * (self._ellipeinc(t - math.pi / 2, self._m) + self._complete))
        return float(self.b * self._ellipeinc(t, self._m))

    def point(self, s: float) -> tuple[float, float]:
        """The boundary point (x, y) m, body frame, at arc length ``s`` (m)."""
        a, b, perimeter = self.a, self.b, self.perimeter
        s = s % perimeter
        t = 2 * math.pi * s / perimeter
        hypot = np.hypot
        for _ in range(60):
            ds = hypot(a * math.sin(t), b * math.cos(t))
            step = float((self.arc_length(t) - s) / ds)
            t = t - step
            if abs(step) < 1e-15:
                break
        return a * math.cos(t), b * math.sin(t)


def smooth_contact(
    obj,
    finger,
    fx: float,
    fy: float,
    bx: float,
    by: float,
    ang: float,
    look: EllipseLookup | None = None,
    point: EllipsePoint | None = None,
) -> tuple[float, float]:
    """(u deg, s m) of the true ellipse's point nearest the finger centre at these poses;
    ``look``: the ellipse's :class:`~pushpose.engines.contact_rows.EllipseLookup` (the same
    ``s``, cheaper), else the shape's own ``s_of_point``; ``point``: its
    :class:`EllipsePoint` (the same point, cheaper), else the shape's own ``point``.

    The engine's polygon has facet normals, which would quantise u by up to half a
    facet's turn; the poses are the engine's, only the readout uses the true shape.
    """
    c, s = math.cos(ang), math.sin(ang)
    rel = (fx - bx, fy - by)
    lx, ly = c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1]
    s_c = look.s_of_point(lx, ly) if look is not None else float(obj.s_of_point(np.array([lx, ly])))
    p = point.point(s_c) if point is not None else obj.point(s_c)
    wx = bx + c * p[0] - s * p[1]
    wy = by + s * p[0] + c * p[1]
    u = math.degrees(math.atan2(wy - fy, wx - fx) - float(finger.angle))
    return u, s_c
