"""An independent oracle for the pushing dynamics: reduced coordinates and d'Alembert.

The project's analytic backend integrates the paper's maximal-coordinate equations (7),
(8), (10), (13)-(15). This module derives the same motion another way, to test it.

Formulation
-----------
A contact with a frictionless finger leaves the object two degrees of freedom. Each contact
*mode* is a chart q = (theta, xi) with an explicit map from q to the position of the
object's centroid relative to the finger origin,

    x = c_f(t) + G(q),

built so that every q satisfies the contact constraints (touching points coincide, normals
opposite) identically. Then xdot = v_f + A qdot and xddot = a_f + A qddot + h with
A = dG/dq (2 x 2) and h = qdot^T (d^2 G / dq^2) qdot. The contact force does no work on the
virtual displacements (dx, dtheta) = (A dq, e1 . dq), so d'Alembert's principle per unit
mass reads

    (A^T A + eta^2 e1 e1^T) qddot = A^T (F - a_f - h) + e1 tau,

F and tau the support friction force and torque per unit mass. The normal contact force per
unit mass is lambda = d . (xddot - F), d the object's inward normal (the finger's outward
normal). A and h are computed exactly (to rounding) by forward-mode Taylor arithmetic
(:class:`Jet`) on the chart map; nothing here comes from ``pushpose.analytic`` except the
friction integrals (``friction_integrals``) the brief asks us to share.

Charts (Rf the finger frame, R = R(theta), E = diag(a^2, b^2) of an ellipse):

* ``EdgeChart`` (polygon edge k, any smooth finger): xi = sigma in [0, L_k] along the edge,
  G = Rf p_f(m) - R (e0 + sigma t), m = -Rf^T R n the finger-frame normal the finger must
  show, p_f(m) the finger point with outward normal m (disc r m/|m|, ellipse
  E m / sqrt(m^T E m)). This is the notes' w = e0 + sigma t + r n for a disc.
* ``VertexChart`` (polygon vertex k on the finger): xi = u, G = Rf alpha(u) - R v_k.
* ``SmoothChart`` (ellipse object, disc or ellipse finger): xi = t the object's parametric
  angle, G = Rf p_f(-Rf^T R nb(t)) - R beta(t), nb(t) = (b cos t, a sin t).
* ``LineChart`` (ellipse object, line finger): the normal is fixed, so theta fixes the
  object's point; xi = u, G = Rf (u, 0) - R beta_o(m_b), m_b = -R^T Rf (0, 1).

Switches (scipy events, ``direction=-1``): edge -> vertex when sigma leaves [0, L]; vertex
-> edge when the object's contact normal seen in the body frame, -R^T n_f(u), leaves the
vertex's normal cone (between the normals of its two edges); contact lost when lambda <= 0;
a line finger's end reached. At a switch the physical state (x, xdot, theta, thetadot) is
continuous: the new xi follows from the geometry and xidot from A_new qdot_new = xdot - v_f
(least squares on the xi column; the residual is checked). For a disc leaving an edge end
this gives phidot = thetadot + sigmadot / r, the rate of the world angle of (centre - vertex).

Start from rest: the initial qddot minimises Gauss's

    Psi(z) = 1/2 z^T M z + (A z) . a_f + (mu g / Area) Phi(a_b(z), z_theta),

a_b = R^T (a_f + A z) the body-frame acceleration of the centroid and Phi = int |a_p| dA of
the acceleration field; grad Psi = 0 is exactly the reduced dynamics with friction opposing
the acceleration field. The minimiser (BFGS, then polished by a root solve of grad Psi)
seeds the integration at t = delta with qdot = z delta, q = q0 + z delta^2 / 2.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp
from scipy.optimize import minimize, root

from pushpose.geometry import (
    DiscFinger,
    EllipseFinger,
    EllipseShape,
    Finger,
    LineFinger,
    ObjectShape,
    PolygonShape,
    initial_pose,
    make_finger,
    make_object,
)
from pushpose.motion import FingerMotion

__all__ = [
    "Jet",
    "OracleSystem",
    "brute_force_friction_integrals",
    "oracle_initial_accelerations",
    "oracle_push",
]

Array = NDArray[np.float64]

# ---------------------------------------------------------------------------------------
# Friction integrals: the project's, or (before it lands) a brute-force area rule
# ---------------------------------------------------------------------------------------


def brute_force_friction_integrals(
    shape: ObjectShape, vb: Array, omega: float, n: int = 24
) -> tuple[Array, float, float]:
    """(int v^ dA, int p x v^ dA, int |v| dA) by a plain area rule (body frame).

    A midpoint-of-Gauss rule on a fine grid: slow and only ~1e-6 accurate when the rotation
    centre lies inside the body, but independent of the project's code. Used as a stand-in
    and to cross-check ``friction_integrals``.
    """
    pts, w = _area_rule(shape, n)
    v = np.asarray(vb, float)[None, :] + omega * np.stack([-pts[:, 1], pts[:, 0]], axis=1)
    sp = np.linalg.norm(v, axis=1)
    ok = sp > 0
    vh = np.zeros_like(v)
    vh[ok] = v[ok] / sp[ok, None]
    f = (w[:, None] * vh).sum(0)
    tq = float((w * (pts[:, 0] * vh[:, 1] - pts[:, 1] * vh[:, 0])).sum())
    return f, tq, float((w * sp).sum())


_AREA_RULES: dict[tuple[int, int], tuple[Array, Array]] = {}


def _area_rule(shape: ObjectShape, n: int) -> tuple[Array, Array]:
    key = (id(shape), n)
    if key in _AREA_RULES:
        return _AREA_RULES[key]
    gx, gw = np.polynomial.legendre.leggauss(4)
    gx, gw = 0.5 * (gx + 1), 0.5 * gw
    if isinstance(shape, PolygonShape):
        pts, wts = [], []
        # fan triangle (0, A, B) = image of the unit square under (s, t) -> s((1-t) A + t B)
        edges = np.linspace(0, 1, n + 1)
        loc = (edges[:-1, None] + np.outer(np.diff(edges), gx)).ravel()
        lw = (np.diff(edges)[:, None] * gw[None, :]).ravel()
        s, t = np.meshgrid(loc, loc, indexing="ij")
        ww = np.outer(lw, lw)
        v = shape.vertices
        for a_vec, b_vec in zip(v, np.roll(v, -1, axis=0), strict=True):
            det = a_vec[0] * b_vec[1] - a_vec[1] * b_vec[0]
            p = s[..., None] * ((1 - t)[..., None] * a_vec + t[..., None] * b_vec)
            pts.append(p.reshape(-1, 2))
            wts.append((ww * s * det).ravel())
        out = (np.vstack(pts), np.concatenate(wts))
    elif isinstance(shape, EllipseShape):
        edges = np.linspace(0, 1, n + 1)
        r = (edges[:-1, None] + np.outer(np.diff(edges), gx)).ravel()
        rw = (np.diff(edges)[:, None] * gw[None, :]).ravel()
        m = 16 * n
        ph = (np.arange(m) + 0.5) * 2 * math.pi / m
        rr, pp = np.meshgrid(r, ph, indexing="ij")
        p = np.stack([shape.a * rr * np.cos(pp), shape.b * rr * np.sin(pp)], axis=-1)
        w = (rw[:, None] * rr) * (2 * math.pi / m) * shape.a * shape.b
        out = (p.reshape(-1, 2), w.ravel())
    else:
        raise TypeError(type(shape).__name__)
    _AREA_RULES[key] = out
    return out


def _project_friction(shape: ObjectShape) -> Callable[[Array, float], tuple[Array, float, float]]:
    """``(vb, omega) -> (Fint, Tint, Phi)`` from ``pushpose.analytic.friction`` (shared)."""
    from pushpose.analytic import friction as fr

    data = fr.friction_data(shape) if hasattr(fr, "friction_data") else shape
    return lambda vb, om: fr.friction_integrals(data, vb, om)


# ---------------------------------------------------------------------------------------
# Forward-mode Taylor arithmetic (value, first and second coefficients along k directions)
# ---------------------------------------------------------------------------------------


class Jet:
    """Truncated Taylor series along k independent directions.

    Along direction j the number is ``c0 + c1[j] e + c2[j] e^2 + O(e^3)``. With directions
    e_theta, e_xi and qdot, the chart map gives G (c0), A (c1 of the first two) and
    h = 2 c2 of the third: all exact to rounding.
    """

    __slots__ = ("c0", "c1", "c2")

    def __init__(self, c0: float, c1: Array, c2: Array):
        self.c0 = c0
        self.c1 = c1
        self.c2 = c2

    @staticmethod
    def const(x: float, k: int) -> Jet:
        return Jet(float(x), np.zeros(k), np.zeros(k))

    def _lift(self, o: Any) -> Jet:
        return o if isinstance(o, Jet) else Jet(float(o), np.zeros_like(self.c1), np.zeros_like(self.c1))

    def __add__(self, o: Any) -> Jet:
        if isinstance(o, Jet):
            return Jet(self.c0 + o.c0, self.c1 + o.c1, self.c2 + o.c2)
        return Jet(self.c0 + o, self.c1, self.c2)

    __radd__ = __add__

    def __neg__(self) -> Jet:
        return Jet(-self.c0, -self.c1, -self.c2)

    def __sub__(self, o: Any) -> Jet:
        return self + (-o)

    def __rsub__(self, o: Any) -> Jet:
        return (-self) + o

    def __mul__(self, o: Any) -> Jet:
        if isinstance(o, Jet):
            return Jet(
                self.c0 * o.c0,
                self.c0 * o.c1 + self.c1 * o.c0,
                self.c0 * o.c2 + self.c1 * o.c1 + self.c2 * o.c0,
            )
        return Jet(self.c0 * o, self.c1 * o, self.c2 * o)

    __rmul__ = __mul__

    def __truediv__(self, o: Any) -> Jet:
        if not isinstance(o, Jet):
            return self * (1.0 / o)
        q0 = self.c0 / o.c0
        q1 = (self.c1 - q0 * o.c1) / o.c0
        q2 = (self.c2 - q0 * o.c2 - q1 * o.c1) / o.c0
        return Jet(q0, q1, q2)

    def __rtruediv__(self, o: Any) -> Jet:
        return self._lift(o) / self

    def sqrt(self) -> Jet:
        r0 = math.sqrt(self.c0)
        r1 = self.c1 / (2 * r0)
        r2 = (self.c2 - r1 * r1) / (2 * r0)
        return Jet(r0, r1, r2)

    def sin(self) -> Jet:
        s, c = math.sin(self.c0), math.cos(self.c0)
        return Jet(s, c * self.c1, c * self.c2 - 0.5 * s * self.c1 * self.c1)

    def cos(self) -> Jet:
        s, c = math.sin(self.c0), math.cos(self.c0)
        return Jet(c, -s * self.c1, -s * self.c2 - 0.5 * c * self.c1 * self.c1)


def _sin(x: Any) -> Any:
    return x.sin() if isinstance(x, Jet) else math.sin(x)


def _cos(x: Any) -> Any:
    return x.cos() if isinstance(x, Jet) else math.cos(x)


def _sqrt(x: Any) -> Any:
    return x.sqrt() if isinstance(x, Jet) else math.sqrt(x)


def _val(x: Any) -> float:
    return x.c0 if isinstance(x, Jet) else float(x)


def _rot_apply(th: Any, v: tuple[Any, Any]) -> tuple[Any, Any]:
    """R(th) v, th and v possibly Jets."""
    c, s = _cos(th), _sin(th)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1])


def _rot_apply_T(th: Any, v: tuple[Any, Any]) -> tuple[Any, Any]:
    """R(th)^T v."""
    c, s = _cos(th), _sin(th)
    return (c * v[0] + s * v[1], -s * v[0] + c * v[1])


# ---------------------------------------------------------------------------------------
# Finger geometry in its own frame (possibly on Jets)
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _FingerGeom:
    finger: Finger
    cf: float = field(init=False)
    sf: float = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "cf", math.cos(self.finger.angle))
        object.__setattr__(self, "sf", math.sin(self.finger.angle))

    def to_world(self, v: tuple[Any, Any]) -> tuple[Any, Any]:
        return (self.cf * v[0] - self.sf * v[1], self.sf * v[0] + self.cf * v[1])

    def to_local(self, v: tuple[Any, Any]) -> tuple[Any, Any]:
        return (self.cf * v[0] + self.sf * v[1], -self.sf * v[0] + self.cf * v[1])

    def support(self, m: tuple[Any, Any]) -> tuple[Any, Any]:
        """Local point of a smooth convex finger whose outward normal is along m (any length)."""
        f = self.finger
        if isinstance(f, DiscFinger):
            nm = _sqrt(m[0] * m[0] + m[1] * m[1])
            return (f.radius * m[0] / nm, f.radius * m[1] / nm)
        if isinstance(f, EllipseFinger):
            a2, b2 = f.a * f.a, f.b * f.b
            d = _sqrt(a2 * m[0] * m[0] + b2 * m[1] * m[1])
            return (a2 * m[0] / d, b2 * m[1] / d)
        raise TypeError(f"no support map for a {f.kind} finger")

    def alpha(self, u: Any) -> tuple[Any, Any]:
        """Local boundary point alpha(u)."""
        f = self.finger
        if isinstance(f, DiscFinger):
            return (f.radius * _cos(u), f.radius * _sin(u))
        if isinstance(f, EllipseFinger):
            return (f.a * _cos(u), f.b * _sin(u))
        if isinstance(f, LineFinger):
            return (u, 0.0 * u)
        raise TypeError(f.kind)

    def u_of_local(self, p: Array) -> float:
        return float(self.finger.local_u_of_point(np.asarray(p, float)))

    def normal_world(self, u: float) -> Array:
        return np.asarray(self.finger.normal(u), float)


def _ellipse_point_of_normal(a: float, b: float, m: tuple[Any, Any]) -> tuple[Any, Any]:
    """Point of the ellipse (a, b) whose outward normal is along m."""
    a2, b2 = a * a, b * b
    d = _sqrt(a2 * m[0] * m[0] + b2 * m[1] * m[1])
    return (a2 * m[0] / d, b2 * m[1] / d)


def _cross(a: Array, b: Array) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


# ---------------------------------------------------------------------------------------
# Charts (contact modes)
# ---------------------------------------------------------------------------------------


@dataclass
class _EventSpec:
    """A mode-leaving condition g(theta, xi) > 0 inside the mode; ``target`` the next chart."""

    g: Callable[[float, float], float]
    kind: str
    target: Callable[[], Chart] | None
    detail: str = ""


class Chart:
    """A contact mode: q = (theta, xi) -> G(q) with the constraints satisfied identically."""

    mode: str = "?"

    def __init__(self, obj: ObjectShape, fg: _FingerGeom):
        self.obj = obj
        self.fg = fg

    def G(self, th: Any, xi: Any) -> tuple[Any, Any]:
        raise NotImplementedError

    def kinematics(self, th: float, xi: float, thd: float, xid: float) -> tuple[Array, Array, Array]:
        """(G (2,), A (2, 2), h (2,)) at q = (th, xi), qdot = (thd, xid)."""
        tj = Jet(th, np.array([1.0, 0.0, thd]), np.zeros(3))
        xj = Jet(xi, np.array([0.0, 1.0, xid]), np.zeros(3))
        gx, gy = self.G(tj, xj)
        g = np.array([gx.c0, gy.c0])
        A = np.array([[gx.c1[0], gx.c1[1]], [gy.c1[0], gy.c1[1]]])
        h = 2.0 * np.array([gx.c2[2], gy.c2[2]])
        return g, A, h

    def G0(self, th: float, xi: float) -> Array:
        gx, gy = self.G(th, xi)
        return np.array([float(gx), float(gy)])

    # numeric readouts -------------------------------------------------------------------
    def finger_normal(self, th: float, xi: float) -> Array:
        """Finger's outward unit normal at the contact, world axes (the object's inward normal)."""
        raise NotImplementedError

    def u(self, th: float, xi: float) -> float:
        """Contact on the finger, internal units."""
        raise NotImplementedError

    def s(self, th: float, xi: float) -> float:
        """Contact on the object boundary, arc length in [0, perimeter)."""
        raise NotImplementedError

    def events(self) -> list[_EventSpec]:
        return []

    def xi_from_state(self, th: float, xrel: Array, u_hint: float) -> float:
        """This chart's xi for a physical configuration (xrel = x - c_f) on its boundary."""
        raise NotImplementedError

    def label(self) -> str:
        return self.mode


