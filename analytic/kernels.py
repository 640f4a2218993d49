"""The compiled contact-motion model: curves, the paper's ODEs, and the start from rest.

State (8,): ``x, y`` centroid (m), ``theta`` (rad), ``vx, vy`` (m/s), ``omega`` (rad/s),
``u`` (finger parameter: rad, or m for a line), ``s`` (object parameter: arc length m on a
polygon edge, parametric angle rad on an ellipse).

Contact modes: ``EDGE`` (polygon edge ``k``), ``VERTEX`` (polygon vertex ``k`` sliding on
the finger), ``SMOOTH`` (ellipse), ``FREE`` (no contact: the object slides freely).

Equations (derivation in ``docs/physics.md``; 2-D cross a x b = a_x b_y - a_y b_x and a
scalar "crossed" with a vector means omega J v):

* contact kinematics, the paper's (7) and (8): s_dot and u_dot from the velocity state;
  at a vertex s is fixed and (8) alone gives u_dot;
* dynamics, the paper's (10) and (13) with the contact tangent normalised ("paper"
  formulation), or the same Newton-Euler equations solved for the contact multiplier
  lambda together with the differentiated normal-contact constraint (12) ("multiplier"
  formulation). Both are exact; the paper's divides by beta'.beta, which vanishes when the
  contact normal passes through the centroid, so ``paper`` switches to the multiplier form
  when |beta_hat'.beta| < PAPER_SWITCH * eta. At beta'.beta = 0 the multiplier form is the
  paper's degenerate case (14)-(15).
* friction per unit mass: force -(mu g / A) R Fint, torque -(mu g / A) Tint
  (:mod:`pushpose.analytic.friction`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from pushpose.analytic.friction import FrictionPacked, friction_eval

EDGE = 0
VERTEX = 1
SMOOTH = 2
FREE = 3

FINGER_DISC = 0
FINGER_ELLIPSE = 1
FINGER_LINE = 2

FORM_PAPER = 0
FORM_MULTIPLIER = 1

FS_NONE = 0
FS_SLIDE_POS = 1
FS_SLIDE_NEG = -1
FS_STICK = 2

#: The paper formulation hands over to the multiplier form below this |beta_hat'.beta| / eta.
PAPER_SWITCH = 0.05


class KernelModel(NamedTuple):
    """A scenario as the compiled kernels take it (built by
    :func:`pushpose.analytic.model.build_model`; numba types it as a named tuple, so fields
    are read by name at no cost). Lengths in the kernel frame (origin at the centre of mass).
    """

    #: FINGER_DISC, FINGER_ELLIPSE or FINGER_LINE
    finger_kind: int
    #: (4,) (p1, p2, cos angle, sin angle), see :func:`finger_curve`
    finger_params: np.ndarray
    #: 0 polygon, 1 ellipse
    object_kind: int
    #: (n, 2) polygon vertices, m; an ellipse's semi-axes (1, 2), m
    verts: np.ndarray
    #: (n + 1,) arc length at each polygon vertex, m (zeros for an ellipse)
    S: np.ndarray
    #: the support-friction quadrature (:class:`pushpose.analytic.friction.FrictionPacked`)
    friction: FrictionPacked
    #: squared radius of gyration about the centre of mass, m^2
    eta2: float
    #: plane mu g / area, 1/s^2
    mug_over_area: float
    #: (m + 1,) times of the finger motion's segment breaks, s
    breaks: np.ndarray
    #: (m, 2) finger acceleration per segment, m/s^2
    acc: np.ndarray
    #: (m, 2) finger position at each segment's start, m
    p0: np.ndarray
    #: (m, 2) finger velocity at each segment's start, m/s
    v0: np.ndarray
    #: Coulomb coefficient at the finger contact
    mu_c: float


@njit(cache=True)
def finger_curve(fkind, fp, u):
    """alpha, alpha', alpha'' and the outward unit normal at u, world axes.

    ``fp`` = (p1, p2, cos(angle), sin(angle)): disc (r, -), ellipse (a, b), line (L, -).
    Returns a tuple of 8 floats: ax, ay, a1x, a1y, a2x, a2y, nx, ny.
    """
    c = fp[2]
    s = fp[3]
    if fkind == FINGER_DISC:
        r = fp[0]
        cu = math.cos(u)
        su = math.sin(u)
        lx, ly = r * cu, r * su
        l1x, l1y = -r * su, r * cu
        l2x, l2y = -r * cu, -r * su
        nx, ny = cu, su
    elif fkind == FINGER_ELLIPSE:
        a = fp[0]
        b = fp[1]
        cu = math.cos(u)
        su = math.sin(u)
        lx, ly = a * cu, b * su
        l1x, l1y = -a * su, b * cu
        l2x, l2y = -a * cu, -b * su
        nn = math.hypot(b * cu, a * su)
        nx, ny = b * cu / nn, a * su / nn
    else:
        lx, ly = u, 0.0
        l1x, l1y = 1.0, 0.0
        l2x, l2y = 0.0, 0.0
        nx, ny = 0.0, 1.0
    return (
        c * lx - s * ly,
        s * lx + c * ly,
        c * l1x - s * l1y,
        s * l1x + c * l1y,
        c * l2x - s * l2y,
        s * l2x + c * l2y,
        c * nx - s * ny,
        s * nx + c * ny,
    )


@njit(cache=True)
def object_curve(okind, verts, S, mode, k, s):
    """beta, beta', beta'' in the body frame (6 floats); at a vertex beta' = beta'' = 0."""
    if okind == 0:
        n = verts.shape[0]
        ax = verts[k, 0]
        ay = verts[k, 1]
        if mode == VERTEX:
            return ax, ay, 0.0, 0.0, 0.0, 0.0
        j = k + 1 if k + 1 < n else 0
        ex = verts[j, 0] - ax
        ey = verts[j, 1] - ay
        length = S[k + 1] - S[k]
        tx = ex / length
        ty = ey / length
        d = s - S[k]
        return ax + d * tx, ay + d * ty, tx, ty, 0.0, 0.0
    a = verts[0, 0]
    b = verts[0, 1]
    c = math.cos(s)
    sn = math.sin(s)
    return a * c, b * sn, -a * sn, b * c, -a * c, -b * sn


@njit(cache=True)
def finger_motion(breaks, acc, p0, v0, t):
    """Finger position, velocity and acceleration at t (6 floats), piecewise-constant acc."""
    n = acc.shape[0]
    k = 0
    while k + 1 < n and t >= breaks[k + 1]:
        k += 1
    tau = t - breaks[k]
    ax = acc[k, 0]
    ay = acc[k, 1]
    vx = v0[k, 0] + ax * tau
    vy = v0[k, 1] + ay * tau
    px = p0[k, 0] + v0[k, 0] * tau + 0.5 * ax * tau * tau
    py = p0[k, 1] + v0[k, 1] * tau + 0.5 * ay * tau * tau
    return px, py, vx, vy, ax, ay


@njit(cache=True)
def support_friction(fr, mug_over_area, theta, vx, vy, w):
    """Per-unit-mass friction force (world) and torque: (fx, fy, tau), m/s^2 and m^2/s^2."""
    if mug_over_area == 0.0:  # frictionless plane
        return 0.0, 0.0, 0.0
    c = math.cos(theta)
    s = math.sin(theta)
    vbx = c * vx + s * vy
    vby = -s * vx + c * vy
    fbx, fby, tq, _ = friction_eval(fr, vbx, vby, w)
    return (
        -mug_over_area * (c * fbx - s * fby),
        -mug_over_area * (s * fbx + c * fby),
        -mug_over_area * tq,
    )


@njit(cache=True)
def contact_dynamics(t, y, mode, k, fs, model, form, out):
    """Time derivative of the state; returns (lambda, phi, slip, consistent).

    ``fs`` is the finger-contact friction state: ``FS_NONE`` (frictionless, the paper's
    model), ``FS_SLIDE_POS``/``FS_SLIDE_NEG`` (sliding with the object's contact point moving
    along +/- the finger's tangent relative to it; Coulomb friction -fs mu_c lambda along
    that tangent), ``FS_STICK`` (no slip: a second constraint with multiplier phi).
    lambda and phi are the normal and tangential contact forces per unit mass (m/s^2,
    phi along the finger's unit tangent alpha'/|alpha'|); slip is the tangential velocity of
    the object's contact point relative to the finger (m/s); consistent is 0.0 when the
    sliding equations have no solution pressing the contact (a Painleve-type case).
    """
    # every field read once, up front (numba then keeps them in registers)
    fkind = model.finger_kind
    fp = model.finger_params
    okind = model.object_kind
    verts = model.verts
    S = model.S
    fr = model.friction
    eta2 = model.eta2
    mug_a = model.mug_over_area
    breaks = model.breaks
    acc = model.acc
    p0 = model.p0
    v0 = model.v0
    mu_c = model.mu_c
    theta = y[2]
    vx = y[3]
    vy = y[4]
    w = y[5]
    _, _, vfx, vfy, afx, afy = finger_motion(breaks, acc, p0, v0, t)
    fx_, fy_, tau_ = support_friction(fr, mug_a, theta, vx, vy, w)
    out[0] = vx
    out[1] = vy
    out[2] = w
    if mode == FREE:
        out[3] = fx_
        out[4] = fy_
        out[5] = tau_ / eta2
        out[6] = 0.0
        out[7] = 0.0
        return 0.0, 0.0, 0.0, 1.0

    _, _, a1x, a1y, a2x, a2y, nfx, nfy = finger_curve(fkind, fp, y[6])
    bx, by, b1x, b1y, b2x, b2y = object_curve(okind, verts, S, mode, k, y[7])
    c = math.cos(theta)
    sn = math.sin(theta)
    rx = c * bx - sn * by  # R beta: contact point relative to the centroid, world
    ry = sn * bx + c * by
    # velocity of the object's material point at the contact, relative to the finger
    relx = vx - w * ry - vfx
    rely = vy + w * rx - vfy
    a1sq = a1x * a1x + a1y * a1y
    a1n = math.sqrt(a1sq)
    p_rel = a1x * relx + a1y * rely
    if mode == VERTEX:
        sdot = 0.0
        udot = p_rel / a1sq
        tx = -nfy  # a unit tangent of the contact (perpendicular to the normal force)
        ty = nfx
        t1x = 0.0
        t1y = 0.0
    else:
        t1x = c * b1x - sn * b1y  # R beta'
        t1y = sn * b1x + c * b1y
        t2x = c * b2x - sn * b2y  # R beta''
        t2y = sn * b2x + c * b2y
        a1_dot_t = a1x * t1x + a1y * t1y
        a2_x_t = a2x * t1y - a2y * t1x
        a1_x_t2 = a1x * t2y - a1y * t2x
        # the paper's (7) and (8)
        sdot = -(a1_dot_t * w * a1sq + a2_x_t * p_rel) / (a1_dot_t * a2_x_t + a1sq * a1_x_t2)
        udot = (p_rel + a1_dot_t * sdot) / a1sq
        tn = math.hypot(t1x, t1y)
        tx = t1x / tn
        ty = t1y / tn
    # right-hand side b of the differentiated normal constraint (12): alpha' x a + (alpha'.r) wdot = b
    dvx = vfx - vx
    dvy = vfy - vy
    a1_dot_r = a1x * rx + a1y * ry
    b = (
        udot * (a2x * dvy - a2y * dvx)
        + (a1x * afy - a1y * afx)
        - (udot * (a2x * rx + a2y * ry) + a1x * (-w * ry + t1x * sdot) + a1y * (w * rx + t1y * sdot)) * w
    )
    a1_x_f = a1x * fy_ - a1y * fx_
    rhs_n = b - a1_x_f - a1_dot_r * tau_ / eta2
    slip = p_rel / a1n
    phi = 0.0
    consistent = 1.0
    beta_dot = rx * tx + ry * ty  # beta_hat' . beta, the paper's degenerate denominator
    if fs == FS_NONE and form == FORM_PAPER and abs(beta_dot) > PAPER_SWITCH * math.sqrt(eta2):
        # G = -mu g Gamma / A per unit mass, with Gamma of the paper's (9) written through
        # the force and torque integrals: Gamma = (beta'.beta) int v_hat - (int p x v_hat) J R beta'
        gx_ = beta_dot * fx_ + tau_ * ty
        gy_ = beta_dot * fy_ - tau_ * tx
        a1_x_g = a1x * gy_ - a1y * gx_
        a1_dot_tt = a1x * tx + a1y * ty
        # the paper's (13), then (10)
        wdot = (b - a1_x_g / beta_dot) / (a1_dot_r + eta2 * a1_dot_tt / beta_dot)
        ax_ = (eta2 * wdot * (-ty) + gx_) / beta_dot
        ay_ = (eta2 * wdot * tx + gy_) / beta_dot
        lam = (ax_ - fx_) * nfx + (ay_ - fy_) * nfy
    elif fs == FS_STICK:
        # no slip: the tangential constraint d/dt (alpha' . v_rel) = 0 adds a multiplier phi
        # along the finger tangent tc = alpha'/|alpha'|
        tcx = a1x / a1n
        tcy = a1y / a1n
        # alpha' . J r, and the rest of d/dt (alpha' . v_rel)
        a1_dot_jr = -a1x * ry + a1y * rx
        jrdx = -w * rx - t1y * sdot  # J (w J r + R beta' sdot)
        jrdy = -w * ry + t1x * sdot
        b_t = (a1x * afx + a1y * afy) - udot * (a2x * relx + a2y * rely) - w * (a1x * jrdx + a1y * jrdy)
        r_x_n = rx * nfy - ry * nfx
        r_x_t = rx * tcy - ry * tcx
        m11 = (a1x * nfy - a1y * nfx) + a1_dot_r * r_x_n / eta2
        m12 = (a1x * tcy - a1y * tcx) + a1_dot_r * r_x_t / eta2
        m21 = (a1x * nfx + a1y * nfy) + a1_dot_jr * r_x_n / eta2
        m22 = (a1x * tcx + a1y * tcy) + a1_dot_jr * r_x_t / eta2
        rhs_t = b_t - (a1x * fx_ + a1y * fy_) - a1_dot_jr * tau_ / eta2
        det = m11 * m22 - m12 * m21
        lam = (rhs_n * m22 - m12 * rhs_t) / det
        phi = (m11 * rhs_t - m21 * rhs_n) / det
        ax_ = lam * nfx + phi * tcx + fx_
        ay_ = lam * nfy + phi * tcy + fy_
        wdot = (lam * r_x_n + phi * r_x_t + tau_) / eta2
    else:
        # frictionless (multiplier form) or sliding: the force lies along d = n_f - fs mu_c tc
        sgn = 0.0 if fs == FS_NONE else (1.0 if fs == FS_SLIDE_POS else -1.0)
        dx = nfx - sgn * mu_c * a1x / a1n
        dy = nfy - sgn * mu_c * a1y / a1n
        r_x_d = rx * dy - ry * dx
        denom = (a1x * dy - a1y * dx) + a1_dot_r * r_x_d / eta2
        denom0 = (a1x * nfy - a1y * nfx) + a1_dot_r * (rx * nfy - ry * nfx) / eta2
        if denom * denom0 <= 1e-12 * denom0 * denom0:
            consistent = 0.0  # friction makes the contact pull itself in: no sliding solution
        lam = rhs_n / denom
        phi = -sgn * mu_c * lam
        ax_ = lam * dx + fx_
        ay_ = lam * dy + fy_
        wdot = (lam * r_x_d + tau_) / eta2
    out[3] = ax_
    out[4] = ay_
    out[5] = wdot
    out[6] = udot
    out[7] = sdot
    return lam, phi, slip, consistent


@njit(cache=True)
def _gauss_objective(z, model, theta, mug_a):
    """Psi per unit mass and its gradient (3,) at z = (ax, ay, wdot), at rest."""
    eta2 = model.eta2
    c = math.cos(theta)
    s = math.sin(theta)
    abx = c * z[0] + s * z[1]
    aby = -s * z[0] + c * z[1]
    fbx, fby, tq, ph = friction_eval(model.friction, abx, aby, z[2])
    psi = 0.5 * (z[0] * z[0] + z[1] * z[1] + eta2 * z[2] * z[2]) + mug_a * ph
    g0 = z[0] + mug_a * (c * fbx - s * fby)
    g1 = z[1] + mug_a * (s * fbx + c * fby)
    g2 = eta2 * z[2] + mug_a * tq
    return psi, g0, g1, g2


@njit(cache=True)
def _start_geometry(y0, mode, k, model):
    """At the start: finger tangent alpha', its normal, and the contact point R beta (world)."""
    theta = y0[2]
    _, _, a1x, a1y, _, _, nfx, nfy = finger_curve(model.finger_kind, model.finger_params, y0[6])
    bx, by, _, _, _, _ = object_curve(model.object_kind, model.verts, model.S, mode, k, y0[7])
    c = math.cos(theta)
    sn = math.sin(theta)
    rx = c * bx - sn * by
    ry = sn * bx + c * by
    return a1x, a1y, nfx, nfy, rx, ry


@njit(cache=True)
def _gauss_gradient(z, model, theta, mug_a):
    """grad Psi (3,) at z (m/s^2, m/s^2, m^2/s^2)."""
    _, g0, g1, g2 = _gauss_objective(z, model, theta, mug_a)
    return np.array([g0, g1, g2])


@njit(cache=True)
def _gauss_hessian(z, model, theta, mug_a, step):
    """Hessian (3, 3) of Psi at z: diag(1, 1, eta^2) on a frictionless plane, else central
    differences (``step`` m/s^2 in the M-norm) of Psi's closed-form gradient, symmetrised."""
    eta2 = model.eta2
    hess = np.zeros((3, 3))
    if mug_a == 0.0:
        hess[0, 0] = 1.0
        hess[1, 1] = 1.0
        hess[2, 2] = eta2
        return hess
    for j in range(3):
        hj = step if j < 2 else step / math.sqrt(eta2)
        zp = z.copy()
        zm = z.copy()
        zp[j] += hj
        zm[j] -= hj
        hess[:, j] = (_gauss_gradient(zp, model, theta, mug_a) - _gauss_gradient(zm, model, theta, mug_a)) / (
            2.0 * hj
        )
    return 0.5 * (hess + hess.T)


@njit(cache=True)
def _kkt_residual(z, lam, model, theta, mug_a, D, C, b, weights):
    """Weighted residual (3 + m,) of grad Psi(z) = D lam, C^T z = b (every row m/s^2)."""
    m = lam.shape[0]
    g = _gauss_gradient(z, model, theta, mug_a)
    r = np.empty(3 + m)
    for i in range(3):
        acc = g[i]
        for j in range(m):
            acc -= D[i, j] * lam[j]
        r[i] = acc * weights[i]
    for j in range(m):
        r[3 + j] = (C[0, j] * z[0] + C[1, j] * z[1] + C[2, j] * z[2] - b[j]) * weights[3 + j]
    return r


@njit(cache=True)
def _damped_newton(z, lam, model, theta, D, C, b, tol):
    """Solve the start-from-rest conditions grad Psi(z) = D lam, C^T z = b by damped Newton.

    ``z`` (3,) accelerations (ax, ay, wdot) and ``lam`` (m,) multipliers: the initial guess.
    ``D`` (3, m) the directions of the contact forces in (force, torque) space, ``C`` (3, m)
    and ``b`` (m,) the linear contact constraints on z. The Jacobian is exact except the
    friction part of Psi's Hessian (central differences of its closed-form gradient); each
    Newton step is halved until the residual norm falls (Armijo). Rows are weighted to
    m/s^2 (torque row by 1/eta, constraint row j by 1/|C_j|_M^-1). Converged when the
    residual norm <= ``tol`` (m/s^2), or stagnates at rounding below 1e3 ``tol``.
    Returns (z, lam, iterations), iterations -1 when it did not converge.
    """
    mug_a = model.mug_over_area
    eta2 = model.eta2
    m = lam.shape[0]
    n = 3 + m
    weights = np.ones(n)
    weights[2] = 1.0 / math.sqrt(eta2)
    for j in range(m):
        weights[3 + j] = 1.0 / math.sqrt(C[0, j] ** 2 + C[1, j] ** 2 + C[2, j] ** 2 / eta2)
    scale = math.sqrt(z[0] * z[0] + z[1] * z[1] + eta2 * z[2] * z[2]) + 1e-300
    r = _kkt_residual(z, lam, model, theta, mug_a, D, C, b, weights)
    rn = math.sqrt(np.sum(r * r))
    jac = np.zeros((n, n))
    for j in range(m):
        for i in range(3):
            jac[i, 3 + j] = -D[i, j] * weights[i]
            jac[3 + j, i] = C[i, j] * weights[3 + j]
    iters = 0
    while iters < 100:
        if rn <= tol:
            return z, lam, iters
        hess = _gauss_hessian(z, model, theta, mug_a, 1e-6 * scale)
        for i in range(3):
            for j in range(3):
                jac[i, j] = hess[i, j] * weights[i]
        step = np.linalg.solve(jac, -r)
        t = 1.0
        improved = False
        for _ in range(40):
            zn = z + t * step[:3]
            ln = lam + t * step[3:]
            rnew = _kkt_residual(zn, ln, model, theta, mug_a, D, C, b, weights)
            rnn = math.sqrt(np.sum(rnew * rnew))
            if rnn < (1.0 - 1e-4 * t) * rn:
                improved = True
                break
            t *= 0.5
        if not improved:
            break
        z, lam, r, rn = zn, ln, rnew, rnn
        iters += 1
    return z, lam, (iters if rn <= 1e3 * tol else -1)


@njit(cache=True)
def _start_tolerance(model, z):
    """Residual tolerance of the start from rest, m/s^2: rounding of |z| and of mu g."""
    scale = math.sqrt(z[0] * z[0] + z[1] * z[1] + model.eta2 * z[2] * z[2]) + 1e-300
    return 1e-12 * (scale + model.mug_over_area * model.friction.area_w.sum())


@njit(cache=True)
def _min_norm_point(C, b, eta2):
    """The z (3,) of least M-norm (M = diag(1, 1, eta^2)) with C^T z = b, C (3, m), and its
    multipliers (m,): the frictionless solution."""
    m = C.shape[1]
    minv = np.array([1.0, 1.0, 1.0 / eta2])
    gram = np.zeros((m, m))
    for i in range(m):
        for j in range(m):
            gram[i, j] = np.sum(C[:, i] * C[:, j] * minv)
    lam = np.linalg.solve(gram, b)
    z = np.zeros(3)
    for j in range(m):
        z += minv * C[:, j] * lam[j]
    return z, lam


@njit(cache=True)
def initial_accelerations(y0, mode, k, model):
    """Accelerations (ax, ay, wdot, lambda, iterations) at the start from rest.

    Gauss's principle with Coulomb friction: (a, wdot) minimises the strictly convex
    Psi = 1/2 (|a|^2 + eta^2 wdot^2) + (mu g / A) int |a + wdot J p| dA on the plane of the
    contact constraint alpha' x a + (alpha'.r) wdot = alpha' x a_f. Its stationarity
    condition (grad Psi along the constraint's normal) is the dynamics with friction opposing
    the acceleration field, which is the paper's fixed point (16)-(18); solved by
    :func:`_damped_newton` from the frictionless solution. ``iterations`` is negative when
    Newton did not converge.
    """
    mug_a = model.mug_over_area
    theta = y0[2]
    a1x, a1y, nfx, nfy, rx, ry = _start_geometry(y0, mode, k, model)
    afx = model.acc[0, 0]
    afy = model.acc[0, 1]
    C = np.empty((3, 1))
    C[0, 0], C[1, 0], C[2, 0] = -a1y, a1x, a1x * rx + a1y * ry
    b = np.array([a1x * afy - a1y * afx])
    z, mult = _min_norm_point(C, b, model.eta2)
    iters = 0
    if mug_a > 0.0:
        z, mult, iters = _damped_newton(z, mult, model, theta, C, C, b, _start_tolerance(model, z))
    # multiplier from the Newton equation along the finger normal
    _, g0, g1, _ = _gauss_objective(z, model, theta, mug_a)
    lam = g0 * nfx + g1 * nfy
    return z[0], z[1], z[2], lam, iters


@njit(cache=True)
def seeded_state(y0, ax, ay, wdot, delay):
    """The state at t = delay after a start from rest with accelerations (ax, ay, wdot):
    positions to second order, velocities to first (the integration starts there, where the
    friction directions are those of the velocity field)."""
    y = y0.copy()
    y[0] += 0.5 * ax * delay * delay
    y[1] += 0.5 * ay * delay * delay
    y[2] += 0.5 * wdot * delay * delay
    y[3] = ax * delay
    y[4] = ay * delay
    y[5] = wdot * delay
    return y


START_OK = 0
START_NO_MODE = 1  # no consistent contact mode from rest (Painleve-type)
START_NOT_UNIQUE = 2  # several consistent modes (Painleve-type)
START_NO_CONVERGENCE = 3


@njit(cache=True)
def _stick_start(y0, mode, k, model):
    """Gauss's principle where both the normal and the no-slip constraints hold (a line in
    z-space), by :func:`_damped_newton` from the constraints' least-norm point.
    Returns (ax, ay, wdot, lambda, phi, converged)."""
    mug_a = model.mug_over_area
    theta = y0[2]
    a1x, a1y, nfx, nfy, rx, ry = _start_geometry(y0, mode, k, model)
    afx, afy = model.acc[0, 0], model.acc[0, 1]
    C = np.empty((3, 2))
    C[0, 0], C[1, 0], C[2, 0] = -a1y, a1x, a1x * rx + a1y * ry  # normal: alpha' x a + ...
    C[0, 1], C[1, 1], C[2, 1] = a1x, a1y, -a1x * ry + a1y * rx  # no slip: alpha' . (a + wdot J r)
    b = np.array([a1x * afy - a1y * afx, a1x * afx + a1y * afy])
    z, mult = _min_norm_point(C, b, model.eta2)
    converged = True
    if mug_a > 0.0:
        z, mult, iters = _damped_newton(z, mult, model, theta, C, C, b, _start_tolerance(model, z))
        converged = iters >= 0
    _, g0, g1, _ = _gauss_objective(z, model, theta, mug_a)
    # grad Psi = lambda (n_f, r x n_f) + phi (t_c, r x t_c): read both off the force part
    a1n = math.hypot(a1x, a1y)
    lam = g0 * nfx + g1 * nfy
    phi = (g0 * a1x + g1 * a1y) / a1n
    return z[0], z[1], z[2], lam, phi, converged


@njit(cache=True)
def _slide_start(y0, mode, k, model, sgn, z0, lam0):
    """The start from rest sliding with slip direction ``sgn``: grad Psi(z) = lambda (d, r x d)
    and alpha' x a + (alpha'.r) wdot = alpha' x a_f, with d = n_f - sgn mu_c t_c, by
    :func:`_damped_newton` from (z0, lam0). Returns (ax, ay, wdot, lambda, slip
    acceleration, converged)."""
    mu_c = model.mu_c
    theta = y0[2]
    a1x, a1y, nfx, nfy, rx, ry = _start_geometry(y0, mode, k, model)
    a1n = math.hypot(a1x, a1y)
    afx, afy = model.acc[0, 0], model.acc[0, 1]
    dx = nfx - sgn * mu_c * a1x / a1n
    dy = nfy - sgn * mu_c * a1y / a1n
    D = np.empty((3, 1))
    D[0, 0], D[1, 0], D[2, 0] = dx, dy, rx * dy - ry * dx
    C = np.empty((3, 1))
    C[0, 0], C[1, 0], C[2, 0] = -a1y, a1x, a1x * rx + a1y * ry
    b = np.array([a1x * afy - a1y * afx])
    z = np.array([z0[0], z0[1], z0[2]])
    tol = _start_tolerance(model, z) + 1e-12 * abs(lam0)
    z, mult, iters = _damped_newton(z, np.array([lam0]), model, theta, D, C, b, tol)
    slip_acc = (a1x * z[0] + a1y * z[1] + (-a1x * ry + a1y * rx) * z[2] - (a1x * afx + a1y * afy)) / a1n
    return z[0], z[1], z[2], mult[0], slip_acc, iters >= 0


@njit(cache=True)
def start_from_rest(y0, mode, k, model):
    """Accelerations and the finger-contact mode at the start from rest.

    Returns (ax, ay, wdot, lambda, phi, fs, status). Frictionless finger: Gauss's principle
    (:func:`initial_accelerations`), fs = FS_NONE. With finger friction every mode is tried:
    sticking (Gauss's principle with the no-slip constraint too: consistent when
    |phi| <= mu_c lambda) and sliding either way (consistent when lambda > 0 and the slip
    accelerates the way friction opposes). Exactly one consistent mode is the start; none
    or several is a Painleve-type start, reported in ``status`` and never guessed.
    """
    mu_c = model.mu_c
    ax, ay, wdot, lam, iters = initial_accelerations(y0, mode, k, model)
    if mu_c == 0.0:
        st = START_OK if iters >= 0 else START_NO_CONVERGENCE
        return ax, ay, wdot, lam, 0.0, FS_NONE, st
    sx, sy, sw, slam, sphi, sok = _stick_start(y0, mode, k, model)
    n_ok = 0
    best = (sx, sy, sw, slam, sphi, FS_STICK)
    stick_ok = sok and slam > 0.0 and abs(sphi) <= mu_c * slam
    if stick_ok:
        n_ok += 1
    z0 = np.array([ax, ay, wdot])
    for sgn in (1.0, -1.0):
        px, py, pw, plam, pslip, pok = _slide_start(y0, mode, k, model, sgn, z0, lam)
        if pok and plam > 0.0 and sgn * pslip > 0.0:
            n_ok += 1
            fs = FS_SLIDE_POS if sgn > 0 else FS_SLIDE_NEG
            best = (px, py, pw, plam, -sgn * mu_c * plam, fs)
    if n_ok == 1:
        return best[0], best[1], best[2], best[3], best[4], best[5], START_OK
    status = START_NO_MODE if n_ok == 0 else START_NOT_UNIQUE
    return best[0], best[1], best[2], best[3], best[4], best[5], status
