"""Compiled adaptive integration of the contact-motion ODEs with contact-mode events.

Dormand-Prince 5(4) (the tableau of :class:`scipy.integrate.RK45`) with its 4th-order
dense output, error control on every state component (atol + rtol |y|), steps clipped at
the finger motion's segment breaks so no step straddles a jump of acceleration, and
events located on the dense output by the Illinois method to ~1e-13 s:

* polygon edge k: s reaching S[k+1] (contact slides onto vertex k+1) or S[k] (vertex k);
* vertex k: the contact normal, in the body frame, leaving the vertex's normal cone
  (onto edge k-1 or edge k);
* contact force lambda falling to 0 (the paper's (5)): contact lost, the object then slides
  freely until it comes to rest;
* a line finger's contact reaching the line's end: the trajectory stops there;
* free sliding: the object coming to rest.

Everything runs inside one compiled call per push; nothing per step touches Python.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pushpose.analytic.kernels import (
    EDGE,
    FREE,
    FS_NONE,
    FS_SLIDE_NEG,
    FS_SLIDE_POS,
    FS_STICK,
    VERTEX,
    contact_dynamics,
    finger_curve,
)

__all__ = ["EV_CONTACT_LOST", "EV_EDGE_TO_VERTEX", "EV_OFF_END", "EV_REST", "EV_VERTEX_TO_EDGE", "integrate"]

# The Dormand-Prince 5(4) tableau with its dense-output polynomial, exactly as
# scipy.integrate.RK45 has it (a test checks they are identical; spelt out here so that
# starting the model does not import scipy.integrate).
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [1 / 5, 0.0, 0.0, 0.0, 0.0],
        [3 / 40, 9 / 40, 0.0, 0.0, 0.0],
        [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    ]
)
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_P = np.array(
    [
        [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
        [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
        [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ]
)

EV_EDGE_TO_VERTEX = 1
EV_VERTEX_TO_EDGE = 2
EV_CONTACT_LOST = 3
EV_OFF_END = 4
EV_REST = 5
EV_STICK_TO_SLIDE = 6
EV_SLIDE_TO_STICK = 7
EV_SLIP_REVERSAL = 8
N_EVENT_FUNCTIONS = 5

_MAX_EVENTS = 512
#: Free sliding stops when |v| + eta |omega| falls below this, m/s.
REST_SPEED = 1e-9


@njit(cache=True)
def _dense(y_old, h, K, x, out):
    """Dense output at fraction x of the step: out = y_old + h * sum_j Q_j x^(j+1)."""
    n = y_old.shape[0]
    for i in range(n):
        acc = 0.0
        xp = x
        for j in range(_P.shape[1]):
            q = 0.0
            for st in range(7):
                q += K[st, i] * _P[st, j]
            acc += q * xp
            xp *= x
        out[i] = y_old[i] + h * acc


@njit(cache=True)
def _events(t, y, mode, k, fs, model, lam, phi, slip, line_half, g):
    """Event function values g (5,) for the current mode; inactive entries are +1.

    g[0], g[1]: edge ends or the vertex's normal cone; g[2]: lambda (contact loss);
    g[3]: a line finger's end; g[4]: finger friction (mu_c lambda - |phi| while sticking,
    the slip's sign while sliding)."""
    fkind, fp, verts, S, eta2 = model[0], model[1], model[3], model[4], model[6]
    for i in range(N_EVENT_FUNCTIONS):
        g[i] = 1.0
    if mode == FREE:
        g[0] = math.hypot(y[3], y[4]) + math.sqrt(eta2) * abs(y[5]) - REST_SPEED
        return
    g[2] = lam
    if fs == FS_STICK:
        g[4] = model[12] * lam - abs(phi)
    elif fs == FS_SLIDE_POS:
        g[4] = slip
    elif fs == FS_SLIDE_NEG:
        g[4] = -slip
    if fkind == 2:
        g[3] = line_half - abs(y[6])
    if mode == EDGE:
        g[0] = S[k + 1] - y[7]
        g[1] = y[7] - S[k]
    elif mode == VERTEX:
        n = verts.shape[0]
        _, _, _, _, _, _, nfx, nfy = finger_curve(fkind, fp, y[6])
        c = math.cos(y[2])
        s = math.sin(y[2])
        # object's outward normal at the contact, body frame: -R^T n_f
        nbx = -(c * nfx + s * nfy)
        nby = -(-s * nfx + c * nfy)
        kp = k - 1 if k > 0 else n - 1
        # outward normals of edge k-1 (ending at vertex k) and edge k (starting there)
        e0x = verts[k, 0] - verts[kp, 0]
        e0y = verts[k, 1] - verts[kp, 1]
        kn = k + 1 if k + 1 < n else 0
        e1x = verts[kn, 0] - verts[k, 0]
        e1y = verts[kn, 1] - verts[k, 1]
        n0x, n0y = e0y, -e0x
        n1x, n1y = e1y, -e1x
        g[0] = n0x * nby - n0y * nbx  # < 0: rolled back onto edge k-1
        g[1] = nbx * n1y - nby * n1x  # < 0: rolled onto edge k