class EdgeChart(Chart):
    """A polygon edge k on a smooth finger; xi = sigma, the distance from vertex k."""

    mode = "edge"

    def __init__(self, obj: PolygonShape, fg: _FingerGeom, k: int):
        super().__init__(obj, fg)
        self.k = k
        self.e0 = obj.vertices[k]
        self.t = obj.tangents[k]
        self.n = obj.normals[k]
        self.L = float(obj.S[k + 1] - obj.S[k])

    def _m_local(self, th: Any) -> tuple[Any, Any]:
        nw = _rot_apply(th, (self.n[0], self.n[1]))
        return self.fg.to_local((-nw[0], -nw[1]))

    def G(self, th: Any, xi: Any) -> tuple[Any, Any]:
        pf = self.fg.to_world(self.fg.support(self._m_local(th)))
        w = (self.e0[0] + xi * self.t[0], self.e0[1] + xi * self.t[1])
        rw = _rot_apply(th, w)
        return (pf[0] - rw[0], pf[1] - rw[1])

    def finger_normal(self, th: float, xi: float) -> Array:
        return -np.array(_rot_apply(th, (self.n[0], self.n[1])))

    def u(self, th: float, xi: float) -> float:
        m = self._m_local(th)
        return self.fg.u_of_local(np.array(self.fg.support(m)))

    def s(self, th: float, xi: float) -> float:
        return float(np.mod(self.obj.S[self.k] + xi, self.obj.perimeter))

    def events(self) -> list[_EventSpec]:
        n = len(self.obj.vertices)
        k = self.k
        return [
            _EventSpec(
                lambda th, xi: xi,
                "edge_to_vertex",
                lambda: VertexChart(self.obj, self.fg, k),
                f"edge {k} -> vertex {k}",
            ),
            _EventSpec(
                lambda th, xi: self.L - xi,
                "edge_to_vertex",
                lambda: VertexChart(self.obj, self.fg, (k + 1) % n),
                f"edge {k} -> vertex {(k + 1) % n}",
            ),
        ]

    def xi_from_state(self, th: float, xrel: Array, u_hint: float) -> float:
        # contact point on the finger (world, rel. finger origin), into the body frame
        pf = np.array(self.fg.to_world(self.fg.support(self._m_local(th))))
        pb = np.array(_rot_apply_T(th, tuple(pf - xrel)))
        return float((pb - self.e0) @ self.t)


