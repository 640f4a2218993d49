"""Planar shapes of fingers and objects, their boundary parameters and the initial pose.

Conventions (the scenario contract):

* Object body frame: origin at the area centroid, axes parallel to the frame the vertices
  (or the ellipse axes) are given in. The boundary parameter ``s`` is arc length (m),
  counter-clockwise, starting at ``vertices[0]`` for a polygon and at ``(a, 0)`` for an
  ellipse.
* Finger frame: world-aligned and rotated by the fixed ``finger.angle``. ``u`` is the angle
  (rad here, deg in files) of a disc's contact point, an ellipse's parametric angle, or the
  signed distance (m) along a line from its midpoint; a line pushes with its side facing
  +90 deg from its direction.
* Normals are outward unit normals. At contact the finger's outward normal is opposite the
  object's.

Everything here is plain numpy: it sets scenarios up and converts engine readouts. The
analytic model's inner loop has its own compiled curve evaluation in
:mod:`pushpose.analytic.kernels`, tested against this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from pushpose.errors import ScenarioError

__all__ = [
    "DiscFinger",
    "EllipseFinger",
    "EllipseShape",
    "Finger",
    "LineFinger",
    "ObjectShape",
    "PolygonShape",
    "initial_pose",
    "make_finger",
    "make_object",
    "validate_geometry",
]

Array = NDArray[np.float64]


def rot(theta: float) -> Array:
    """Rotation matrix R(theta), shape (2, 2), theta in rad."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def cross2(a: Array, b: Array) -> Array:
    """2-D cross product a_x b_y - a_y b_x over the last axis."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


# ---------------------------------------------------------------------------------------
# Objects
# ---------------------------------------------------------------------------------------


class ObjectShape:
    """Common interface of object shapes (body frame, centroid at the origin)."""

    kind: str
    area: float
    perimeter: float
    gyration_sq: float  # eta^2 = I / m for uniform density, m^2

    @property
    def radius_of_gyration(self) -> float:
        """eta = sqrt(I/m), m."""
        return math.sqrt(self.gyration_sq)

    def point(self, s: float | Array) -> Array:
        """Boundary point(s) beta(s) in the body frame, shape (..., 2)."""
        raise NotImplementedError

    def normal(self, s: float | Array) -> Array:
        """Outward unit normal(s) at s, shape (..., 2). At a polygon vertex: undefined."""
        raise NotImplementedError

    def curvature(self, s: float | Array) -> Array:
        """Signed curvature (1/m) at s; 0 on polygon edges."""
        raise NotImplementedError

    def s_of_point(self, p: Array) -> Array:
        """Boundary parameter s of the boundary point nearest to body-frame points p (..., 2)."""
        raise NotImplementedError

    def mode_at(self, s: float) -> str:
        """Contact mode name for a contact at s: ``"edge"`` or ``"smooth"``."""
        raise NotImplementedError

    def symmetry_order(self) -> int:
        """Order k of the shape's rotational symmetry about its centroid: rotating it by
        360/k deg leaves it unchanged (1: none). Poses differing by such a rotation occupy
        the same region and cannot be told apart by any push."""
        raise NotImplementedError

    def outline(self, n: int = 200) -> Array:
        """Closed outline in the body frame, shape (m, 2), for drawing and engines."""
        raise NotImplementedError

    def radius(self) -> float:
        """Largest distance of the boundary from the centroid, m."""
        return float(np.max(np.linalg.norm(self.outline(400), axis=1)))


@dataclass(frozen=True, eq=False)
class PolygonShape(ObjectShape):
    """Convex polygon. ``vertices``: (n, 2) CCW in the body frame, ``vertices[0]`` the
    first vertex listed in the file. ``S``: (n + 1,) arc length at each vertex (S[n] = P).
    """

    vertices: Array
    kind: str = "polygon"
    area: float = field(init=False)
    perimeter: float = field(init=False)
    gyration_sq: float = field(init=False)
    S: Array = field(init=False)
    tangents: Array = field(init=False)
    normals: Array = field(init=False)
    offset: Array = field(init=False)

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices, dtype=float)
        nxt = np.roll(v, -1, axis=0)
        cr = cross2(v, nxt)
        area = 0.5 * cr.sum()
        cx = ((v[:, 0] + nxt[:, 0]) * cr).sum() / (6 * area)
        cy = ((v[:, 1] + nxt[:, 1]) * cr).sum() / (6 * area)
        c = np.array([cx, cy])
        vb = v - c
        nb = np.roll(vb, -1, axis=0)
        crb = cross2(vb, nb)
        # polar second moment about the centroid, sum over the fan of triangles
        jz = (crb * ((vb**2).sum(1) + (vb * nb).sum(1) + (nb**2).sum(1))).sum() / 12.0
        edges = nb - vb
        lengths = np.linalg.norm(edges, axis=1)
        t = edges / lengths[:, None]
        object.__setattr__(self, "vertices", vb)
        object.__setattr__(self, "offset", c)
        object.__setattr__(self, "area", float(area))
        object.__setattr__(self, "gyration_sq", float(jz / area))
        object.__setattr__(self, "perimeter", float(lengths.sum()))
        object.__setattr__(self, "S", np.concatenate([[0.0], np.cumsum(lengths)]))
        object.__setattr__(self, "tangents", t)
        object.__setattr__(self, "normals", np.stack([t[:, 1], -t[:, 0]], axis=1))

    @classmethod
    def from_listed(cls, vertices: Array, *, file: str | None = None) -> PolygonShape:
        """Validate vertices as listed in a file (either orientation) and build the shape.

        Raises :class:`ScenarioError` (key ``object.vertices``) for fewer than 3 vertices,
        zero area, repeated or collinear vertices, non-convexity or self-intersection.
        """
        key = "object.vertices"
        v = np.asarray(vertices, dtype=float)
        n = len(v)
        if n < 3:
            raise ScenarioError(f"a polygon needs at least 3 vertices, got {n}", file=file, key=key)
        nxt = np.roll(v, -1, axis=0)
        signed = 0.5 * cross2(v, nxt).sum()
        scale = float(np.max(np.abs(v - v.mean(0)))) or 1.0
        if abs(signed) <= 1e-12 * scale**2:
            raise ScenarioError("polygon has zero area", file=file, key=key)
        if signed < 0:  # clockwise: reverse, keeping vertices[0] first
            v = np.concatenate([v[:1], v[1:][::-1]])
            nxt = np.roll(v, -1, axis=0)
        edges = nxt - v
        lengths = np.linalg.norm(edges, axis=1)
        if np.any(lengths <= 1e-12 * scale):
            i = int(np.argmin(lengths))
            raise ScenarioError(f"polygon repeats vertex {i}", file=file, key=key)
        turn = cross2(edges, np.roll(edges, -1, axis=0)) / (lengths * np.roll(lengths, -1))
        if np.any(turn <= 1e-12):
            i = int((np.argmin(turn) + 1) % n)
            what = "collinear with its neighbours" if abs(turn.min()) <= 1e-12 else "a reflex vertex"
            raise ScenarioError(f"polygon is not strictly convex: vertex {i} is {what}", file=file, key=key)
        angles = np.arctan2(
            turn, (edges * np.roll(edges, -1, axis=0)).sum(1) / (lengths * np.roll(lengths, -1))
        )
        if abs(angles.sum() - 2 * math.pi) > 1e-6:
            raise ScenarioError("polygon is self-intersecting", file=file, key=key)
        return cls(vertices=v)

    def edge_of(self, s: float) -> int:
        """Index k of the edge holding s (S[k] <= s < S[k+1])."""
        return int(np.clip(np.searchsorted(self.S, s, side="right") - 1, 0, len(self.vertices) - 1))

    def point(self, s: float | Array) -> Array:
        s = np.mod(np.asarray(s, dtype=float), self.perimeter)
        k = np.clip(np.searchsorted(self.S, s, side="right") - 1, 0, len(self.vertices) - 1)
        return self.vertices[k] + (s - self.S[k])[..., None] * self.tangents[k]

    def normal(self, s: float | Array) -> Array:
        s = np.mod(np.asarray(s, dtype=float), self.perimeter)
        k = np.clip(np.searchsorted(self.S, s, side="right") - 1, 0, len(self.vertices) - 1)
        return self.normals[k]

    def curvature(self, s: float | Array) -> Array:
        return np.zeros_like(np.asarray(s, dtype=float))

    def s_of_point(self, p: Array) -> Array:
        p = np.asarray(p, dtype=float)
        rel = p[..., None, :] - self.vertices  # (..., n, 2)
        lengths = np.diff(self.S)
        tau = np.clip((rel * self.tangents).sum(-1), 0.0, lengths)
        foot = self.vertices + tau[..., None] * self.tangents
        dist = np.linalg.norm(p[..., None, :] - foot, axis=-1)
        k = np.argmin(dist, axis=-1)
        s = self.S[k] + np.take_along_axis(tau, k[..., None], axis=-1)[..., 0]
        return np.mod(s, self.perimeter)

    def mode_at(self, s: float) -> str:
        return "edge"

    def symmetry_order(self) -> int:
        n = len(self.vertices)
        tol = 1e-9 * self.radius()
        for k in range(n, 1, -1):
            if n % k:
                continue
            turned = self.vertices @ rot(2 * math.pi / k).T
            dist = np.linalg.norm(turned[:, None, :] - self.vertices[None, :, :], axis=-1)
            if np.all(dist.min(axis=1) <= tol):
                return k
        return 1

    def outline(self, n: int = 200) -> Array:
        return np.vstack([self.vertices, self.vertices[:1]])

    def radius(self) -> float:
        return float(np.max(np.linalg.norm(self.vertices, axis=1)))


@dataclass(frozen=True, eq=False)
class EllipseShape(ObjectShape):
    """Ellipse with semi-axes ``a`` (body x) and ``b`` (body y), centred at the origin.

    The boundary is beta(t) = (a cos t, b sin t); ``s`` is its arc length from (a, 0).
    """

    a: float
    b: float
    kind: str = "ellipse"
    area: float = field(init=False)
    perimeter: float = field(init=False)
    gyration_sq: float = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "area", math.pi * self.a * self.b)
        object.__setattr__(self, "gyration_sq", (self.a**2 + self.b**2) / 4.0)
        object.__setattr__(self, "perimeter", float(self.arc_length(2 * math.pi)))

    def arc_length(self, t: float | Array) -> Array:
        """Arc length s(t) from (a, 0) to parametric angle t (rad), any real t."""
        from scipy import special  # imported here: most runs never need it

        t = np.asarray(t, dtype=float)
        a, b = self.a, self.b
        if a >= b:
            m = 1.0 - (b / a) ** 2
            return a * (special.ellipeinc(t - math.pi / 2, m) + special.ellipe(m))
        m = 1.0 - (a / b) ** 2
        return b * special.ellipeinc(t, m)

    def param_of_s(self, s: float | Array) -> Array:
        """Parametric angle t in [0, 2 pi) of arc length s (Newton on s(t), to 1e-15)."""
        s = np.mod(np.asarray(s, dtype=float), self.perimeter)
        t = 2 * math.pi * s / self.perimeter
        for _ in range(60):
            ds = np.hypot(self.a * np.sin(t), self.b * np.cos(t))
            step = (self.arc_length(t) - s) / ds
            t = t - step
            if np.all(np.abs(step) < 1e-15):
                break
        return t

    def point(self, s: float | Array) -> Array:
        t = self.param_of_s(s)
        return np.stack([self.a * np.cos(t), self.b * np.sin(t)], axis=-1)

    def normal(self, s: float | Array) -> Array:
        t = self.param_of_s(s)
        n = np.stack([self.b * np.cos(t), self.a * np.sin(t)], axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def curvature(self, s: float | Array) -> Array:
        t = self.param_of_s(s)
        return self.a * self.b / np.hypot(self.a * np.sin(t), self.b * np.cos(t)) ** 3

    def s_of_point(self, p: Array) -> Array:
        p = np.asarray(p, dtype=float)
        # nearest boundary point: a few Newton steps on the parametric angle
        t = np.arctan2(p[..., 1] / self.b, p[..., 0] / self.a)
        for _ in range(30):
            c, s_ = np.cos(t), np.sin(t)
            d = np.stack([-self.a * s_, self.b * c], axis=-1)
            r = np.stack([self.a * c, self.b * s_], axis=-1) - p
            f = (r * d).sum(-1)
            fp = (d * d).sum(-1) + (r * np.stack([-self.a * c, -self.b * s_], axis=-1)).sum(-1)
            t = t - f / fp
        return np.mod(self.arc_length(np.mod(t, 2 * math.pi)), self.perimeter)

    def mode_at(self, s: float) -> str:
        return "smooth"

    def symmetry_order(self) -> int:
        # a circle is symmetric under every rotation; 360 stands for "any"
        return 360 if abs(self.a - self.b) <= 1e-12 * max(self.a, self.b) else 2

    def outline(self, n: int = 200) -> Array:
        t = np.linspace(0, 2 * math.pi, n + 1)
        return np.stack([self.a * np.cos(t), self.b * np.sin(t)], axis=1)

    def radius(self) -> float:
        return max(self.a, self.b)


# ---------------------------------------------------------------------------------------
# Fingers
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Finger:
    """A translating finger; ``angle`` (rad) rotates its frame. Points are relative to its origin."""

    angle: float = 0.0
    kind: str = "finger"

    @property
    def frame(self) -> Array:
        """R(angle), shape (2, 2): finger frame to world."""
        return rot(self.angle)

    def u_internal(self, u_file: float | Array) -> Array:
        """Convert u from file units (deg; m for a line) to internal units (rad; m)."""
        return np.radians(u_file)

    def u_external(self, u: float | Array) -> Array:
        """Convert u from internal units to file units."""
        return np.degrees(u)

    def local_point(self, u: Array) -> Array:
        raise NotImplementedError

    def local_normal(self, u: Array) -> Array:
        raise NotImplementedError

    def local_u_of_point(self, p: Array) -> Array:
        raise NotImplementedError

    def point(self, u: float | Array) -> Array:
        """alpha(u) in world axes relative to the finger origin, shape (..., 2); u internal."""
        return self.local_point(np.asarray(u, dtype=float)) @ self.frame.T

    def normal(self, u: float | Array) -> Array:
        """Outward unit normal at u in world axes, shape (..., 2)."""
        return self.local_normal(np.asarray(u, dtype=float)) @ self.frame.T

    def u_of_point(self, p: Array) -> Array:
        """Internal u of a contact point p (world axes, relative to the finger origin)."""
        return self.local_u_of_point(np.asarray(p, dtype=float) @ self.frame)


@dataclass(frozen=True, eq=False)
class DiscFinger(Finger):
    """Disc of ``radius`` r (m): alpha(u) = r (cos u, sin u)."""

    radius: float = 0.01
    kind: str = "disc"

    def local_point(self, u: Array) -> Array:
        return self.radius * np.stack([np.cos(u), np.sin(u)], axis=-1)

    def local_normal(self, u: Array) -> Array:
        return np.stack([np.cos(u), np.sin(u)], axis=-1)

    def local_u_of_point(self, p: Array) -> Array:
        return np.arctan2(p[..., 1], p[..., 0])


@dataclass(frozen=True, eq=False)
class EllipseFinger(Finger):
    """Ellipse finger: alpha(u) = (a cos u, b sin u), u the parametric angle."""

    a: float = 0.02
    b: float = 0.01
    kind: str = "ellipse"

    def local_point(self, u: Array) -> Array:
        return np.stack([self.a * np.cos(u), self.b * np.sin(u)], axis=-1)

    def local_normal(self, u: Array) -> Array:
        n = np.stack([self.b * np.cos(u), self.a * np.sin(u)], axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def local_u_of_point(self, p: Array) -> Array:
        return np.arctan2(p[..., 1] / self.b, p[..., 0] / self.a)


@dataclass(frozen=True, eq=False)
class LineFinger(Finger):
    """Flat finger of ``length`` L: alpha(u) = (u, 0), pushing with its +y side."""

    length: float = 0.1
    kind: str = "line"

    def u_internal(self, u_file: float | Array) -> Array:
        return np.asarray(u_file, dtype=float)

    def u_external(self, u: float | Array) -> Array:
        return np.asarray(u, dtype=float)

    def local_point(self, u: Array) -> Array:
        return np.stack([u, np.zeros_like(u)], axis=-1)

    def local_normal(self, u: Array) -> Array:
        return np.stack([np.zeros_like(u), np.ones_like(u)], axis=-1)

    def local_u_of_point(self, p: Array) -> Array:
        return p[..., 0]


# ---------------------------------------------------------------------------------------
# Construction and validation
# ---------------------------------------------------------------------------------------


def make_object(spec, *, file: str | None = None) -> ObjectShape:  # spec: ObjectSpec
    """Build the object shape of a scenario's ``[object]`` table."""
    if spec.shape == "polygon":
        return PolygonShape.from_listed(np.asarray(spec.vertices), file=file)
    a, b = spec.semi_axes
    return EllipseShape(a=a, b=b)