@njit(cache=True)
def integrate(model, form, y0, mode0, k0, fs0, t0, t_grid, rtol, atol, h_max, line_half, max_steps):
    """Integrate from (t0, y0) in contact mode (mode0, k0) and finger-friction state fs0
    over the output grid ``t_grid``.

    ``t_grid`` (n,) increasing output times (t_grid[0] may equal t0's grid row and is
    filled by the caller). Returns (Y (n, 8), modes (n,), ks (n,), lams (n,), phis (n,),
    fss (n,), n_filled, ev_t, ev_kind, ev_from, ev_to, n_events, status, n_steps, n_rhs)
    where status is 0 on success, 1 when the step count limit was hit, 2 on a non-finite
    state, 3 when the step size underflowed, 4 when sliding friction at the finger has no
    consistent solution (Painleve-type).
    """
    nout = t_grid.shape[0]
    Y = np.full((nout, 8), np.nan)
    modes = np.full(nout, -1, dtype=np.int64)
    ks = np.full(nout, -1, dtype=np.int64)
    lams = np.full(nout, np.nan)
    phis = np.full(nout, np.nan)
    fss = np.zeros(nout, dtype=np.int64)
    ev_t = np.zeros(_MAX_EVENTS)
    ev_kind = np.zeros(_MAX_EVENTS, dtype=np.int64)
    ev_from = np.zeros(_MAX_EVENTS, dtype=np.int64)
    ev_to = np.zeros(_MAX_EVENTS, dtype=np.int64)
    n_ev = 0
    breaks = model[8]
    t_end = t_grid[nout - 1]
    n_fill = 0
    while n_fill < nout and t_grid[n_fill] < t0:
        n_fill += 1

    y = y0.copy()
    t = t0
    mode = mode0
    k = k0
    fs = fs0
    K = np.zeros((7, 8))
    ytmp = np.zeros(8)
    ynew = np.zeros(8)
    yerr = np.zeros(8)
    f = np.zeros(8)
    g_old = np.zeros(N_EVENT_FUNCTIONS)
    g_new = np.zeros(N_EVENT_FUNCTIONS)
    g_mid = np.zeros(N_EVENT_FUNCTIONS)
    ymid = np.zeros(8)
    lam, phi, slip, _ok = contact_dynamics(t, y, mode, k, fs, model, form, f)
    K[0, :] = f
    _events(t, y, mode, k, fs, model, lam, phi, slip, line_half, g_old)
    h = min(h_max, 1e-4 * max(t_end - t0, 1e-3))
    steps = 0
    nrhs = 1
    status = 0
    stopped = False
    while t < t_end and not stopped:
        if steps >= max_steps:
            status = 1
            break
        # do not step across a break of the finger's acceleration
        t_stop = t_end
        for bi in range(breaks.shape[0]):
            if breaks[bi] > t + 1e-15 and breaks[bi] < t_stop:
                t_stop = breaks[bi]
        if h > t_stop - t:
            h = t_stop - t
        if h < 1e-14 * max(1.0, abs(t)):
            status = 3
            break
        # Dormand-Prince stages
        for st in range(1, 7):
            for i in range(8):
                acc = 0.0
                for j in range(st):
                    acc += _A[st, j] * K[j, i]
                ytmp[i] = y[i] + h * acc
            contact_dynamics(t + _C[st] * h, ytmp, mode, k, fs, model, form, f)
            K[st, :] = f
        for i in range(8):
            acc = 0.0
            for j in range(6):
                acc += _B[j] * K[j, i]
            ynew[i] = y[i] + h * acc
        lam_new, phi_new, slip_new, ok_new = contact_dynamics(t + h, ynew, mode, k, fs, model, form, f)
        K[6, :] = f
        nrhs += 7
        err = 0.0
        finite = True
        for i in range(8):
            acc = 0.0
            for j in range(7):
                acc += _E[j] * K[j, i]
            yerr[i] = h * acc
            sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
            err += (yerr[i] / sc) ** 2
            if not math.isfinite(ynew[i]):
                finite = False
        err = math.sqrt(err / 8.0)
        steps += 1
        if not finite or not math.isfinite(err):
            h *= 0.25
            if h < 1e-14:
                status = 2
                break
            continue
        if err > 1.0:
            h *= max(0.2, 0.9 * err**-0.2)
            continue
        if ok_new == 0.0 and mode != FREE:
            status = 4
            break
        # accepted: events over the step
        _events(t + h, ynew, mode, k, fs, model, lam_new, phi_new, slip_new, line_half, g_new)
        hit = -1
        x_hit = 2.0
        for e in range(N_EVENT_FUNCTIONS):
            if g_old[e] > 0.0 and g_new[e] <= 0.0:
                # Illinois root finding on the dense output, x in (0, 1]
                xa = 0.0
                ga = g_old[e]
                xb = 1.0
                gb = g_new[e]
                side = 0
                for _ in range(100):
                    xm = (xa * gb - xb * ga) / (gb - ga)
                    if xm <= xa or xm >= xb:
                        xm = 0.5 * (xa + xb)
                    _dense(y, h, K, xm, ymid)
                    lam_m, phi_m, slip_m, _ok = contact_dynamics(
                        t + xm * h, ymid, mode, k, fs, model, form, f
                    )
                    nrhs += 1
                    _events(t + xm * h, ymid, mode, k, fs, model, lam_m, phi_m, slip_m, line_half, g_mid)
                    gm = g_mid[e]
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
                    if (xb - xa) * h < 1e-13 or gm == 0.0:
                        break
                if xb < x_hit:
                    x_hit = xb
                    hit = e
        t_acc = t + h if hit < 0 else t + x_hit * h
        # output rows inside the accepted part of the step
        while n_fill < nout and t_grid[n_fill] <= t_acc + 1e-15:
            x = (t_grid[n_fill] - t) / h
            if x > 1.0:
                x = 1.0
            _dense(y, h, K, x, ymid)
            lam_m, phi_m, _slip, _ok = contact_dynamics(t_grid[n_fill], ymid, mode, k, fs, model, form, f)
            nrhs += 1
            for i in range(8):
                Y[n_fill, i] = ymid[i]
            modes[n_fill] = mode
            ks[n_fill] = k
            lams[n_fill] = lam_m if mode != FREE else 0.0
            phis[n_fill] = phi_m if mode != FREE else 0.0
            fss[n_fill] = fs if mode != FREE else FS_NONE
            n_fill += 1
        h_next = h * min(5.0, max(0.2, 0.9 * max(err, 1e-10) ** -0.2))
        if hit < 0:
            t = t + h
            for i in range(8):
                y[i] = ynew[i]
            lam = lam_new
            for i in range(8):
                K[0, i] = K[6, i]
            for e in range(N_EVENT_FUNCTIONS):
                g_old[e] = g_new[e]
            h = min(h_next, h_max)
            continue
        # an event: move to it and change mode
        _dense(y, h, K, x_hit, ymid)
        t = t + x_hit * h
        for i in range(8):
            y[i] = ymid[i]
        old_mode = mode
        old_k = k
        old_fs = fs
        kind = 0
        n_verts = model[3].shape[0]
        S = model[4]
        if mode == FREE:
            kind = EV_REST
            stopped = True
        elif hit == 2:
            kind = EV_CONTACT_LOST
            mode = FREE
            k = -1
        elif hit == 3:
            kind = EV_OFF_END
            stopped = True
        elif hit == 4 and fs == FS_STICK:
            # the needed tangential force reached mu_c lambda: slide, friction keeping its direction
            kind = EV_STICK_TO_SLIDE
            _lam, phi_e, _slip, _ok = contact_dynamics(t, y, mode, k, fs, model, form, f)
            fs = FS_SLIDE_NEG if phi_e > 0.0 else FS_SLIDE_POS
        elif hit == 4:
            # the slip reached zero: stick if the no-slip forces lie in the cone, else the slip reverses
            lam_s, phi_s, _slip, _ok = contact_dynamics(t, y, mode, k, FS_STICK, model, form, f)
            if lam_s > 0.0 and abs(phi_s) <= model[12] * lam_s:
                kind = EV_SLIDE_TO_STICK
                fs = FS_STICK
            else:
                kind = EV_SLIP_REVERSAL
                fs = -fs
        elif mode == EDGE and hit == 0:
            kind = EV_EDGE_TO_VERTEX
            mode = VERTEX
            k = k + 1 if k + 1 < n_verts else 0
            y[7] = S[k]
        elif mode == EDGE and hit == 1:
            kind = EV_EDGE_TO_VERTEX
            mode = VERTEX
            y[7] = S[k]
        elif mode == VERTEX and hit == 0:
            kind = EV_VERTEX_TO_EDGE
            mode = EDGE
            k = k - 1 if k > 0 else n_verts - 1
            y[7] = S[k + 1]
        elif mode == VERTEX and hit == 1:
            kind = EV_VERTEX_TO_EDGE
            mode = EDGE
            y[7] = S[k]
        if n_ev < _MAX_EVENTS:
            ev_t[n_ev] = t
            ev_kind[n_ev] = kind
            if kind >= EV_STICK_TO_SLIDE:  # friction events record the friction states
                ev_from[n_ev] = old_fs
                ev_to[n_ev] = fs
            else:
                ev_from[n_ev] = old_mode * 100000 + old_k + 1
                ev_to[n_ev] = mode * 100000 + k + 1
            n_ev += 1
        if stopped:
            break
        if mode == FREE:
            fs = FS_NONE
        lam, phi, slip, _ok = contact_dynamics(t, y, mode, k, fs, model, form, f)
        nrhs += 1
        for i in range(8):
            K[0, i] = f[i]
        _events(t, y, mode, k, fs, model, lam, phi, slip, line_half, g_old)
        # a just-crossed boundary starts at 0: count it as inside the new mode
        for e in range(N_EVENT_FUNCTIONS):
            if g_old[e] <= 0.0:
                g_old[e] = 1e-300
        h = max(min(h_next, h_max), 1e-9)
    if stopped and mode == FREE:
        # at rest: the remaining rows keep the final pose
        while n_fill < nout:
            for i in range(8):
                Y[n_fill, i] = y[i]
            Y[n_fill, 3] = 0.0
            Y[n_fill, 4] = 0.0
            Y[n_fill, 5] = 0.0
            modes[n_fill] = FREE
            ks[n_fill] = -1
            lams[n_fill] = 0.0
            phis[n_fill] = 0.0
            n_fill += 1
    return (
        Y,
        modes,
        ks,
        lams,
        phis,
        fss,
        n_fill,
        ev_t[:n_ev],
        ev_kind[:n_ev],
        ev_from[:n_ev],
        ev_to[:n_ev],
        n_ev,
        status,
        steps,
        nrhs,
    )