class VertexChart(Chart):
    """Polygon vertex k sliding on the finger; xi = u, the finger parameter (rad)."""

    mode = "vertex"

    def __init__(self, obj: PolygonShape, fg: _FingerGeom, k: int):
        super().__init__(obj, fg)
        self.k = k
        self.v = obj.vertices[k]
        n = len(obj.vertices)
        self.n_prev = obj.normals[(k - 1) % n]
        self.n_next = obj.normals[k]

    def G(self, th: Any, xi: Any) -> tuple[Any, Any]:
        pf = self.fg.to_world(self.fg.alpha(xi))
        rv = _rot_apply(th, (self.v[0], self.v[1]))
        return (pf[0] - rv[0], pf[1] - rv[1])

    def finger_normal(self, th: float, xi: float) -> Array:
        return self.fg.normal_world(xi)

    def body_normal(self, th: float, xi: float) -> Array:
        """The object's contact normal implied by the finger, -R^T n_f, body frame."""
        nf = self.finger_normal(th, xi)
        return -np.array(_rot_apply_T(th, (nf[0], nf[1])))

    def u(self, th: float, xi: float) -> float:
        return float(xi)

    def s(self, th: float, xi: float) -> float:
        return float(np.mod(self.obj.S[self.k], self.obj.perimeter))

    def events(self) -> list[_EventSpec]:
        n = len(self.obj.vertices)
        k = self.k
        return [
            _EventSpec(
                lambda th, xi: _cross(self.n_prev, self.body_normal(th, xi)),
                "vertex_to_edge",
                lambda: EdgeChart(self.obj, self.fg, (k - 1) % n),
                f"vertex {k} -> edge {(k - 1) % n}",
            ),
            _EventSpec(
                lambda th, xi: _cross(self.body_normal(th, xi), self.n_next),
                "vertex_to_edge",
                lambda: EdgeChart(self.obj, self.fg, k),
                f"vertex {k} -> edge {k}",
            ),
        ]

    def xi_from_state(self, th: float, xrel: Array, u_hint: float) -> float:
        # the vertex in world axes relative to the finger origin, on the finger boundary
        pv = xrel + np.array(_rot_apply(th, (self.v[0], self.v[1])))
        u = float(self.fg.finger.u_of_point(pv))
        return u_hint + math.remainder(u - u_hint, 2 * math.pi)


