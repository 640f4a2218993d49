"""The pymunk (Chipmunk 2-D) backend: :class:`PymunkSimulator`.

The world is a pymunk space seen from above, gravity 0. The finger is a kinematic disc, the
object a dynamic convex polygon (an ellipse becomes the inscribed 128-gon of
:func:`pushpose.engines.support.engine_outline`) with the scenario's mass and the moment of
inertia ``m * gyration_sq`` of the *true* shape. A linear support pressure
(``[plane.pressure]``, :mod:`pushpose.pressure`) is a linear density: the body's
``center_of_gravity`` is then its centre of mass (body frame, the area centroid staying the
body's origin and pose) and its moment the one about it. Finger-object friction is pymunk's own
contact friction: an arbiter's friction is the product of its two shapes', so the object
shape has friction 1 and the finger shape ``contact.mu`` (0 for the paper's frictionless
finger); elasticity is 0 and polygons have radius 0. pymunk is imported only here.

Support (object-plane) friction
-------------------------------
pymunk has no uniform-pressure Coulomb friction, so the backend adds it. The weight ``m g``
is carried by N support points ``p_i`` (body frame) with weights ``w_i``
(:func:`pushpose.engines.support.support_points`, a midpoint rule of the footprint, or
the scenario's support points and loads, or the cells weighted by a linear density:
:func:`pushpose.engines.support.pressure_support`);
point i carries the Coulomb force ``mu w_i m g`` against its own sliding velocity ``v_i``.

``support = "implicit"`` (the default) solves it *implicitly* on the body velocity, in the
object's velocity callback, which pymunk calls after the position update and collision
detection and before the contact solve (no other force acts on the object). With
``V = (v_x, v_y, omega)`` in the body frame, ``v_i(V) = (v_x - omega p_iy, v_y + omega p_ix)``,
``M = diag(m, m, I)`` and ``v*`` the velocity the callback is handed, the new velocity
minimises the strictly convex

    f(V) = 1/2 (V - v*)^T M (V - v*) + dt * sum_i mu w_i m g |v_i(V)|,

whose optimality condition ``M (V - v*) in -dt sum_i mu w_i m g J_i^T d|v_i|`` is backward
Euler of the friction law: friction acts at the end-of-step velocity, with the subgradient
(static friction) wherever a point is at rest.

* Solver (:class:`ImplicitSupportFriction`, a numba kernel): damped Newton with Armijo
  backtracking on the smoothed ``|v| ~ sqrt(|v|^2 + eps^2)``, ``eps = 1e-6 mu g dt``,
  started from the explicit step; Cholesky on the 3x3 Hessian. The smoothing only changes
  the force of a point sliding slower than eps. Two Newton iterations in a typical step.
* Exact stop: V = 0 is the minimiser exactly when ``M v*/dt`` is a friction wrench the
  points can supply (the subgradient condition at 0). Since f is convex, the solver tests
  it by comparing the *unsmoothed* f at 0 and at its Newton solution, and returns exactly
  0 when ``f(0) <= f(V)``: an object at rest stays at rest and a sliding one stops in
  finite time, without creep. A translation decelerates by exactly ``mu g dt`` per step
  (the points' centroid is the body's).
* Coupling with the finger contact (``coupling = "contact"``, the default). Friction solved
  alone before the contact impulse is a splitting: friction sees the pre-contact velocity,
  and while the object is slower than ``mu g dt`` (the first milliseconds of a push from
  rest) it stops the object every step, so the contact impulse alone (a frictionless-plane
  motion) sets the direction of motion; that costs a first-order error 7-60 times larger.
  So the callback reads the step's finger contact (normal ``n`` into the object, point
  ``r`` on it) and minimises f subject to the non-penetration row ``a . V >= n . v_f``
  (``a = (R^T n, r x n)``, ``v_f`` the finger velocity the solve sees), which is exactly
  what pymunk's solver will enforce (restitution 0; pymunk corrects overlap with separate
  bias velocities). When the row is active (its multiplier >= 0) the equality-constrained
  problem is solved by the same Newton in the row's 2-D null space. Only the *friction*
  impulse is applied; pymunk then computes the contact impulse, which for one frictionless
  contact equals the row's multiplier. The step is then backward Euler of friction and
  contact together. A frictional finger (``contact.mu > 0``) is left to pymunk, outside
  the predictor (first-order splitting there). ``coupling = "none"`` is the plain splitting.

The naive recipes, kept so the harness can show why they are wrong (engines.md):

* ``"pivots"``: N PivotJoints to the static body at the support points, ``max_bias = 0``,
  ``max_force = w_i mu m g``. Chipmunk clamps each joint's impulse after solving it with
  its effective-mass matrix K, so friction points along ``-K^-1 v`` rather than ``-v``:
  off on the Figure 5 triangle whatever N, iterations or dt (``pushpose convergence``).
* ``"pivot_gear"``: one PivotJoint (``max_force = mu m g``) and one GearJoint
  (``max_force = mu m g (1/A) int |p| dA``, the torque of uniform pressure about the
  centroid, :func:`torque_bound`) limit force and torque independently: the pushed
  triangle does not turn at all.

Finger motion and contact depth
-------------------------------
The kinematic finger is driven by velocity. Before step k its velocity is the mean over
the step, ``(P(t_k) - x_finger) / dt``, so pymunk's position update lands exactly on the
prescribed path P (the tracking error is measured anyway, ``tracking_error_max_m``).
Inside the step (the velocity callback) the velocity the contact solve sees is set to the
*next* step's mean velocity, so the object leaves the step with the velocity it will
move with (no one-step lag, which would make pymunk's overlap correction push the object
in a frictionless direction), plus ``0.5 * depth / dt`` along the normal, which steers the
true contact depth to 0 through the same friction-consistent solve. The finger's collision
disc is ``contact_margin`` (1e-5 m) larger than the true one, so second-order drift never
opens the contact for a step; contact depths and the readout use the true radius, and
pymunk's own overlap correction only acts beyond ``collision_slop`` (5e-5 m).
The internal step is ``dt`` rounded down so an output interval is a whole number of steps.

Readout
-------
The contact point on the object (world) and the normal come from the finger-object
arbiter, the normal force from its impulse / dt. ``u`` is the finger-frame angle of
(contact point - finger centre), continuous from ``u0``; ``s`` is ``s_of_point`` of the
contact point in the body frame. The contact is ``"vertex"`` when that point lies within
:data:`VERTEX_TOL_M` (1e-6 m) of a polygon vertex (Chipmunk reports the vertex itself
there), else ``"edge"``. For an ellipse (``"smooth"``), u and s are read at the engine's
poses from the true ellipse's point nearest the finger centre, since the 128-gon's facet
normals would quantise u. It is ``"none"`` (NaN u and s, force 0) when there is no arbiter,
or the arbiter has no impulse and the true gap exceeds :data:`CONTACT_GAP_TOL`. Row 0 is the
initial state (u = u0 exactly) with the mean normal force over the first output interval
(the first steps' impulses also carry the start from rest). For an ellipse the object
starts shifted by the gap (< 2e-6 m) between its 128-gon and the finger, so they touch.
Events (``edge_to_vertex``, ``vertex_to_edge``, ``contact_lost``, ``recontact``,
``at_rest``, ``segment``) are detected at every step.

Failure detection (:class:`~pushpose.errors.BackendError`)
---------------------------------------------------------
* ``"nan"``: a non-finite object position or velocity.
* ``"penetration"``: a true contact depth beyond ``max_penetration``.
* ``"unstable"``: the object's centroid speed, or its angular speed times its radius, above
  :data:`UNSTABLE_SPEED_FACTOR` (10) times the finger's top speed plus 0.1 m/s: an inelastic
  finger and dissipative friction cannot make the object outrun the finger like that.
* ``"lost_contact"``: the finger's half-radius disc swept through the object during a step
  without contact (tunnelling); and, after the run, no contact on output rows where the
  analytic model still has it (:class:`pushpose.engines.common.EngineSimulator`). A contact
  that ends where the exact model's ends too (the finger slowing down, sliding off a vertex,
  the object turning away on a frictionless plane) is a legitimate ``contact_lost`` event, as
  is the finger catching the object again later.

Behind the defaults (Figure 5 triangle against a DOP853 solution with the same support
points; see the tests and ``pushpose convergence``): the error is first order in dt and
about 1/N in the support points, and the kernel's cost hardly grows with N, so dt = 5e-4 s
and support_points = 1024. Wall time per push: ``push_pymunk`` in docs/performance.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pushpose.engines.common import REFERENCE_CHECK, EngineSimulator
from pushpose.errors import BackendError
from pushpose.geometry import (
    DiscFinger,
    EllipseShape,
    ObjectShape,
    PolygonShape,
    initial_pose,
    make_finger,
    make_object,
)
from pushpose.motion import FingerMotion
from pushpose.pressure import scenario_pressure
from pushpose.scenario import Scenario
from pushpose.simulator import Setting
from pushpose.trajectory import Event, Trajectory

from .support import engine_outline, pressure_support

try:
    from numba import njit
except ImportError:  # pragma: no cover - numba is a dependency; plain Python still works

    def njit(*args, **kwargs):
        if args and callable(args[0]):
            return args[0]
        return lambda func: func


__all__ = [
    "CONTACT_GAP_TOL",
    "UNSTABLE_SPEED_FACTOR",
    "VERTEX_TOL_M",
    "ImplicitSupportFriction",
    "PymunkSimulator",
    "torque_bound",
]

Array = NDArray[np.float64]

#: A contact point closer than this to a polygon vertex is a vertex contact, m.
VERTEX_TOL_M = 1e-6
#: The object is unstable when its speed exceeds this many times the finger's top speed.
UNSTABLE_SPEED_FACTOR = 10.0
#: Floor of the unstable-speed bound, m/s.
UNSTABLE_SPEED_FLOOR = 0.1
#: An arbiter without impulse counts as contact while the true gap is below this, m.
CONTACT_GAP_TOL = 1e-6

#: Smoothing speed of |v| in the friction solver, relative to mu g dt.
_EPS_REL = 1e-6
_MAX_NEWTON = 60
#: Fraction of the true contact depth removed per step by the finger's solve velocity.
_DEPTH_GAIN = 0.5


# ---------------------------------------------------------------------------------------
# Implicit support friction
# ---------------------------------------------------------------------------------------


class ImplicitSupportFriction:
    """Backward-Euler Coulomb friction of N support points on one rigid body.

    ``points`` (N, 2) body frame (m, about the centre of mass), ``weights`` (N,) summing to 1,
    ``mass`` (kg), ``moment`` (kg m^2), ``mu`` and ``g`` (m/s^2). :meth:`step` maps the
    body-frame velocity ``(v_x, v_y, omega)`` (m/s, m/s, rad/s) to the minimiser of
    ``1/2 |V - v*|_M^2 + dt * sum_i mu w_i m g |v_i(V)|`` (see the module docstring), in a
    compiled kernel. ``stats`` counts solves, Newton iterations, exact stops, constrained
    solves and unconverged solves (Newton hit its iteration cap; the iterate is still a
    descent point of f).
    """

    def __init__(
        self, points: Array, weights: Array, *, mass: float, moment: float, mu: float, g: float
    ) -> None:
        self.points = np.ascontiguousarray(points, dtype=float)
        self.weights = np.ascontiguousarray(weights, dtype=float)
        self.mass = float(mass)
        self.moment = float(moment)
        self.mu = float(mu)
        self.g = float(g)
        self._px = np.ascontiguousarray(self.points[:, 0])
        self._py = np.ascontiguousarray(self.points[:, 1])
        self._out = np.zeros(7)
        self._none = np.zeros(3)
        self.last_end = np.zeros(3)
        self.last_multiplier = 0.0
        self.stats = {"solves": 0, "newton_iterations": 0, "stops": 0, "constrained": 0, "unconverged": 0}

    def objective(self, V: Array, vstar: Array, dt: float) -> float:
        """f(V) (unsmoothed, plain numpy): the function :meth:`step` minimises, J."""
        V = np.asarray(V, dtype=float)
        d = V - np.asarray(vstar, dtype=float)
        vx = V[0] - V[2] * self._py
        vy = V[1] + V[2] * self._px
        c = self.weights * (self.mu * self.mass * self.g * dt)
        mdiag = np.array([self.mass, self.mass, self.moment])
        return float(0.5 * (mdiag * d * d).sum() + c @ np.hypot(vx, vy))

    def step(self, vstar: Array, dt: float, constraint: tuple[Array, float] | None = None) -> Array:
        """Backward-Euler friction over ``dt`` from the body-frame velocity ``vstar`` (3,).

        Without ``constraint``, returns the minimiser V of f (exactly 0 when friction holds
        the body). ``constraint = (a, b)`` adds the contact row ``a . V >= b`` (a (3,), body
        frame); the return value is then ``vstar + M^-1 * friction impulse`` at the
        constrained minimiser, the velocity to hand to the contact solve, which adds the
        row's multiplier. ``last_end`` is the end-of-step velocity of the problem solved and
        ``last_multiplier`` the row's multiplier (N s; 0 when inactive).
        """
        vstar = np.ascontiguousarray(vstar, dtype=float)
        delta = self.mu * self.g * dt
        if constraint is None:
            a, b, has = self._none, 0.0, False
        else:
            a = np.ascontiguousarray(constraint[0], dtype=float)
            b, has = float(constraint[1]), True
        code, iters, unconverged = _friction_kernel(
            vstar,
            self._px,
            self._py,
            self.weights,
            self.mass,
            self.moment,
            delta,
            self.mass * delta,
            has,
            a,
            b,
            self._out,
        )
        st = self.stats
        st["solves"] += 1
        st["newton_iterations"] += iters
        st["unconverged"] += unconverged
        if code == 1:
            st["stops"] += 1
        elif code == 2:
            st["constrained"] += 1
        out = self._out
        self.last_end = out[3:6].copy()
        self.last_multiplier = float(out[6])
        return out[0:3].copy()


# -- the compiled kernel ------------------------------------------------------------------
# f(V) = 1/2 (V - v*)^T M (V - v*) + sum_i c_i sqrt(|v_i(V)|^2 + eps^2),  c_i = dt mu w_i m g


@njit(cache=True)
def _objective(V0, V1, V2, vstar, px, py, c, m, I, eps2):
    d0, d1, d2 = V0 - vstar[0], V1 - vstar[1], V2 - vstar[2]
    f = 0.5 * (m * d0 * d0 + m * d1 * d1 + I * d2 * d2)
    for i in range(px.shape[0]):
        vx = V0 - V2 * py[i]
        vy = V1 + V2 * px[i]
        f += c[i] * math.sqrt(vx * vx + vy * vy + eps2)
    return f


@njit(cache=True)
def _fgh(V, vstar, px, py, c, m, I, eps2, grad, H):
    """f at V; fills grad (3,) and the Hessian H (3, 3)."""
    g0 = g1 = g2 = 0.0
    s0 = sx = sy = sr = 0.0
    w00 = w01 = w02 = w11 = w12 = w22 = 0.0
    f = 0.0
    for i in range(px.shape[0]):
        x, y = px[i], py[i]
        vx = V[0] - V[2] * y
        vy = V[1] + V[2] * x
        s = math.sqrt(vx * vx + vy * vy + eps2)
        ci = c[i]
        f += ci * s
        inv = 1.0 / s
        wx, wy = vx * inv, vy * inv
        wz = x * wy - y * wx
        g0 += ci * wx
        g1 += ci * wy
        g2 += ci * wz
        q = ci * inv
        s0 += q
        sx += q * x
        sy += q * y
        sr += q * (x * x + y * y)
        w00 += q * wx * wx
        w01 += q * wx * wy
        w02 += q * wx * wz
        w11 += q * wy * wy
        w12 += q * wy * wz
        w22 += q * wz * wz
    d0, d1, d2 = V[0] - vstar[0], V[1] - vstar[1], V[2] - vstar[2]
    f += 0.5 * (m * d0 * d0 + m * d1 * d1 + I * d2 * d2)
    grad[0] = m * d0 + g0
    grad[1] = m * d1 + g1
    grad[2] = I * d2 + g2
    # sum_i c_i J_i^T (I/s - v v^T/s^3) J_i + M
    H[0, 0] = m + s0 - w00
    H[1, 1] = m + s0 - w11
    H[2, 2] = I + sr - w22
    H[0, 1] = H[1, 0] = -w01
    H[0, 2] = H[2, 0] = -sy - w02
    H[1, 2] = H[2, 1] = sx - w12
    return f


@njit(cache=True)
def _friction_impulse(V, px, py, c, eps2, out):
    """out = -grad D(V): the friction impulse (body frame)."""
    g0 = g1 = g2 = 0.0
    for i in range(px.shape[0]):
        vx = V[0] - V[2] * py[i]
        vy = V[1] + V[2] * px[i]
        s = math.sqrt(vx * vx + vy * vy + eps2)
        if s > 0.0:
            q = c[i] / s
            g0 += q * vx
            g1 += q * vy
            g2 += q * (px[i] * vy - py[i] * vx)
    out[0], out[1], out[2] = -g0, -g1, -g2


@njit(cache=True)
def _solve3(H, r, out):
    """out = H^-1 r for a symmetric positive definite 3x3 H (Cholesky)."""
    l00 = math.sqrt(H[0, 0])
    l10 = H[1, 0] / l00
    l20 = H[2, 0] / l00
    l11 = math.sqrt(H[1, 1] - l10 * l10)
    l21 = (H[2, 1] - l20 * l10) / l11
    l22 = math.sqrt(H[2, 2] - l20 * l20 - l21 * l21)
    y0 = r[0] / l00
    y1 = (r[1] - l10 * y0) / l11
    y2 = (r[2] - l20 * y0 - l21 * y1) / l22
    out[2] = y2 / l22
    out[1] = (y1 - l21 * out[2]) / l11
    out[0] = (y0 - l10 * out[1] - l20 * out[2]) / l00


@njit(cache=True)
def _newton(V, vstar, px, py, c, m, I, eps, Z, use_z, scale):
    """Damped Newton on f_eps from V (in V + span(Z) when use_z). Returns (iters, ok)."""
    eps2 = eps * eps
    rho2 = I / m
    grad = np.empty(3)
    H = np.empty((3, 3))
    step = np.empty(3)
    f = _fgh(V, vstar, px, py, c, m, I, eps2, grad, H)
    for it in range(1, _MAX_NEWTON + 1):
        if use_z:
            # reduced 2x2 system Z^T H Z dz = -Z^T grad
            h00 = h01 = h11 = r0 = r1 = 0.0
            for i in range(3):
                r0 -= Z[i, 0] * grad[i]
                r1 -= Z[i, 1] * grad[i]
                for j in range(3):
                    h00 += Z[i, 0] * H[i, j] * Z[j, 0]
                    h01 += Z[i, 0] * H[i, j] * Z[j, 1]
                    h11 += Z[i, 1] * H[i, j] * Z[j, 1]
            det = h00 * h11 - h01 * h01
            dz0 = (h11 * r0 - h01 * r1) / det
            dz1 = (h00 * r1 - h01 * r0) / det
            for i in range(3):
                step[i] = Z[i, 0] * dz0 + Z[i, 1] * dz1
        else:
            grad[0], grad[1], grad[2] = -grad[0], -grad[1], -grad[2]
            _solve3(H, grad, step)
            grad[0], grad[1], grad[2] = -grad[0], -grad[1], -grad[2]
        slope = grad[0] * step[0] + grad[1] * step[1] + grad[2] * step[2]
        norm = math.sqrt(step[0] ** 2 + step[1] ** 2 + rho2 * step[2] ** 2)
        if slope >= 0.0 or norm <= 1e-12 * scale:
            return it, True
        if norm <= 1e-7 * scale:
            # quadratic regime: the full step leaves an error far below rounding
            V[0] += step[0]
            V[1] += step[1]
            V[2] += step[2]
            return it, True
        t = 1.0
        accepted = False
        for _ in range(40):
            ft = _objective(
                V[0] + t * step[0], V[1] + t * step[1], V[2] + t * step[2], vstar, px, py, c, m, I, eps2
            )
            if ft <= f + 1e-4 * t * slope:
                accepted = True
                break
            t *= 0.5
        if not accepted:
            return it, True  # no descent left at rounding level
        V[0] += t * step[0]
        V[1] += t * step[1]
        V[2] += t * step[2]
        f = _fgh(V, vstar, px, py, c, m, I, eps2, grad, H)
    return _MAX_NEWTON, False


@njit(cache=True)
def _null_basis(a):
    """(3, 2) orthonormal basis of the plane orthogonal to a."""
    na = math.sqrt(a[0] ** 2 + a[1] ** 2 + a[2] ** 2)
    e0, e1, e2 = a[0] / na, a[1] / na, a[2] / na
    # cross with the axis least aligned with e
    ax = np.abs(np.array([e0, e1, e2]))
    k = 0
    if ax[1] < ax[k]:
        k = 1
    if ax[2] < ax[k]:
        k = 2
    kv = np.zeros(3)
    kv[k] = 1.0
    z1 = np.array([e1 * kv[2] - e2 * kv[1], e2 * kv[0] - e0 * kv[2], e0 * kv[1] - e1 * kv[0]])
    z1 /= math.sqrt(z1[0] ** 2 + z1[1] ** 2 + z1[2] ** 2)
    Z = np.empty((3, 2))
    Z[:, 0] = z1
    Z[0, 1] = e1 * z1[2] - e2 * z1[1]
    Z[1, 1] = e2 * z1[0] - e0 * z1[2]
    Z[2, 1] = e0 * z1[1] - e1 * z1[0]
    return Z


@njit(cache=True)
def _solve_free(vstar, px, py, c, m, I, eps, scale, V):
    """Unconstrained minimiser into V. Returns (stopped, iters, ok)."""
    if vstar[0] == 0.0 and vstar[1] == 0.0 and vstar[2] == 0.0:
        V[:] = 0.0
        return True, 0, True
    imp = np.empty(3)
    _friction_impulse(vstar, px, py, c, 0.0, imp)
    V[0] = vstar[0] + imp[0] / m  # explicit step as the start
    V[1] = vstar[1] + imp[1] / m
    V[2] = vstar[2] + imp[2] / I
    iters, ok = _newton(V, vstar, px, py, c, m, I, eps, np.empty((3, 2)), False, scale)
    # exact stop: 0 is the minimiser iff f(0) <= f(V) at the minimiser V
    if _objective(0.0, 0.0, 0.0, vstar, px, py, c, m, I, 0.0) <= _objective(
        V[0], V[1], V[2], vstar, px, py, c, m, I, 0.0
    ):
        V[:] = 0.0
        return True, iters, ok
    return False, iters, ok


@njit(cache=True)
def _solve_constrained(start, vstar, px, py, c, m, I, eps, scale, a, b, V, imp):
    """Minimise f on a . V = b from start. Returns (multiplier, iters, ok); V, imp filled."""
    ma0, ma1, ma2 = a[0] / m, a[1] / m, a[2] / I
    den = a[0] * ma0 + a[1] * ma1 + a[2] * ma2
    gap = b - (a[0] * start[0] + a[1] * start[1] + a[2] * start[2])
    V[0] = start[0] + ma0 * gap / den
    V[1] = start[1] + ma1 * gap / den
    V[2] = start[2] + ma2 * gap / den
    iters, ok = _newton(V, vstar, px, py, c, m, I, eps, _null_basis(a), True, scale)
    _friction_impulse(V, px, py, c, eps * eps, imp)
    # multiplier of the row: M (V - v*) - impulse = a lam
    r0 = m * (V[0] - vstar[0]) - imp[0]
    r1 = m * (V[1] - vstar[1]) - imp[1]
    r2 = I * (V[2] - vstar[2]) - imp[2]
    lam = (r0 * a[0] + r1 * a[1] + r2 * a[2]) / (a[0] ** 2 + a[1] ** 2 + a[2] ** 2)
    return lam, iters, ok


@njit(cache=True)
def _friction_kernel(vstar, px, py, w, m, I, delta, cap, has_con, a, b, out):
    """One implicit friction step. ``delta = mu g dt``, ``cap = m delta`` (N s).

    Fills out[0:3] (velocity to hand on), out[3:6] (end-of-step velocity), out[6] (the
    contact row's multiplier). Returns (code, iterations, unconverged) with code 0 moving,
    1 stopped exactly, 2 constrained by the contact row.
    """
    out[:] = 0.0
    if delta <= 0.0:
        out[0:3] = vstar
        out[3:6] = vstar
        return 0, 0, 0
    c = w * cap
    eps = _EPS_REL * delta
    vnorm = math.sqrt(vstar[0] ** 2 + vstar[1] ** 2 + (I / m) * vstar[2] ** 2)
    scale = delta + vnorm
    V = np.empty(3)
    imp = np.empty(3)
    iters = 0
    bad = 0
    if has_con:
        _friction_impulse(vstar, px, py, c, 0.0, imp)
        explicit = np.array([vstar[0] + imp[0] / m, vstar[1] + imp[1] / m, vstar[2] + imp[2] / I])
        if b - (a[0] * explicit[0] + a[1] * explicit[1] + a[2] * explicit[2]) > 0.0:
            # the contact most likely pushes: the constrained problem first
            lam, it, ok = _solve_constrained(explicit, vstar, px, py, c, m, I, eps, scale, a, b, V, imp)
            iters += it
            bad += 0 if ok else 1
            if lam >= 0.0:
                out[0] = vstar[0] + imp[0] / m
                out[1] = vstar[1] + imp[1] / m
                out[2] = vstar[2] + imp[2] / I
                out[3:6] = V
                out[6] = lam
                return 2, iters, bad
    stopped, it, ok = _solve_free(vstar, px, py, c, m, I, eps, scale, V)
    iters += it
    bad += 0 if ok else 1
    if has_con and a[0] * V[0] + a[1] * V[1] + a[2] * V[2] < b:
        start = V.copy()
        lam, it, ok = _solve_constrained(start, vstar, px, py, c, m, I, eps, scale, a, b, V, imp)
        iters += it
        bad += 0 if ok else 1
        out[0] = vstar[0] + imp[0] / m
        out[1] = vstar[1] + imp[1] / m
        out[2] = vstar[2] + imp[2] / I
        out[3:6] = V
        out[6] = max(lam, 0.0)
        return 2, iters, bad
    out[0:3] = V
    out[3:6] = V
    return (1 if stopped else 0), iters, bad


def torque_bound(shape: ObjectShape) -> float:
    """(1/A) * integral over the footprint of |p| dA, m: the friction torque about the
    centroid of uniform pressure per unit mu m g (closed form for polygons)."""
    if isinstance(shape, PolygonShape):
        v = shape.vertices
        w = np.roll(v, -1, axis=0)
        total = 0.0
        for p, q in zip(v, w, strict=True):
            e = q - p
            # fan triangle (0, p, q): h/6 [tau sqrt(h^2+tau^2) + h^2 asinh(tau/h)] between ends
            length = float(np.hypot(*e))
            t = e / length
            h = abs(float(p[0] * q[1] - p[1] * q[0])) / length
            ta, tb = float(p @ t), float(q @ t)

            def prim(tau: float, h: float = h) -> float:
                return tau * math.hypot(h, tau) + h * h * math.asinh(tau / h)

            total += h / 6.0 * (prim(tb) - prim(ta))
        return total / shape.area
    if isinstance(shape, EllipseShape):
        # (1/3) closed integral |p| (p x dp) = (ab/3) int |p(t)| dt, periodic trapezoid
        t = np.linspace(0.0, 2 * math.pi, 4096, endpoint=False)
        r = np.hypot(shape.a * np.cos(t), shape.b * np.sin(t))
        return float(shape.a * shape.b / 3.0 * r.mean() * 2 * math.pi / shape.area)
    raise TypeError(f"unsupported shape {type(shape).__name__}")


# ---------------------------------------------------------------------------------------
# The backend
# ---------------------------------------------------------------------------------------


class PymunkSimulator(EngineSimulator):
    """Planar pushing in pymunk with implicit distributed support friction.

    See the module docstring for the model, the readout and the failure criteria.
    """

    name = "pymunk"
    settings = (
        Setting("dt", 5e-4, "s", "time step (rounded down so it divides the output interval)", minimum=1e-7),
        Setting(
            "support_points",
            1024,
            "",
            "number of support points carrying the weight (the realised number is close to it)",
            minimum=1,
        ),
        Setting(
            "support",
            "implicit",
            "",
            "support friction recipe: implicit (correct), or "
            "the naive pymunk joint recipes pivots and pivot_gear, for comparison",
            choices=("implicit", "pivots", "pivot_gear"),
        ),
        Setting(
            "coupling",
            "contact",
            "",
            "implicit recipe: solve support friction together "
            "with the finger contact's normal row (contact), or alone before pymunk's "
            "contact solve (none, first-order splitting error)",
            choices=("contact", "none"),
        ),
        Setting("iterations", 30, "", "pymunk solver iterations per step", minimum=1),
        Setting(
            "collision_slop",
            5e-5,
            "m",
            "overlap pymunk leaves uncorrected; above "
            "contact_margin (pymunk's default 0.1 is 10 cm in SI units)",
            minimum=0.0,
        ),
        Setting(
            "collision_bias",
            0.0017970074436457143,
            "",
            "pymunk's fraction of overlap beyond the slop left after 1 s (its default (1 - 0.1)^60)",
            minimum=0.0,
        ),
        Setting(
            "contact_margin",
            1e-5,
            "m",
            "the finger's collision disc is this much larger "
            "than the true one, and the true contact depth is steered to 0, so drift never "
            "drops the contact for a step",
            minimum=0.0,
        ),
        Setting("max_penetration", 2e-3, "m", "a true contact depth beyond this fails the run", minimum=0.0),
        REFERENCE_CHECK,
    )

    @classmethod
    def version(cls) -> str:
        import pymunk

        return str(pymunk.version)

    def unsupported(self, scenario: Scenario) -> str | None:
        if scenario.finger.shape != "disc":
            return "the pymunk backend models disc fingers only"
        n = scenario.duration / scenario.output_dt
        if abs(n - round(n)) > 1e-9 * max(1.0, n):
            return "the pymunk backend needs a push duration that is a whole number of output.dt"
        return None

    def _simulate(self, scenario: Scenario, settings: Mapping[str, Any]) -> Trajectory:
        return _Run(scenario, settings).run()


class _Run:
    """One push: builds the space, steps it, reads the contact out."""

    def __init__(self, scenario: Scenario, settings: Mapping[str, Any]) -> None:
        import pymunk

        self.pymunk = pymunk
        self.scenario = sc = scenario
        self.settings = dict(settings)
        self.obj = make_object(sc.object, file=sc.source)
        finger = make_finger(sc.finger)
        if not isinstance(finger, DiscFinger):
            raise BackendError("the pymunk backend models disc fingers only")
        self.finger = finger
        self.motion = FingerMotion.from_segments(sc.motion)

        # time grid: a whole number of steps per output interval
        self.n_out = max(1, int(np.round(sc.duration / sc.output_dt)))
        self.per_out = max(1, math.ceil(sc.output_dt / float(settings["dt"]) - 1e-9))
        self.dt = sc.output_dt / self.per_out
        self.n_steps = self.n_out * self.per_out
        self.t_steps = np.arange(self.n_steps + 2) * self.dt
        self.P = self.motion.position(self.t_steps)  # prescribed finger path at step times

        m = float(sc.object.mass)
        self.mass = m
        self.pressure = scenario_pressure(sc, self.obj)
        # centre of mass (body frame) and the moment about it, of the true shape
        self.com = np.array(self.pressure.com, dtype=float)
        self.shifted = self.pressure.shifted
        self.moment = m * self.pressure.gyration_sq
        self.mu = float(sc.plane.mu)
        self.g = float(sc.plane.g)
        self.margin = float(settings["contact_margin"])

        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.damping = 1.0
        space.iterations = int(settings["iterations"])
        space.collision_slop = float(settings["collision_slop"])
        space.collision_bias = float(settings["collision_bias"])
        space.sleep_time_threshold = float("inf")
        self.space = space

        x0, y0, th0 = initial_pose(finger, self.obj, sc.start.s0, float(finger.u_internal(sc.start.u0)))
        body = pymunk.Body(m, self.moment)
        if self.shifted:
            body.center_of_gravity = (float(self.com[0]), float(self.com[1]))
        # angle first: pymunk turns the body about its centre of gravity, keeping that fixed
        body.angle = th0
        body.position = (x0, y0)
        outline = engine_outline(self.obj)
        poly = pymunk.Poly(body, [(float(p[0]), float(p[1])) for p in outline], radius=0.0)
        # the engine outline of an ellipse lies inside it: close the initial gap (< 2e-6 m)
        # so the finger touches the outline at t = 0, as it touches the true shape
        poly.update(pymunk.Transform.translation(x0, y0).rotated(th0))
        q = poly.point_query((0.0, 0.0))
        gap = q.distance - float(finger.radius)
        if gap > 0.0:
            nx, ny = q.point.x / q.distance, q.point.y / q.distance
            x0, y0 = x0 - gap * nx, y0 - gap * ny
            body.position = (x0, y0)
        self.pose0 = (x0, y0, th0)
        poly.friction = 1.0  # arbiter friction = product: contact.mu
        poly.elasticity = 0.0
        fbody = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        fbody.position = (0.0, 0.0)
        circle = pymunk.Circle(fbody, float(finger.radius) + self.margin)
        circle.friction = float(sc.contact.mu)
        circle.elasticity = 0.0
        space.add(body, poly, fbody, circle)
        self.body, self.poly, self.fbody, self.circle = body, poly, fbody, circle

        pts, wts = pressure_support(self.obj, self.pressure, int(settings["support_points"]))
        self.n_support = len(pts)
        self.recipe = settings["support"]
        self.coupled = settings["coupling"] == "contact"
        self.friction: ImplicitSupportFriction | None = None
        if self.recipe == "implicit":
            # the solver's points are about the centre of mass
            self.friction = ImplicitSupportFriction(
                pts - self.com if self.shifted else pts, wts, mass=m, moment=self.moment, mu=self.mu, g=self.g
            )
        elif self.mu > 0.0:
            self._add_joints(pts, wts)

        self.k = 0  # the step being taken
        self.geometry: tuple | None = None  # this step's contact, read in the callback
        body.velocity_func = self._velocity_callback

    def _add_joints(self, pts: Array, wts: Array) -> None:
        pymunk = self.pymunk
        static = self.space.static_body
        mg = self.mu * self.mass * self.g
        if self.recipe == "pivots":
            for p, w in zip(pts, wts, strict=True):
                local = (float(p[0]), float(p[1]))
                joint = pymunk.PivotJoint(static, self.body, self.body.local_to_world(local), local)
                joint.max_bias = 0.0
                joint.max_force = float(w * mg)
                self.space.add(joint)
        else:
            cog = (float(self.com[0]), float(self.com[1]))
            pivot = pymunk.PivotJoint(static, self.body, tuple(self.body.local_to_world(cog)), cog)
            pivot.max_bias = 0.0
            pivot.max_force = mg
            gear = pymunk.GearJoint(static, self.body, self.body.angle, 1.0)
            gear.max_bias = 0.0
            gear.max_force = mg * torque_bound(self.obj)
            self.space.add(pivot, gear)

    # -- inside pymunk's step: positions are at t_k, contacts found, not yet solved -------
    def _velocity_callback(self, body, gravity, damping, dt) -> None:
        found: list = []
        body.each_arbiter(_arbiter_geometry, self.circle, found)
        geometry = found[0] if found else None
        fb = self.fbody
        fx, fy = fb.position
        tx, ty = self.P[self.k + 1]
        # the finger velocity the contact solve sees: the next step's mean velocity, plus
        # a depth correction along the normal that steers the true depth to 0
        vfx, vfy = (tx - fx) / dt, (ty - fy) / dt
        if geometry is not None:
            (nx, ny), _, depth = geometry
            corr = _DEPTH_GAIN * (depth - self.margin) / dt
            vfx += corr * nx
            vfy += corr * ny
        fb.velocity = (vfx, vfy)
        self.geometry = geometry
        if self.friction is None:
            return  # joints (or nothing) do the support friction; no other force acts
        vx, vy = body.velocity
        ang = body.angle
        c, s = math.cos(ang), math.sin(ang)
        vstar = np.array([c * vx + s * vy, -s * vx + c * vy, body.angular_velocity])
        constraint = None
        if self.coupled and geometry is not None:
            (nx, ny), (px, py), _ = geometry
            # the contact point relative to the centre of mass (the body's own velocity point)
            bx, by = body.local_to_world(body.center_of_gravity) if self.shifted else body.position
            rx, ry = px - bx, py - by
            a = np.array([c * nx + s * ny, -s * nx + c * ny, rx * ny - ry * nx])
            constraint = (a, nx * vfx + ny * vfy)
        V = self.friction.step(vstar, dt, constraint)
        body.velocity = (c * V[0] - s * V[1], s * V[0] + c * V[1])
        body.angular_velocity = float(V[2])

    def run(self) -> Trajectory:
        sc = self.scenario
        dt = self.dt
        body, fbody, space = self.body, self.fbody, self.space
        obj, finger = self.obj, self.finger
        is_poly = isinstance(obj, PolygonShape)
        verts = [(float(v[0]), float(v[1])) for v in obj.vertices] if is_poly else []
        max_pen = float(self.settings["max_penetration"])
        fangle = float(finger.angle)
        n_out, per_out = self.n_out, self.per_out

        # bounds of the failure checks
        tb = np.concatenate([self.motion.breaks, [self.t_steps[-1]]])
        vf_top = float(np.max(np.linalg.norm(self.motion.velocity(tb), axis=1)))
        v_cap = UNSTABLE_SPEED_FACTOR * vf_top + UNSTABLE_SPEED_FLOOR
        radius = obj.radius()

        t_out = np.arange(n_out + 1) * sc.output_dt
        fing = np.zeros((n_out + 1, 2))
        pose = np.zeros((n_out + 1, 3))
        u_out = np.full(n_out + 1, np.nan)
        s_out = np.full(n_out + 1, np.nan)
        mode_out = np.empty(n_out + 1, dtype=object)
        force_out = np.zeros(n_out + 1)

        x0, y0, th0 = self.pose0
        u0 = float(sc.start.u0)
        pose[0] = (x0, y0, math.degrees(th0))
        u_out[0] = u0
        s_out[0] = float(np.mod(sc.start.s0, obj.perimeter))
        mode_out[0] = obj.mode_at(sc.start.s0)
        n_seg = len(self.motion.acc)
        events = [
            Event(float(t), "segment", f"finger motion segment {i + 2} of {n_seg} starts")
            for i, t in enumerate(self.motion.breaks[1:-1])
        ]

        u_last = u0  # continuous u (deg) of the last contact
        mode_last: str | None = mode_out[0]
        feature_last = _feature_name(obj, sc.start.s0)
        in_contact = True
        pen_max = 0.0
        track_max = 0.0
        moving = False
        lx = ly = 0.0
        mode = mode_last

        for k in range(1, self.n_steps + 1):
            self.k = k
            # the mean velocity over the step: the position update lands on P(t_k)
            fx, fy = fbody.position
            fbody.velocity = ((self.P[k][0] - fx) / dt, (self.P[k][1] - fy) / dt)
            self.geometry = None
            space.step(dt)
            t = k * dt

            # -- state checks -----------------------------------------------------
            bx, by = body.position
            vx, vy = body.velocity
            w = body.angular_velocity
            ang = body.angle
            if not all(map(math.isfinite, (bx, by, vx, vy, w, ang))):
                raise BackendError(f"pymunk: non-finite object state at t = {t:.6g} s", kind="nan", t=t)
            speed = math.hypot(vx, vy)
            if speed > v_cap or abs(w) * radius > v_cap:
                raise BackendError(
                    f"pymunk: unstable step at t = {t:.6g} s: object speed {speed:.3g} m/s, "
                    f"angular speed {w:.3g} rad/s (bound {v_cap:.3g} m/s)",
                    kind="unstable",
                    t=t,
                )
            fx, fy = fbody.position
            px_, py_ = self.P[k]
            track_max = max(track_max, math.hypot(fx - px_, fy - py_))
            at_rest = vx == 0.0 and vy == 0.0 and w == 0.0
            if at_rest and moving:
                events.append(Event(t, "at_rest", "the object stopped"))
            moving = not at_rest

            # -- contact ----------------------------------------------------------
            geometry = self.geometry
            touching = False
            force = 0.0
            if geometry is not None:
                (nx, ny), (cx, cy), depth = geometry
                depth -= self.margin  # true depth: > 0 penetrating, < 0 a gap
                imp: list = []
                fbody.each_arbiter(_arbiter_impulse, self.circle, imp)
                jn = abs(imp[0][0] * nx + imp[0][1] * ny) if imp else 0.0
                touching = jn > 0.0 or depth >= -CONTACT_GAP_TOL
                if touching:
                    pen_max = max(pen_max, depth)
                    if depth > max_pen:
                        raise BackendError(
                            f"pymunk: penetration {depth:.3g} m beyond max_penetration "
                            f"{max_pen:.3g} m at t = {t:.6g} s",
                            kind="penetration",
                            t=t,
                        )
                    force = jn / dt
            if k <= per_out:
                # row 0: the mean force over the first output interval (a step's impulse
                # there still carries the start from rest)
                force_out[0] += force / per_out
            if touching:
                u_raw = math.degrees(math.atan2(cy - fy, cx - fx) - fangle)
                u_last = u_last + math.remainder(u_raw - u_last, 360.0)
                c, s = math.cos(ang), math.sin(ang)
                lx = c * (cx - bx) + s * (cy - by)
                ly = -s * (cx - bx) + c * (cy - by)
                mode, vertex = "smooth", -1
                if is_poly:
                    mode = "edge"
                    for j, (qx, qy) in enumerate(verts):
                        if math.hypot(lx - qx, ly - qy) <= VERTEX_TOL_M:
                            mode, vertex = "vertex", j
                            break
                if not in_contact:
                    events.append(Event(t, "recontact", f"the finger touches the object again ({mode})"))
                    in_contact = True
                if mode != mode_last and mode != "smooth":
                    if vertex >= 0:
                        feature = f"vertex {vertex}"
                    else:
                        feature = f"edge {obj.edge_of(float(obj.s_of_point(np.array([lx, ly]))))}"
                    if mode_last is not None:
                        kind = "edge_to_vertex" if mode == "vertex" else "vertex_to_edge"
                        events.append(Event(t, kind, f"{feature_last} -> {feature}"))
                    feature_last = feature
                mode_last = mode
            else:
                if in_contact:
                    events.append(Event(t, "contact_lost", "the finger left the object"))
                    in_contact = False
                    mode_last = None
                self._check_tunnelling(t, k)

            if k % per_out == 0:
                i = k // per_out
                fing[i] = (fx, fy)
                pose[i] = (bx, by, math.degrees(ang))
                force_out[i] = force
                if touching:
                    if is_poly:
                        u_out[i] = u_last
                        s_out[i] = float(obj.s_of_point(np.array([lx, ly])))
                    else:
                        u_true, s_out[i] = self._smooth_contact(fx, fy, bx, by, ang)
                        u_out[i] = u_last + math.remainder(u_true - u_last, 360.0)
                    mode_out[i] = mode
                else:
                    mode_out[i] = "none"

        meta: dict[str, Any] = {
            "engine": "pymunk",
            "engine_version": PymunkSimulator.version(),
            "chipmunk_version": str(self.pymunk.chipmunk_version),
            "penetration_max_m": pen_max,
            "tracking_error_max_m": track_max,
            "support_points": self.n_support,
            "support_pressure": self.pressure.kind,
            "dt_effective_s": dt,
            "steps": self.n_steps,
        }
        if self.friction is not None:
            meta["friction_solver"] = dict(self.friction.stats)
        return Trajectory(
            t=t_out,
            finger=fing,
            pose=pose,
            u=u_out,
            s=s_out,
            contact=mode_out,
            normal_force=force_out,
            backend="pymunk",
            scenario=sc.name,
            events=tuple(sorted(events, key=lambda e: e.t)),
            meta=meta,
        )

    def _smooth_contact(self, fx: float, fy: float, bx: float, by: float, ang: float) -> tuple[float, float]:
        """(u deg, s m) of the true ellipse's point nearest the finger centre at these poses.

        The engine's 128-gon has facet normals, which would quantise u by up to half a
        facet's turn; the poses are the engine's, only the readout uses the true shape.
        """
        c, s = math.cos(ang), math.sin(ang)
        rel = (fx - bx, fy - by)
        local = np.array([c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1]])
        s_c = float(self.obj.s_of_point(local))
        p = self.obj.point(s_c)
        wx = bx + c * p[0] - s * p[1]
        wy = by + s * p[0] + c * p[1]
        u = math.degrees(math.atan2(wy - fy, wx - fx) - float(self.finger.angle))
        return u, s_c

    def _check_tunnelling(self, t: float, k: int) -> None:
        """Fail when the finger passed through the object during a step without contact.
        Losing the object is judged against the analytic model after the run
        (:class:`pushpose.engines.common.EngineSimulator`): on a frictionless plane or at a
        vertex the exact model loses contact too while the finger still pushes."""
        fx, fy = self.fbody.position
        prev = self.P[k - 1]
        # tunnelling: the finger's half-radius disc swept through the object this step
        hit = self.poly.segment_query((float(prev[0]), float(prev[1])), (fx, fy), 0.5 * self.finger.radius)
        if hit is not None and hit.shape is not None:
            raise BackendError(
                f"pymunk: the finger passed through the object at t = {t:.6g} s", kind="lost_contact", t=t
            )


def _arbiter_geometry(arbiter, finger_shape, out: list) -> None:
    """Append (normal into the object, contact point on the object, overlap) for the finger."""
    a, b = arbiter.shapes
    if a is not finger_shape and b is not finger_shape:
        return
    cps = arbiter.contact_point_set
    if not cps.points:
        return
    nx, ny = cps.normal  # from shapes[0] to shapes[1]
    pt = min(cps.points, key=lambda p: p.distance)
    if a is finger_shape:
        out.append(((nx, ny), (pt.point_b.x, pt.point_b.y), -pt.distance))
    else:
        out.append(((-nx, -ny), (pt.point_a.x, pt.point_a.y), -pt.distance))


def _arbiter_impulse(arbiter, finger_shape, out: list) -> None:
    """Append the total impulse of the finger's arbiter in the last step (N s)."""
    a, b = arbiter.shapes
    if a is finger_shape or b is finger_shape:
        out.append(tuple(arbiter.total_impulse))


def _feature_name(obj: ObjectShape, s: float) -> str:
    if isinstance(obj, PolygonShape):
        return f"edge {obj.edge_of(float(np.mod(s, obj.perimeter)))}"
    return "boundary"
