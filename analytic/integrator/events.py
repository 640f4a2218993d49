"""Event functions of each contact mode and their location inside a step.

An event function is positive inside its contact mode and crosses zero where the mode
ends (scipy's ``solve_ivp`` events, direction -1). Index by index:

* ``G_END_A``, ``G_END_B``: on polygon edge k, s reaching S[k+1] (onto vertex k+1) and
  S[k] (onto vertex k); at vertex k, the contact normal (body frame) leaving the vertex's
  normal cone onto edge k-1 and onto edge k; free sliding: the object coming to rest, by
  its speed (``G_END_A``) or by the velocity turning against its direction at the step's
  start (``G_END_B``);
* ``G_PRESS``: the contact force lambda (the paper's (5)): at 0 contact is lost;
* ``G_LINE_END``: a line finger's contact reaching the line's end;
* ``G_FRICTION``: finger friction, mu_c lambda - |phi| while sticking, the slip's sign
  while sliding.

A sign change is looked for at the step's end and at each stage state inside it (stage
points at 1/5, 3/10, 4/5 and 8/9 of the step, whose dynamics the step has evaluated
anyway), so an event function that dips below zero and comes back within one step is
still caught when a stage lands in the dip; the crossing is then located on the dense
output by the Illinois method to ~1e-13 s.
"""

from __future__ import annotations

import math

from numba import njit

from pushpose.analytic.integrator.step import N_STAGES, dense, stage_fraction
from pushpose.analytic.kernels import (
    EDGE,
    FINGER_LINE,
    FREE,
    FS_SLIDE_NEG,
    FS_SLIDE_POS,
    FS_STICK,
    VERTEX,
    contact_dynamics,
    finger_curve,
)

__all__ = ["G_END_A", "G_END_B", "G_FRICTION", "G_LINE_END", "G_PRESS", "N_EVENT_FUNCTIONS", "event_values"]

G_END_A = 0
G_END_B = 1
G_PRESS = 2
G_LINE_END = 3
G_FRICTION = 4
N_EVENT_FUNCTIONS = 5

#: Free sliding stops when |v| + eta |omega| falls below this, m/s.
REST_SPEED = 1e-9
#: Event location stops when the bracket is shorter than this, s.
LOCATE_TOL = 1e-13


@njit(cache=True, inline="always")
def event_values(y, mode, k, fs, model, lam, phi, slip, line_half, g, yref):
    """Event function values g (5,) at state y (8,) in the current mode; inactive entries are
    +1. ``lam``, ``phi``, ``slip`` from :func:`contact_dynamics` at y; ``line_half`` the line
    finger's half-length (m, inf for other fingers); ``yref`` (8,) the state at the step's
    start (free sliding: the velocity there is the reference of ``G_END_B``)."""
    # the fields read once, up front (numba then keeps them in registers)
    fkind = model.finger_kind
    fp = model.finger_params
    verts = model.verts
    S = model.S
    eta2 = model.eta2
    mu_c = model.mu_c
    for i in range(N_EVENT_FUNCTIONS):
        g[i] = 1.0
    if mode == FREE:
        g[G_END_A] = math.hypot(y[3], y[4]) + math.sqrt(eta2) * abs(y[5]) - REST_SPEED
        # the velocity's component along the step's initial velocity (M-metric): it falls to 0
        # where the object stops even when the speed steps over REST_SPEED (friction would
        # then reverse the motion)
        ref = math.sqrt(yref[3] ** 2 + yref[4] ** 2 + eta2 * yref[5] ** 2)
        if ref > 0.0:
            g[G_END_B] = (y[3] * yref[3] + y[4] * yref[4] + eta2 * y[5] * yref[5]) / ref - REST_SPEED
        return
    g[G_PRESS] = lam
    if fs == FS_STICK:
        g[G_FRICTION] = mu_c * lam - abs(phi)
    elif fs == FS_SLIDE_POS:
        g[G_FRICTION] = slip
    elif fs == FS_SLIDE_NEG:
        g[G_FRICTION] = -slip
    if fkind == FINGER_LINE:
        g[G_LINE_END] = line_half - abs(y[6])
    if mode == EDGE:
        g[G_END_A] = S[k + 1] - y[7]
        g[G_END_B] = y[7] - S[k]
    elif mode == VERTEX:
        n = verts.shape[0]
        _, _, _, _, _, _, nfx, nfy = finger_curve(fkind, fp, y[6])
        c = math.cos(y[2])
        s = math.sin(y[2])
        # object's outward normal at the contact, body frame: -R^T n_f
        nbx = -(c * nfx + s * nfy)
        nby = -(-s * nfx + c * nfy)
        kp = k - 1 if k > 0 else n - 1
        kn = k + 1 if k + 1 < n else 0
        # outward normals of edge k-1 (ending at vertex k) and edge k (starting there)
        n0x = verts[k, 1] - verts[kp, 1]
        n0y = -(verts[k, 0] - verts[kp, 0])
        n1x = verts[kn, 1] - verts[k, 1]
        n1y = -(verts[kn, 0] - verts[k, 0])
        g[G_END_A] = n0x * nby - n0y * nbx  # < 0: rolled back onto edge k-1
        g[G_END_B] = nbx * n1y - nby * n1x  # < 0: rolled onto edge k