class SmoothChart(Chart):
    """Ellipse object on a disc or ellipse finger; xi = the object's parametric angle."""

    mode = "smooth"

    def __init__(self, obj: EllipseShape, fg: _FingerGeom):
        super().__init__(obj, fg)
        self.a, self.b = obj.a, obj.b

    def _m_local(self, th: Any, xi: Any) -> tuple[Any, Any]:
        nb = (self.b * _cos(xi), self.a * _sin(xi))
        nw = _rot_apply(th, nb)
        return self.fg.to_local((-nw[0], -nw[1]))

    def G(self, th: Any, xi: Any) -> tuple[Any, Any]:
        pf = self.fg.to_world(self.fg.support(self._m_local(th, xi)))
        beta = (self.a * _cos(xi), self.b * _sin(xi))
        rb = _rot_apply(th, beta)
        return (pf[0] - rb[0], pf[1] - rb[1])

    def finger_normal(self, th: float, xi: float) -> Array:
        m = np.array(self.fg.to_world(self._m_local(th, xi)))
        return m / np.linalg.norm(m)

    def u(self, th: float, xi: float) -> float:
        return self.fg.u_of_local(np.array(self.fg.support(self._m_local(th, xi))))

    def s(self, th: float, xi: float) -> float:
        return float(np.mod(self.obj.arc_length(xi), self.obj.perimeter))


