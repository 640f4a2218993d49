"""Implicit (backward-Euler) Coulomb support friction of N points on one rigid body.

See :mod:`pushpose.engines.pymunk` for the formulation and how it couples to the finger
contact. The kernel is compiled with numba.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

try:
    from numba import njit
except ImportError:  # pragma: no cover - numba is a dependency; plain Python still works

    def njit(*args, **kwargs):
        if args and callable(args[0]):
            return args[0]
        return lambda func: func


__all__ = ["ImplicitSupportFriction"]

Array = NDArray[np.float64]

#: Smoothing speed of |v| in the friction solver, relative to mu g dt.
_EPS_REL = 1e-6
_MAX_NEWTON = 60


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