@njit(cache=True)
def _value_at(x, e, t, y, h, K, mode, k, fs, model, form, line_half, ymid, f, g):
    """Event function e at fraction x of the step, on the dense output."""
    dense(y, h, K, x, ymid)
    lam, phi, slip, _ok = contact_dynamics(t + x * h, ymid, mode, k, fs, model, form, f)
    event_values(ymid, mode, k, fs, model, lam, phi, slip, line_half, g, y)
    return g[e]


@njit(cache=True)
def _illinois(e, xa, ga, xb, gb, t, y, h, K, mode, k, fs, model, form, line_half, ymid, f, g):
    """The first zero of event function e in the bracket (xa, xb] (ga > 0 >= gb), as a
    fraction of the step. Returns (x, evaluations of the right-hand side)."""
    side = 0
    n = 0
    for _ in range(100):
        xm = (xa * gb - xb * ga) / (gb - ga)
        if xm <= xa or xm >= xb:
            xm = 0.5 * (xa + xb)
        gm = _value_at(xm, e, t, y, h, K, mode, k, fs, model, form, line_half, ymid, f, g)
        n += 1
        if gm > 0.0:
            xa = xm
            ga = gm
            if side == -1:
                gb *= 0.5
            side = -1
        else:
            xb = xm
            gb = gm
            if side == 1:
                ga *= 0.5
            side = 1
        if (xb - xa) * h < LOCATE_TOL or gm == 0.0:
            break
    return xb, n


@njit(cache=True)
def first_event(t, y, h, K, Ys, dyn, Gs, g_old, g_new, mode, k, fs, model, form, line_half, ymid, f, g_tmp):
    """The first event inside an accepted step from (t, y) of size h.

    ``g_old``/``g_new`` (5,) event values at the step's ends (``g_new`` at ``Ys[6]``),
    ``Ys``/``dyn`` the stage states and dynamics of :func:`dp_step`; ``Gs`` (7, 5) scratch
    for the event values at the stages. Returns (event function index or -1, fraction of
    the step where it fires, right-hand-side evaluations).
    """
    for st in range(1, N_STAGES - 1):
        event_values(Ys[st], mode, k, fs, model, dyn[st, 0], dyn[st, 1], dyn[st, 2], line_half, Gs[st], y)
    hit = -1
    x_hit = 2.0
    nrhs = 0
    for e in range(N_EVENT_FUNCTIONS):
        if not g_old[e] > 0.0:
            continue
        # the first point in time where e is non-positive: a stage point (confirmed on the
        # dense output, which the stage states only approximate) or the step's end
        xb = 2.0
        gb = 0.0
        for st in range(1, N_STAGES - 1):
            if Gs[st, e] <= 0.0:
                x = stage_fraction(st)
                gx = _value_at(x, e, t, y, h, K, mode, k, fs, model, form, line_half, ymid, f, g_tmp)
                nrhs += 1
                if gx <= 0.0:
                    xb = x
                    gb = gx
                    break
        if xb > 1.0 and g_new[e] <= 0.0:
            xb = 1.0
            gb = g_new[e]
        if xb > 1.0:
            continue
        x_e, n = _illinois(
            e, 0.0, g_old[e], xb, gb, t, y, h, K, mode, k, fs, model, form, line_half, ymid, f, g_tmp
        )
        nrhs += n
        if x_e < x_hit:
            x_hit = x_e
            hit = e
    return hit, x_hit, nrhs