class LineChart(Chart):
    """Ellipse object on a line finger; xi = u, the distance along the line (m)."""

    mode = "smooth"

    def __init__(self, obj: EllipseShape, fg: _FingerGeom):
        super().__init__(obj, fg)
        self.a, self.b = obj.a, obj.b
        self.half = fg.finger.length / 2
        self.nf = np.array(fg.to_world((0.0, 1.0)))

    def _beta(self, th: Any) -> tuple[Any, Any]:
        mb = _rot_apply_T(th, (-self.nf[0], -self.nf[1]))
        return _ellipse_point_of_normal(self.a, self.b, mb)

    def G(self, th: Any, xi: Any) -> tuple[Any, Any]:
        pf = self.fg.to_world(self.fg.alpha(xi))
        rb = _rot_apply(th, self._beta(th))
        return (pf[0] - rb[0], pf[1] - rb[1])

    def finger_normal(self, th: float, xi: float) -> Array:
        return self.nf.copy()

    def u(self, th: float, xi: float) -> float:
        return float(xi)

    def s(self, th: float, xi: float) -> float:
        bx, by = self._beta(th)
        t = math.atan2(by / self.b, bx / self.a)
        return float(np.mod(self.obj.arc_length(np.mod(t, 2 * math.pi)), self.obj.perimeter))

    def events(self) -> list[_EventSpec]:
        return [
            _EventSpec(lambda th, xi: self.half - xi, "off_finger_end", None, "u = +L/2"),
            _EventSpec(lambda th, xi: self.half + xi, "off_finger_end", None, "u = -L/2"),
        ]


# ---------------------------------------------------------------------------------------
# The system: dynamics in a chart
# ---------------------------------------------------------------------------------------


@dataclass
class _Dyn:
    """Everything at one (t, state): kinematics, friction, accelerations, contact force."""

    A: Array
    h: Array
    M: Array
    xdot: Array
    F: Array
    tau: float
    qdd: Array
    xdd: Array
    lam: float
    nf: Array
    phi_rate: float


