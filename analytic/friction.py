"""Support friction of a planar body under uniform or non-uniform pressure, compiled.

For a body whose points move with the body-frame velocity field v_p = v_b + omega J p
(p in the body frame, centroid at the origin), the friction force is
``-(mu m g / A) * Fint`` and the torque about the centroid ``-(mu m g / A) * Tint`` with

    Fint = int_B v_p / |v_p| dA,   Tint = int_B p x v_p / |v_p| dA,   Phi = int_B |v_p| dA.

``Phi`` is the dissipation integral (friction power = -(mu m g / A) Phi); its gradient with
respect to (v_b, omega) is (Fint, Tint), which Gauss's principle uses at the start from rest.

Evaluation (see ``docs/physics.md``):

* near field, rotation centre c = J v_b / omega within ``FAR_FIELD`` body radii: boundary
  integrals by the divergence theorem, G(c) = oint |p - c| n ds and
  Phi_c(c) = (1/3) oint |p - c| (p - c).n ds, then Fint = sign(omega) J G,
  Tint = sign(omega) (Phi_c + c.G), Phi = |omega| Phi_c. On a polygon these are closed
  forms per edge; on an ellipse a Gauss-Legendre rule on panels graded geometrically towards
  the boundary point nearest c (where |p - c| has a kink when c is on the boundary);
* far field (and pure translation, omega = 0): a fixed tensor-product Gauss area rule on
  the velocity field itself, exact to rounding there because the integrand is smooth over
  the body and the closed form would cancel digits like (|c| / size)^2.

Non-uniform support pressure (``[plane.pressure]``, :mod:`pushpose.pressure`): the same
integrals with the pressure p(q) as weight, normalised so that int p dA = A (the kernels
multiply by mu g / A), q about the centre of mass (the kernel frame):

* ``OBJ_POINTS``: k support points q_i with loads w_i (sum A): finite sums
  Fint = sum w_i v_hat_i, Tint = sum w_i q_i x v_hat_i, Phi = sum w_i |v_i|, where each
  point is a *soft point contact* of torsional radius ``eps`` (``dens[3]``, m):
  |v_i| is replaced by sqrt(|v_i|^2 + eps^2 omega^2), so it also resists spinning about
  itself like a foot of that size (the elliptic limit surface of a soft contact). It keeps
  the friction continuous when the rotation centre crosses a support point, where a
  pushed tripod can pivot; eps = 0 is the bare point sum;
* ``OBJ_LINEAR``: a polygon whose density, hence pressure, is linear,
  p(q) = rho0 + g.q (``dens[0:3]``): the near field in closed form by the divergence
  theorem (per edge int |r|, int tau |r| and int |r|^3 along the edge, see
  :func:`_polygon_near_linear`), the far field by the area rule with the weights times p.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from pushpose.geometry import EllipseShape, ObjectShape, PolygonShape

__all__ = [
    "FAR_FIELD",
    "FrictionData",
    "FrictionPacked",
    "friction_data",
    "friction_density",
    "friction_eval",
    "friction_integrals",
    "friction_kernel",
]

Array = NDArray[np.float64]

#: Switch to the area rule when |c| > FAR_FIELD * (body radius).
FAR_FIELD = 30.0
#: Gauss-Legendre points per direction of the far-field area rule.
AREA_ORDER = 8
#: Gauss-Legendre points per panel of the ellipse boundary rule.
PANEL_ORDER = 16
#: Ratio of successive panel widths in the ellipse boundary grading.
GRADING = 0.15

OBJ_POLYGON = 0
OBJ_ELLIPSE = 1
OBJ_POINTS = 2
OBJ_LINEAR = 3

#: dens of a uniform pressure: (rho0, gx, gy, eps) unused.
_NO_DENSITY = np.zeros(4)


class FrictionPacked(NamedTuple):
    """The fields of :class:`FrictionData` as the compiled kernels take them (a named tuple,
    which numba reads by field name at no cost; see :class:`FrictionData` for units)."""

    kind: int
    verts: Array
    area_pts: Array
    area_w: Array
    radius: float
    gl_x: Array
    gl_w: Array
    dens: Array


@dataclass(frozen=True, eq=False)
class FrictionData:
    """Arrays the compiled kernel needs for one shape.

    ``kind``: 0 polygon, 1 ellipse (uniform pressure), 2 point supports, 3 polygon with a
    linear pressure. ``verts`` (n, 2) CCW polygon vertices (for an ellipse, one row (a, b)).
    ``area_pts`` (m, 2), ``area_w`` (m,) far-field area rule with the pressure in the
    weights (they sum to the area); for point supports the points and their loads (scaled
    to sum to the area). ``radius``: largest boundary distance from the origin, m.
    ``gl_x``, ``gl_w``: Gauss-Legendre rule on [0, 1] for the ellipse panels. ``dens`` (4,):
    (rho0, gx, gy, eps): the linear pressure rho0 + g.q (kind 3; mean 1 over the area) and
    the point supports' torsional radius eps, m (kind 2); zeros otherwise.
    Everything is in the kernel frame, whose origin is the centre of mass.
    """

    kind: int
    verts: Array
    area_pts: Array
    area_w: Array
    radius: float
    gl_x: Array
    gl_w: Array
    dens: Array = field(default_factory=lambda: np.zeros(4))

    def packed(self) -> FrictionPacked:
        """The named tuple :func:`friction_eval` takes (what the compiled model carries)."""
        return FrictionPacked(
            int(self.kind),
            self.verts,
            self.area_pts,
            self.area_w,
            float(self.radius),
            self.gl_x,
            self.gl_w,
            np.ascontiguousarray(self.dens, dtype=float),
        )


def _gauss01(n: int) -> tuple[Array, Array]:
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def _fan_rule(v: Array, gx: Array, gw: Array) -> tuple[Array, Array]:
    """Area rule on the polygon ``v`` (n, 2) CCW: a collapsed (Duffy) tensor Gauss rule on
    each fan triangle (0, A, B) about the origin (which must be inside)."""
    pts, wts = [], []
    xi, eta = np.meshgrid(gx, gx, indexing="ij")
    wxy = np.outer(gw, gw)
    for a_vec, b_vec in zip(v, np.roll(v, -1, axis=0), strict=True):
        det = a_vec[0] * b_vec[1] - a_vec[1] * b_vec[0]
        l1 = xi * (1.0 - eta)  # weight of A
        l2 = xi * eta  # weight of B
        p = l1[..., None] * a_vec + l2[..., None] * b_vec
        pts.append(p.reshape(-1, 2))
        wts.append((wxy * xi * det).reshape(-1))
    return np.vstack(pts), np.concatenate(wts)


def friction_data(shape: ObjectShape, pressure=None) -> FrictionData:
    """Precompute the quadrature nodes for ``shape`` (polygon or ellipse).

    ``pressure`` (a :class:`pushpose.pressure.SupportPressure`, default uniform) selects the
    kind; the data are then in the kernel frame, origin at the centre of mass
    (``pressure.com`` in the body frame).
    """
    gx, gw = _gauss01(AREA_ORDER)
    px, pw = _gauss01(PANEL_ORDER)
    pkind = "uniform" if pressure is None else pressure.kind
    if pkind == "points":
        verts = (
            np.ascontiguousarray(shape.vertices, dtype=float)
            if isinstance(shape, PolygonShape)
            else np.array([[shape.a, shape.b]])
        )
        q = np.ascontiguousarray(pressure.points - pressure.com, dtype=float)
        loads = np.ascontiguousarray(pressure.weights * (shape.area / pressure.weights.sum()))
        dens = np.array([0.0, 0.0, 0.0, float(pressure.torsion_radius)])
        return FrictionData(OBJ_POINTS, verts, q, loads, shape.radius(), px, pw, dens)
    if pkind == "linear":
        if not isinstance(shape, PolygonShape):
            raise TypeError("a linear pressure is modelled on polygons only")
        com = np.asarray(pressure.com, dtype=float)
        g = np.asarray(pressure.gradient, dtype=float)
        v = np.ascontiguousarray(shape.vertices - com, dtype=float)
        pts, wts = _fan_rule(v, gx, gw)
        rho0 = 1.0 + float(g @ com)
        wts = wts * (rho0 + pts @ g)
        dens = np.array([rho0, g[0], g[1], 0.0])
        radius = float(np.max(np.linalg.norm(v, axis=1)))
        return FrictionData(OBJ_LINEAR, v, pts, np.ascontiguousarray(wts), radius, px, pw, dens)
    if isinstance(shape, PolygonShape):
        v = np.ascontiguousarray(shape.vertices, dtype=float)
        pts, wts = _fan_rule(v, gx, gw)
        return FrictionData(OBJ_POLYGON, v, pts, wts, shape.radius(), px, pw)
    if isinstance(shape, EllipseShape):
        # polar rule on the unit disc mapped to the ellipse: Gauss in r, trapezoid in angle
        n_phi = 4 * AREA_ORDER
        phi = (np.arange(n_phi) + 0.5) * 2 * math.pi / n_phi
        r, ph = np.meshgrid(gx, phi, indexing="ij")
        pts = np.stack([shape.a * r * np.cos(ph), shape.b * r * np.sin(ph)], axis=-1)
        w = (gw[:, None] * r) * (2 * math.pi / n_phi) * shape.a * shape.b
        return FrictionData(
            OBJ_ELLIPSE,
            np.array([[shape.a, shape.b]]),
            pts.reshape(-1, 2),
            np.ascontiguousarray(w.reshape(-1)),
            shape.radius(),
            px,
            pw,
        )
    raise TypeError(f"no friction model for {type(shape).__name__}")


@njit(cache=True, fastmath=False)
def _edge_integral(x0: float, x1: float, h: float) -> float:
    """int_{x0}^{x1} sqrt(x^2 + h^2) dx."""
    if h == 0.0:
        return 0.5 * (x1 * abs(x1) - x0 * abs(x0))
    ah = abs(h)
    r1 = math.sqrt(x1 * x1 + h * h)
    r0 = math.sqrt(x0 * x0 + h * h)
    return 0.5 * (x1 * r1 - x0 * r0 + h * h * (math.asinh(x1 / ah) - math.asinh(x0 / ah)))


@njit(cache=True)
def _edge_frame(verts, k, cx, cy):
    """Edge k seen from c: unit tangent (tx, ty), outward normal (nx, ny), the signed distance
    h of c's edge line, the tangential coordinate tau0 of the edge's start and its length
    (on the edge p - c = h n + tau t, tau in [tau0, tau0 + length])."""
    n = verts.shape[0]
    ax = verts[k, 0]
    ay = verts[k, 1]
    j = k + 1 if k + 1 < n else 0
    ex = verts[j, 0] - ax
    ey = verts[j, 1] - ay
    length = math.sqrt(ex * ex + ey * ey)
    tx = ex / length
    ty = ey / length
    nx = ty
    ny = -tx
    dx = ax - cx
    dy = ay - cy
    return tx, ty, nx, ny, dx * nx + dy * ny, dx * tx + dy * ty, length


@njit(cache=True)
def _polygon_near(verts, cx, cy):
    n = verts.shape[0]
    gx = 0.0
    gy = 0.0
    phi = 0.0
    for k in range(n):
        _tx, _ty, nx, ny, h, tau0, length = _edge_frame(verts, k, cx, cy)
        ie = _edge_integral(tau0, tau0 + length, h)
        gx += nx * ie
        gy += ny * ie
        phi += h * ie
    return gx, gy, phi / 3.0


@njit(cache=True)
def _ellipse_near(a, b, cx, cy, gl_x, gl_w):
    # boundary point nearest c: best of a coarse scan, polished by Newton
    best_t = 0.0
    best_d = 1e300
    m = 32
    for i in range(m):
        t = 2.0 * math.pi * i / m
        dx = a * math.cos(t) - cx
        dy = b * math.sin(t) - cy
        d = dx * dx + dy * dy
        if d < best_d:
            best_d = d
            best_t = t
    t = best_t
    for _ in range(8):
        c = math.cos(t)
        s = math.sin(t)
        dx = a * c - cx
        dy = b * s - cy
        f = -dx * a * s + dy * b * c
        fp = a * a * s * s + b * b * c * c - dx * a * c - dy * b * s
        if fp <= 0.0:
            break
        step = f / fp
        t -= step
        if abs(step) < 1e-15:
            break
    c = math.cos(t)
    s = math.sin(t)
    dist = math.hypot(a * c - cx, b * s - cy)
    speed = math.hypot(a * s, b * c)
    scale = dist / speed  # parameter distance over which |p - c| is near-singular
    levels = 0
    w = math.pi * GRADING
    while w > scale and levels < 22:
        w *= GRADING
        levels += 1
    # panels in x = |t - t*| on [0, pi]: [0, pi q^L], ..., [pi q^2, pi q], [pi q, pi/2], [pi/2, pi]
    gx = 0.0
    gy = 0.0
    phi = 0.0
    for j in range(levels + 3):
        if j == levels + 2:
            lo = 0.5 * math.pi
            hi = math.pi
        elif j == levels + 1:
            lo = math.pi * GRADING
            hi = 0.5 * math.pi
        else:
            lo = 0.0 if j == 0 else math.pi * GRADING ** (levels + 1 - j + 1)
            hi = math.pi * GRADING ** (levels + 1 - j)
        width = hi - lo
        for side in range(2):
            sgn = 1.0 if side == 0 else -1.0
            for q in range(gl_x.shape[0]):
                tt = t + sgn * (lo + width * gl_x[q])
                ct = math.cos(tt)
                st = math.sin(tt)
                px = a * ct - cx
                py = b * st - cy
                r = math.sqrt(px * px + py * py)
                wq = gl_w[q] * width * r
                nx = b * ct
                ny = a * st
                gx += wq * nx
                gy += wq * ny
                phi += wq * (px * nx + py * ny)
    return gx, gy, phi / 3.0


@njit(cache=True)
def _edge_moments(x0: float, x1: float, h: float) -> tuple[float, float, float]:
    """(int r, int x r, int r^3) dx over [x0, x1] with r = sqrt(x^2 + h^2)."""
    h2 = h * h
    r0 = math.sqrt(x0 * x0 + h2)
    r1 = math.sqrt(x1 * x1 + h2)
    i1 = _edge_integral(x0, x1, h)
    ix = (r1 * r1 * r1 - r0 * r0 * r0) / 3.0
    if h == 0.0:
        i3 = 0.25 * (x1 * x1 * x1 * abs(x1) - x0 * x0 * x0 * abs(x0))
    else:
        ah = abs(h)
        i3 = 0.125 * (
            x1 * (2.0 * x1 * x1 + 5.0 * h2) * r1
            - x0 * (2.0 * x0 * x0 + 5.0 * h2) * r0
            + 3.0 * h2 * h2 * (math.asinh(x1 / ah) - math.asinh(x0 / ah))
        )
    return i1, ix, i3


@njit(cache=True)
def _polygon_near_linear(verts, cx, cy, rho0, gx, gy):
    """G = int rho grad|r| dA and Phi_c = int rho |r| dA, r = p - c, rho = rho0 + g.p.

    With rho = rho_c + g.r (rho_c = rho(c)), by the divergence theorem
    int rho grad|r| = oint rho |r| n ds - g int |r| dA, int |r| dA = (1/3) oint |r| r.n ds
    and int r |r| dA = (1/3) oint |r|^3 n ds; on an edge r = h n + tau t, so the boundary
    terms are the edge moments of :func:`_edge_moments`.
    """
    rho_c = rho0 + gx * cx + gy * cy
    n = verts.shape[0]
    sx = 0.0
    sy = 0.0
    p1 = 0.0
    qx = 0.0
    qy = 0.0
    for k in range(n):
        tx, ty, nx, ny, h, tau0, length = _edge_frame(verts, k, cx, cy)
        i1, ix, i3 = _edge_moments(tau0, tau0 + length, h)
        e = (rho_c + h * (gx * nx + gy * ny)) * i1 + (gx * tx + gy * ty) * ix
        sx += nx * e
        sy += ny * e
        p1 += h * i1
        qx += nx * i3
        qy += ny * i3
    p1 /= 3.0
    return sx - gx * p1, sy - gy * p1, rho_c * p1 + (gx * qx + gy * qy) / 3.0


@njit(cache=True)
def _points_sum(pts, loads, eps, vbx, vby, w):
    """Soft point supports: sums over the loads of v_i / s_i, (q_i x v_i + eps^2 w) / s_i and
    s_i, with s_i = sqrt(|v_i|^2 + eps^2 w^2) (the gradient of sum load_i s_i)."""
    e2 = eps * eps * w * w
    ew = eps * eps * w
    fx = 0.0
    fy = 0.0
    tq = 0.0
    ph = 0.0
    for i in range(loads.shape[0]):
        px = pts[i, 0]
        py = pts[i, 1]
        vx = vbx - w * py
        vy = vby + w * px
        sp = math.sqrt(vx * vx + vy * vy + e2)
        wi = loads[i]
        ph += wi * sp
        if sp > 0.0:  # a point at rest: the zero subgradient
            fx += wi * vx / sp
            fy += wi * vy / sp
            tq += wi * (px * vy - py * vx + ew) / sp
    return fx, fy, tq, ph


@njit(cache=True)
def friction_density(kind, verts, area_pts, area_w, radius, gl_x, gl_w, dens, vbx, vby, w):
    """Body-frame friction integrals (Fx, Fy, T, Phi) for the velocity field (vbx, vby, w).

    Units: Fint in m^2, Tint in m^3, Phi in m^3/s for (vbx, vby) in m/s and w in rad/s.
    ``dens`` as :class:`FrictionData`; kinds 0 and 1 ignore it.
    """
    if kind == OBJ_POINTS:
        return _points_sum(area_pts, area_w, dens[3], vbx, vby, w)
    speed = math.hypot(vbx, vby)
    if speed > FAR_FIELD * radius * abs(w):
        fx = 0.0
        fy = 0.0
        tq = 0.0
        ph = 0.0
        for i in range(area_w.shape[0]):
            px = area_pts[i, 0]
            py = area_pts[i, 1]
            vx = vbx - w * py
            vy = vby + w * px
            sp = math.sqrt(vx * vx + vy * vy)
            wi = area_w[i]
            fx += wi * vx / sp
            fy += wi * vy / sp
            tq += wi * (px * vy - py * vx) / sp
            ph += wi * sp
        return fx, fy, tq, ph
    cx = -vby / w
    cy = vbx / w
    if kind == OBJ_POLYGON:
        gx, gy, phc = _polygon_near(verts, cx, cy)
    elif kind == OBJ_LINEAR:
        gx, gy, phc = _polygon_near_linear(verts, cx, cy, dens[0], dens[1], dens[2])
    else:
        gx, gy, phc = _ellipse_near(verts[0, 0], verts[0, 1], cx, cy, gl_x, gl_w)
    sg = 1.0 if w > 0.0 else -1.0
    return -sg * gy, sg * gx, sg * (phc + cx * gx + cy * gy), abs(w) * phc


@njit(cache=True)
def friction_kernel(kind, verts, area_pts, area_w, radius, gl_x, gl_w, vbx, vby, w):
    """:func:`friction_density` of a uniform pressure (kinds 0 and 1; kind 2 as bare points).

    Units: Fint in m^2, Tint in m^3, Phi in m^3/s for (vbx, vby) in m/s and w in rad/s.
    """
    return friction_density(kind, verts, area_pts, area_w, radius, gl_x, gl_w, _NO_DENSITY, vbx, vby, w)


@njit(cache=True)
def friction_eval(fr, vbx, vby, w):
    """:func:`friction_density` on ``fr`` = :meth:`FrictionData.packed` (a :class:`FrictionPacked`)."""
    return friction_density(
        fr.kind, fr.verts, fr.area_pts, fr.area_w, fr.radius, fr.gl_x, fr.gl_w, fr.dens, vbx, vby, w
    )


def friction_integrals(
    shape: ObjectShape | FrictionData, vb: Array, omega: float
) -> tuple[Array, float, float]:
    """(Fint (2,), Tint, Phi) of ``shape`` for body-frame velocity ``vb`` (m/s), ``omega`` (rad/s).

    Python-level convenience around :func:`friction_kernel`; pass a :class:`FrictionData`
    to avoid recomputing the nodes.
    """
    d = shape if isinstance(shape, FrictionData) else friction_data(shape)
    fx, fy, tq, ph = friction_eval(d.packed(), float(vb[0]), float(vb[1]), float(omega))
    return np.array([fx, fy]), float(tq), float(ph)