def make_finger(spec) -> Finger:  # spec: FingerSpec
    """Build the finger of a scenario's ``[finger]`` table."""
    ang = math.radians(spec.angle)
    if spec.shape == "disc":
        return DiscFinger(angle=ang, radius=spec.radius)
    if spec.shape == "ellipse":
        a, b = spec.semi_axes
        return EllipseFinger(angle=ang, a=a, b=b)
    return LineFinger(angle=ang, length=spec.length)


def initial_pose(finger: Finger, obj: ObjectShape, s0: float, u0: float) -> tuple[float, float, float]:
    """Object pose (x, y, theta) in (m, m, rad) touching the finger at rest at the origin.

    ``u0`` is in internal units. The finger's outward normal at u0 is opposite the object's
    outward normal at s0, and alpha(u0) = x + R(theta) beta(s0).
    """
    nf = finger.normal(u0)
    nb = obj.normal(s0)
    theta = math.atan2(-nf[1], -nf[0]) - math.atan2(nb[1], nb[0])
    theta = math.remainder(theta, 2 * math.pi)
    x = finger.point(u0) - rot(theta) @ obj.point(s0)
    return float(x[0]), float(x[1]), theta


def validate_geometry(scenario, key_hint: str | None = None) -> None:
    """Check a scenario's geometry; raise :class:`ScenarioError` naming file and key.

    ``key_hint`` replaces ``start.s0`` in messages when the value came from a sweep.
    """
    file = scenario.source
    obj = make_object(scenario.object, file=file)
    finger = make_finger(scenario.finger)
    if finger.kind == "line" and obj.kind == "polygon":
        raise ScenarioError(
            "a line finger against a polygon makes edge-to-edge contact, which is not modelled",
            file=file,
            key="finger.shape",
        )
    s_key = key_hint if key_hint and scenario.sweep and scenario.sweep.parameter == "start.s0" else "start.s0"
    u_key = key_hint if key_hint and scenario.sweep and scenario.sweep.parameter == "start.u0" else "start.u0"
    s0 = scenario.start.s0
    if not 0.0 <= s0 < obj.perimeter:
        raise ScenarioError(
            f"s0 = {s0} is outside the boundary [0, {obj.perimeter:.6g})", file=file, key=s_key
        )
    if isinstance(obj, PolygonShape) and np.any(np.abs(obj.S - s0) <= 1e-12 * obj.perimeter):
        k = int(np.argmin(np.abs(obj.S - s0))) % len(obj.vertices)
        raise ScenarioError(
            f"s0 = {s0} lies exactly on vertex {k}, where the contact normal is undefined",
            file=file,
            key=s_key,
        )
    u0 = float(finger.u_internal(scenario.start.u0))
    if isinstance(finger, LineFinger) and not abs(u0) < finger.length / 2:
        raise ScenarioError(
            f"u0 = {scenario.start.u0} m is off the line finger (half-length {finger.length / 2:g} m)",
            file=file,
            key=u_key,
        )
    acc = np.asarray(scenario.motion[0].acceleration)
    push = float(acc @ finger.normal(u0))
    if push <= 1e-12 * max(1.0, math.hypot(*acc)):  # hypot: no overflow warning at 1e300
        key = "motion.segments[0].acceleration" if len(scenario.motion) > 1 else "motion.acceleration"
        raise ScenarioError(
            "the finger's initial acceleration does not press into the object at u0 "
            f"(component along the contact normal {push:.3g} m/s^2): they cannot touch",
            file=file,
            key=key,
        )