class OracleSystem:
    """One scenario's geometry, finger motion and friction, for the reduced dynamics."""

    def __init__(self, scenario, friction: Callable | None = None):
        if scenario.contact.mu != 0.0:
            raise NotImplementedError("the oracle models frictionless finger contact only")
        self.scenario = scenario
        self.obj = make_object(scenario.object)
        self.finger = make_finger(scenario.finger)
        self.fg = _FingerGeom(self.finger)
        self.motion = FingerMotion.from_segments(scenario.motion)
        self.eta2 = float(self.obj.gyration_sq)
        self.k_fric = scenario.plane.mu * scenario.plane.g / self.obj.area
        self.fric = friction if friction is not None else _project_friction(self.obj)
        self.u0 = float(self.finger.u_internal(scenario.start.u0))
        x0, y0, th0 = initial_pose(self.finger, self.obj, scenario.start.s0, self.u0)
        self.pose0 = np.array([x0, y0, th0])
        self.chart0, self.xi0 = self._initial_chart()

    def _initial_chart(self) -> tuple[Chart, float]:
        s0 = self.scenario.start.s0
        if isinstance(self.obj, PolygonShape):
            k = self.obj.edge_of(s0)
            return EdgeChart(self.obj, self.fg, k), float(s0 - self.obj.S[k])
        if isinstance(self.finger, LineFinger):
            return LineChart(self.obj, self.fg), self.u0
        return SmoothChart(self.obj, self.fg), float(self.obj.param_of_s(s0))

    # friction ---------------------------------------------------------------------------
    def friction(self, th: float, xdot: Array, omega: float) -> tuple[Array, float, float]:
        """(F world per unit mass, tau per unit mass, dissipation rate per unit mass)."""
        if self.k_fric == 0.0:
            return np.zeros(2), 0.0, 0.0
        vb = np.array(_rot_apply_T(th, (xdot[0], xdot[1])))
        fint, tint, phi = self.fric(vb, omega)
        F = -self.k_fric * np.array(_rot_apply(th, (fint[0], fint[1])))
        return F, -self.k_fric * float(tint), self.k_fric * float(phi)

    def dynamics(self, chart: Chart, t: float, y: Array, af: Array) -> _Dyn:
        th, xi, thd, xid = y[:4]
        _, A, h = chart.kinematics(th, xi, thd, xid)
        qd = np.array([thd, xid])
        xdot = self.motion.velocity(t) + A @ qd
        F, tau, phi_rate = self.friction(th, xdot, thd)
        M = A.T @ A
        M[0, 0] += self.eta2
        rhs = A.T @ (F - af - h)
        rhs[0] += tau
        qdd = np.linalg.solve(M, rhs)
        xdd = af + A @ qdd + h
        nf = chart.finger_normal(th, xi)
        lam = float(nf @ (xdd - F))
        return _Dyn(A, h, M, xdot, F, tau, qdd, xdd, lam, nf, phi_rate)

    def rest_dynamics(self, qdd0: Array, t: float) -> _Dyn:
        """The start, t < delta: velocities qdd0 t, friction opposing the acceleration field."""
        chart = self.chart0
        th, xi = self.pose0[2], self.xi0
        _, A, _ = chart.kinematics(th, xi, 0.0, 0.0)
        af = self.motion.acc[0]
        xdd = af + A @ qdd0
        F, tau, _ = self.friction(th, xdd, float(qdd0[0]))
        M = A.T @ A
        M[0, 0] += self.eta2
        nf = chart.finger_normal(th, xi)
        return _Dyn(A, np.zeros(2), M, xdd * t, F, tau, qdd0, xdd, float(nf @ (xdd - F)), nf, 0.0)

    # start from rest --------------------------------------------------------------------
    def gauss_psi(self, z: Array, chart: Chart, q: Array, af: Array) -> tuple[float, Array]:
        """Gauss's Psi(z) at rest and its gradient (z = qddot)."""
        _, A, _ = chart.kinematics(q[0], q[1], 0.0, 0.0)
        M = A.T @ A
        M[0, 0] += self.eta2
        acc = af + A @ z
        val = 0.5 * z @ M @ z + (A @ z) @ af
        grad = M @ z + A.T @ af
        if self.k_fric:
            ab = np.array(_rot_apply_T(q[0], (acc[0], acc[1])))
            fint, tint, phi = self.fric(ab, z[0])
            val += self.k_fric * phi
            grad = grad + self.k_fric * (
                A.T @ np.array(_rot_apply(q[0], (fint[0], fint[1]))) + np.array([tint, 0.0])
            )
        return float(val), grad

    def initial_qdd(
        self, chart: Chart | None = None, q: Array | None = None, af: Array | None = None
    ) -> Array:
        """Minimiser of Gauss's Psi at rest (reduced accelerations qddot0)."""
        chart = chart or self.chart0
        q = np.array([self.pose0[2], self.xi0]) if q is None else q
        af = self.motion.acc[0] if af is None else af
        _, A, _ = chart.kinematics(q[0], q[1], 0.0, 0.0)
        M = A.T @ A
        M[0, 0] += self.eta2
        z0 = np.linalg.solve(M, -A.T @ af)  # frictionless
        if not self.k_fric:
            return z0
        res = minimize(
            lambda z: self.gauss_psi(z, chart, q, af),
            z0,
            jac=True,
            method="BFGS",
            options={"gtol": 1e-15, "maxiter": 2000},
        )
        z = res.x
        # polish: grad Psi = 0 is smooth near the minimiser (the field does not vanish)
        pol = root(lambda z: self.gauss_psi(z, chart, q, af)[1], z, method="hybr", options={"xtol": 1e-15})
        if np.all(np.isfinite(pol.x)):
            g_old = np.linalg.norm(self.gauss_psi(z, chart, q, af)[1])
            g_new = np.linalg.norm(self.gauss_psi(pol.x, chart, q, af)[1])
            if g_new <= g_old:
                z = pol.x
        return z

    def state_readout(self, chart: Chart, t: float, y: Array) -> dict[str, Any]:
        th, xi = y[0], y[1]
        g = chart.G0(th, xi)
        return {"pos": self.motion.position(t) + g, "u": chart.u(th, xi), "s": chart.s(th, xi)}


