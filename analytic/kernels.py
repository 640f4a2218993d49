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

import numpy as np
from numba import njit

from pushpose.analytic.friction import friction_eval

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
def contact_rhs(t, y, mode, k, model, form, out):
    """Time derivative of the state for a frictionless finger contact; returns lambda.

    ``out`` (8,) receives dy/dt. ``model`` is the tuple built by
    :func:`pushpose.analytic.model.build_model`. lambda is the normal force per unit mass
    (m/s^2); contact breaks when it falls to 0 (the paper's (5)).
    """
    return contact_dynamics(t, y, mode, k, FS_NONE, model, form, out)[0]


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
    fkind, fp, okind, verts, S, fr, eta2, mug_a, breaks, acc, p0, v0, mu_c = model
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
    fr = model[5]
    eta2 = model[6]
    c = math.cos(theta)
    s = math.sin(theta)
    abx = c * z[0] + s * z[1]
    aby = -s * z[0] + c * z[1]
    fbx, fby, tq, ph = friction_eval(fr, abx, aby, z[2])
    psi = 0.5 * (z[0] * z[0] + z[1] * z[1] + eta2 * z[2] * z[2]) + mug_a * ph
    g0 = z[0] + mug_a * (c * fbx - s * fby)
    g1 = z[1] + mug_a * (s * fbx + c * fby)
    g2 = eta2 * z[2] + mug_a * tq
    return psi, g0, g1, g2


@njit(cache=True)
def _start_geometry(y0, mode, k, model):
    """At the start: finger tangent alpha', its normal, and the contact point R beta (world)."""
    fkind, fp, okind, verts, S = model[0], model[1], model[2], model[3], model[4]
    theta = y0[2]
    _, _, a1x, a1y, _, _, nfx, nfy = finger_curve(fkind, fp, y0[6])
    bx, by, _, _, _, _ = object_curve(okind, verts, S, mode, k, y0[7])
    c = math.cos(theta)
    sn = math.sin(theta)
    rx = c * bx - sn * by
    ry = sn * bx + c * by
    return a1x, a1y, nfx, nfy, rx, ry