# ---------------------------------------------------------------------------------------
# Integration
# ---------------------------------------------------------------------------------------


@dataclass
class _Piece:
    t0: float
    t1: float
    chart: Chart
    sol: Any  # OdeSolution
    seg: int


@dataclass
class OracleRun:
    """A whole push: pieces of integration, events and the start from rest."""

    system: OracleSystem
    pieces: list[_Piece]
    events: list[tuple[float, str]]
    event_details: list[tuple[float, str, str]]
    qdd0: Array
    delta: float
    t_stop: float
    switch_residuals: list[tuple[float, float]]  # (position m, relative velocity) per switch

    def state_at(self, t: float) -> tuple[Chart, Array, int] | None:
        if t < self.delta:
            ch = self.system.chart0
            q0 = np.array([self.system.pose0[2], self.system.xi0])
            q = q0 + 0.5 * self.qdd0 * t * t
            qd = self.qdd0 * t
            return ch, np.array([q[0], q[1], qd[0], qd[1], 0.0, 0.0]), 0
        for p in self.pieces:
            if p.t0 <= t <= p.t1:
                return p.chart, p.sol(t), p.seg
        return None


def _seg_index(motion: FingerMotion, t: float) -> int:
    return int(np.clip(np.searchsorted(motion.breaks, t, side="right") - 1, 0, len(motion.acc) - 1))


def run_oracle(
    scenario,
    *,
    rtol: float = 1e-12,
    atol: float = 1e-14,
    delta: float = 1e-7,
    friction: Callable | None = None,
    max_switches: int = 200,
) -> OracleRun:
    """Integrate one push with the reduced-coordinate model; see the module docstring."""
    sysm = OracleSystem(scenario, friction=friction)
    motion = sysm.motion
    t_end = motion.duration
    chart = sysm.chart0
    q0 = np.array([sysm.pose0[2], sysm.xi0])
    qdd0 = sysm.initial_qdd()
    y = np.array(
        [
            q0[0] + 0.5 * qdd0[0] * delta**2,
            q0[1] + 0.5 * qdd0[1] * delta**2,
            qdd0[0] * delta,
            qdd0[1] * delta,
            0.0,
            0.0,
        ]
    )
    t = delta
    pieces: list[_Piece] = []
    events: list[tuple[float, str]] = []
    details: list[tuple[float, str, str]] = []
    residuals: list[tuple[float, float]] = []
    n_switch = 0
    while t < t_end:
        seg = _seg_index(motion, t)
        t1 = float(min(motion.breaks[seg + 1], t_end))
        if t1 <= t:
            seg += 1
            continue
        af = motion.acc[seg].copy()
        cache: dict[str, Any] = {}

        def dyn(tt: float, yy: Array, chart=chart, af=af, cache=cache) -> _Dyn:
            key = (tt, yy.tobytes())
            if cache.get("key") != key:
                cache["key"] = key
                cache["val"] = sysm.dynamics(chart, tt, yy, af)
            return cache["val"]

        def rhs(tt: float, yy: Array, dyn=dyn) -> Array:
            d = dyn(tt, yy)
            vf = motion.velocity(tt)
            return np.array([yy[2], yy[3], d.qdd[0], d.qdd[1], d.lam * (d.nf @ vf), d.phi_rate])

        if dyn(t, y).lam <= 0.0:  # the new mode (or segment) cannot push: lift-off now
            events.append((t, "contact_lost"))
            details.append((t, "contact_lost", chart.label()))
            break
        specs = chart.events()
        ev_funcs = []
        for sp in specs:

            def f(tt, yy, sp=sp):
                return sp.g(yy[0], yy[1])

            f.terminal = True
            f.direction = -1
            ev_funcs.append(f)

        def lam_event(tt, yy, dyn=dyn):
            return dyn(tt, yy).lam

        lam_event.terminal = True
        lam_event.direction = -1
        ev_funcs.append(lam_event)

        sol = solve_ivp(
            rhs, (t, t1), y, method="DOP853", rtol=rtol, atol=atol, events=ev_funcs, dense_output=True
        )
        if sol.status < 0:
            raise RuntimeError(f"oracle integration failed at t = {sol.t[-1]}: {sol.message}")
        t_new = float(sol.t[-1])
        pieces.append(_Piece(t, t_new, chart, sol.sol, seg))
        y = sol.y[:, -1].copy()
        t = t_new
        if sol.status == 1:
            hit = [i for i, te in enumerate(sol.t_events) if len(te)]
            i = min(hit, key=lambda j: sol.t_events[j][0])
            if i == len(specs):
                events.append((t, "contact_lost"))
                details.append((t, "contact_lost", chart.label()))
                break
            sp = specs[i]
            events.append((t, sp.kind))
            details.append((t, sp.kind, sp.detail))
            if sp.target is None:
                break
            n_switch += 1
            if n_switch > max_switches:
                raise RuntimeError("oracle: too many contact switches (chattering?)")
            new = sp.target()
            y, res = _map_state(sysm, chart, new, t, y)
            residuals.append(res)
            chart = new
    return OracleRun(sysm, pieces, events, details, qdd0, delta, t, residuals)


def _map_state(
    sysm: OracleSystem, old: Chart, new: Chart, t: float, y: Array
) -> tuple[Array, tuple[float, float]]:
    """Carry the physical state (x, xdot, theta, thetadot) into the new chart."""
    th, xi, thd, xid = y[:4]
    g, A, _ = old.kinematics(th, xi, thd, xid)
    xdot_rel = A @ np.array([thd, xid])  # xdot - v_f
    u_hint = old.u(th, xi)
    if isinstance(new, EdgeChart):
        xi_new = 0.0 if isinstance(old, VertexChart) and new.k == old.k else new.L
    else:
        xi_new = new.xi_from_state(th, g, u_hint)
    g2, A2, _ = new.kinematics(th, xi_new, thd, 0.0)
    col = A2[:, 1]
    xid_new = float(col @ (xdot_rel - A2[:, 0] * thd) / (col @ col))
    res_v = float(np.linalg.norm(A2 @ np.array([thd, xid_new]) - xdot_rel))
    res_x = float(np.linalg.norm(g2 - g))
    out = y.copy()
    out[1] = xi_new
    out[3] = xid_new
    scale = max(float(np.linalg.norm(xdot_rel)), 1e-300)
    return out, (res_x, res_v / scale)


# ---------------------------------------------------------------------------------------
# Public API
# ---------------------------------------------------------------------------------------


def oracle_push(scenario, times: Sequence[float] | Array, **kw: Any) -> dict[str, Any]:
    """Sample an oracle push at ``times`` (s).

    Returns arrays over ``times``: ``x``, ``y`` (m), ``theta`` (deg, continuous), ``u`` (deg
    for disc and ellipse fingers, m for a line; continuous from u0), ``s`` (arc length, m),
    ``mode`` (list of "edge" / "vertex" / "smooth" / "none"), ``lam`` (normal force per unit
    mass, m/s^2), ``vx``, ``vy`` (m/s), ``omega`` (rad/s), ``work`` (finger work per unit
    mass, J/kg), ``dissipation`` (support friction loss per unit mass, J/kg), ``kinetic``
    (J/kg), ``finger`` (n, 2); and ``events``: [(t, kind)], ``event_details``:
    [(t, kind, detail)], ``run`` (the :class:`OracleRun`). After contact is lost all
    readouts are NaN and the mode "none".
    """
    run = run_oracle(scenario, **kw)
    sysm = run.system
    times = np.asarray(times, dtype=float)
    n = len(times)
    out = {
        k: np.full(n, np.nan)
        for k in ("x", "y", "theta", "u", "s", "lam", "vx", "vy", "omega", "work", "dissipation", "kinetic")
    }
    modes = ["none"] * n
    for i, t in enumerate(times):
        st = run.state_at(float(t))
        if st is None:
            continue
        chart, y, seg = st
        th, xi, thd = y[:3]
        if t < run.delta:
            d = sysm.rest_dynamics(run.qdd0, float(t))
        else:
            d = sysm.dynamics(chart, float(t), y, sysm.motion.acc[seg])
        pos = sysm.motion.position(float(t)) + chart.G0(th, xi)
        out["x"][i], out["y"][i] = pos
        out["theta"][i] = math.degrees(th)
        out["u"][i] = chart.u(th, xi)
        out["s"][i] = chart.s(th, xi)
        out["lam"][i] = d.lam
        out["vx"][i], out["vy"][i] = d.xdot
        out["omega"][i] = thd
        out["work"][i] = y[4]
        out["dissipation"][i] = y[5]
        out["kinetic"][i] = 0.5 * (d.xdot @ d.xdot + sysm.eta2 * thd * thd)
        modes[i] = chart.mode
    u = out["u"]
    if not isinstance(sysm.finger, LineFinger):
        ok = np.isfinite(u)
        if ok.any():
            uu = np.unwrap(u[ok])
            uu += 2 * math.pi * round((sysm.u0 - uu[0]) / (2 * math.pi))
            u[ok] = uu
        out["u"] = np.degrees(u)
    out["mode"] = modes
    out["finger"] = sysm.motion.position(times)
    out["t"] = times
    out["events"] = list(run.events)
    out["event_details"] = list(run.event_details)
    out["run"] = run
    return out


def oracle_initial_accelerations(scenario, **kw: Any) -> tuple[Array, float]:
    """Initial (a0 world (2,), omega_dot0) from rest, by Gauss's principle."""
    sysm = OracleSystem(scenario, **kw)
    z = sysm.initial_qdd()
    _, A, _ = sysm.chart0.kinematics(sysm.pose0[2], sysm.xi0, 0.0, 0.0)
    return sysm.motion.acc[0] + A @ z, float(z[0])