@njit(cache=True)
def initial_accelerations(y0, mode, k, model):
    """Accelerations (ax, ay, wdot, lambda, iterations) at the start from rest.

    Gauss's principle with Coulomb friction: (a, wdot) minimises the strictly convex
    Psi = 1/2 (|a|^2 + eta^2 wdot^2) + (mu g / A) int |a + wdot J p| dA on the plane of the
    contact constraint alpha' x a + (alpha'.r) wdot = alpha' x a_f. Its stationarity
    condition is the dynamics with friction opposing the acceleration field, which is the
    paper's fixed point (16)-(18). Solved by damped Newton in the plane (2 unknowns).
    ``iterations`` is negative when Newton did not converge.
    """
    eta2, mug_a, acc = model[6], model[7], model[9]
    theta = y0[2]
    a1x, a1y, nfx, nfy, rx, ry = _start_geometry(y0, mode, k, model)
    afx = acc[0, 0]
    afy = acc[0, 1]
    cv = np.array([-a1y, a1x, a1x * rx + a1y * ry])
    b0 = a1x * afy - a1y * afx
    # frictionless solution: z = M^-1 c b0 / (c^T M^-1 c), M = diag(1, 1, eta^2)
    minv = np.array([1.0, 1.0, 1.0 / eta2])
    denom = np.sum(cv * cv * minv)
    z = cv * minv * (b0 / denom)
    # orthonormal basis of the constraint plane's directions
    cn = cv / math.sqrt(np.sum(cv * cv))
    e = np.array([1.0, 0.0, 0.0]) if abs(cn[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    n1 = e - np.sum(e * cn) * cn
    n1 /= math.sqrt(np.sum(n1 * n1))
    n2 = np.array(
        [cn[1] * n1[2] - cn[2] * n1[1], cn[2] * n1[0] - cn[0] * n1[2], cn[0] * n1[1] - cn[1] * n1[0]]
    )
    scale = math.sqrt(z[0] * z[0] + z[1] * z[1] + eta2 * z[2] * z[2]) + 1e-300
    # gradient terms are of size |z| and mu g: converge to rounding of those
    gtol = 1e-12 * (scale + mug_a * model[5][3].sum())
    iters = -1
    if mug_a > 0.0:
        psi, g0, g1, g2 = _gauss_objective(z, model, theta, mug_a)
        for it in range(100):
            gr = np.array([g0 * n1[0] + g1 * n1[1] + g2 * n1[2], g0 * n2[0] + g1 * n2[1] + g2 * n2[2]])
            gnorm = math.hypot(gr[0], gr[1])
            if gnorm <= gtol:
                iters = it
                break
            # Hessian in the plane by central differences of the gradient
            h = 1e-6 * scale
            hess = np.zeros((2, 2))
            for j in range(2):
                d = n1 if j == 0 else n2
                _, p0_, p1_, p2_ = _gauss_objective(z + h * d, model, theta, mug_a)
                _, m0_, m1_, m2_ = _gauss_objective(z - h * d, model, theta, mug_a)
                dg0 = (p0_ - m0_) / (2 * h)
                dg1 = (p1_ - m1_) / (2 * h)
                dg2 = (p2_ - m2_) / (2 * h)
                hess[0, j] = dg0 * n1[0] + dg1 * n1[1] + dg2 * n1[2]
                hess[1, j] = dg0 * n2[0] + dg1 * n2[1] + dg2 * n2[2]
            hs = 0.5 * (hess[0, 1] + hess[1, 0])
            det = hess[0, 0] * hess[1, 1] - hs * hs
            if det > 0.0 and hess[0, 0] > 0.0:
                st0 = -(hess[1, 1] * gr[0] - hs * gr[1]) / det
                st1 = -(-hs * gr[0] + hess[0, 0] * gr[1]) / det
            else:
                st0 = -gr[0]
                st1 = -gr[1]
            step = st0 * n1 + st1 * n2
            slope = st0 * gr[0] + st1 * gr[1]
            if slope >= 0.0:  # not a descent direction: fall back to the gradient
                step = -(gr[0] * n1 + gr[1] * n2)
                slope = -(gr[0] * gr[0] + gr[1] * gr[1])
            # Armijo backtracking on Psi; when the predicted decrease is below Psi's rounding
            # (the quadratic end game) the full step is taken if it reduces the gradient
            tstep = 1.0
            accepted = False
            for _ in range(60):
                zn = z + tstep * step
                psin, q0, q1, q2 = _gauss_objective(zn, model, theta, mug_a)
                if psin <= psi + 1e-4 * tstep * slope:
                    accepted = True
                    break
                if -tstep * slope < 1e-13 * abs(psi):
                    zn = z + step
                    psin, q0, q1, q2 = _gauss_objective(zn, model, theta, mug_a)
                    gn0 = q0 * n1[0] + q1 * n1[1] + q2 * n1[2]
                    gn1 = q0 * n2[0] + q1 * n2[1] + q2 * n2[2]
                    accepted = math.hypot(gn0, gn1) < gnorm
                    break
                tstep *= 0.5
            if not accepted:
                if gnorm <= 1e3 * gtol:  # stagnated at rounding level
                    iters = it
                break
            z = zn
            psi, g0, g1, g2 = psin, q0, q1, q2
    else:
        iters = 0
    # multiplier from the Newton equation along the finger normal
    if mug_a > 0.0:
        _, g0, g1, g2 = _gauss_objective(z, model, theta, mug_a)
        lam = g0 * nfx + g1 * nfy
    else:
        lam = z[0] * nfx + z[1] * nfy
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
    """Gauss's principle on the line where both the normal and the no-slip constraints hold.
    Returns (ax, ay, wdot, lambda, phi, converged)."""
    eta2, mug_a, acc = model[6], model[7], model[9]
    theta = y0[2]
    a1x, a1y, nfx, nfy, rx, ry = _start_geometry(y0, mode, k, model)
    afx, afy = acc[0, 0], acc[0, 1]
    cn = np.array([-a1y, a1x, a1x * rx + a1y * ry])
    ct = np.array([a1x, a1y, -a1x * ry + a1y * rx])
    bn = a1x * afy - a1y * afx
    bt = a1x * afx + a1y * afy
    # a point on the line (minimum M-norm) and its direction
    minv = np.array([1.0, 1.0, 1.0 / eta2])
    g11 = np.sum(cn * cn * minv)
    g12 = np.sum(cn * ct * minv)
    g22 = np.sum(ct * ct * minv)
    det = g11 * g22 - g12 * g12
    l1 = (bn * g22 - g12 * bt) / det
    l2 = (g11 * bt - g12 * bn) / det
    z = minv * (l1 * cn + l2 * ct)
    d = np.array(
        [cn[1] * ct[2] - cn[2] * ct[1], cn[2] * ct[0] - cn[0] * ct[2], cn[0] * ct[1] - cn[1] * ct[0]]
    )
    d /= math.sqrt(np.sum(d * d))
    converged = True
    if mug_a > 0.0:
        # 1-D Newton on dPsi/dxi (Psi is strictly convex along the line)
        scale = math.sqrt(np.sum(z * z * np.array([1.0, 1.0, eta2]))) + 1e-300
        gscale = scale + mug_a * model[5][3].sum()
        gd = 1e300
        for _ in range(100):
            _, g0, g1, g2 = _gauss_objective(z, model, theta, mug_a)
            gd = g0 * d[0] + g1 * d[1] + g2 * d[2]
            if abs(gd) <= 1e-12 * gscale:
                break
            h = 1e-6 * scale
            _, p0, p1, p2 = _gauss_objective(z + h * d, model, theta, mug_a)
            _, m0, m1, m2 = _gauss_objective(z - h * d, model, theta, mug_a)
            curv = ((p0 - m0) * d[0] + (p1 - m1) * d[1] + (p2 - m2) * d[2]) / (2 * h)
            step = -gd / curv if curv > 0 else -gd
            z = z + step * d
            if abs(step) < 1e-15 * scale:
                break
        converged = abs(gd) <= 1e-9 * gscale
    _, g0, g1, g2 = _gauss_objective(z, model, theta, mug_a)
    # grad Psi = lambda (n_f, r x n_f) + phi (t_c, r x t_c): read both off the force part
    a1n = math.hypot(a1x, a1y)
    lam = g0 * nfx + g1 * nfy
    phi = (g0 * a1x + g1 * a1y) / a1n
    return z[0], z[1], z[2], lam, phi, converged


@njit(cache=True)
def _slide_start(y0, mode, k, model, sgn, z0, lam0):
    """The start from rest sliding with slip direction ``sgn``: Newton on
    grad Psi(z) = lambda (d, r x d), alpha' x a + (alpha'.r) wdot = alpha' x a_f, with
    d = n_f - sgn mu_c t_c. Returns (ax, ay, wdot, lambda, slip acceleration, converged)."""
    eta2, mug_a, acc, mu_c = model[6], model[7], model[9], model[12]
    theta = y0[2]
    a1x, a1y, nfx, nfy, rx, ry = _start_geometry(y0, mode, k, model)
    a1n = math.hypot(a1x, a1y)
    afx, afy = acc[0, 0], acc[0, 1]
    dx = nfx - sgn * mu_c * a1x / a1n
    dy = nfy - sgn * mu_c * a1y / a1n
    dv = np.array([dx, dy, rx * dy - ry * dx])
    cn = np.array([-a1y, a1x, a1x * rx + a1y * ry])
    bn = a1x * afy - a1y * afx
    x = np.array([z0[0], z0[1], z0[2], lam0])
    scale = math.sqrt(z0[0] ** 2 + z0[1] ** 2 + eta2 * z0[2] ** 2) + abs(lam0) + 1e-300

    def residual(x):
        _, g0, g1, g2 = _gauss_objective(x[:3], model, theta, mug_a)
        return np.array([g0 - x[3] * dv[0], g1 - x[3] * dv[1], g2 - x[3] * dv[2], np.sum(cn * x[:3]) - bn])

    r = residual(x)
    converged = False
    for _ in range(100):
        rn = math.sqrt(np.sum(r * r))
        if rn <= 1e-12 * scale:
            converged = True
            break
        jac = np.zeros((4, 4))
        h = 1e-7 * scale
        for j in range(4):
            e = np.zeros(4)
            e[j] = h
            jac[:, j] = (residual(x + e) - residual(x - e)) / (2 * h)
        step = np.linalg.solve(jac, -r)
        t = 1.0
        for _ in range(40):
            xn = x + t * step
            rnew = residual(xn)
            if math.sqrt(np.sum(rnew * rnew)) < (1 - 1e-4 * t) * rn:
                break
            t *= 0.5
        x = xn
        r = rnew
    ct = np.array([a1x, a1y, -a1x * ry + a1y * rx])
    slip_acc = (np.sum(ct * x[:3]) - (a1x * afx + a1y * afy)) / a1n
    return x[0], x[1], x[2], x[3], slip_acc, converged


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
    mu_c = model[12]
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
