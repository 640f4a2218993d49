"""Compiled adaptive integration of the contact-motion ODEs with contact-mode events.

The driver :func:`integrate` follows scipy's ``OdeSolver``/``handle_events`` split:

* :mod:`.step`: one Dormand-Prince 5(4) step (scipy.integrate.RK45's tableau), its error
  estimate (atol + rtol |y| on every state component) and its 4th-order dense output;
* :mod:`.events`: the event functions of each contact mode and the location of the first
  crossing inside a step (at the step's end and its stage points, Illinois on the dense
  output to ~1e-13 s);
* :mod:`.transitions`: the mode-transition table (edge <-> vertex, contact lost, off the
  line finger's end, at rest, the finger-friction states) and the check of the new mode's
  constraints right after a switch;
* :mod:`.output`: output rows on the time grid, the event log (which grows, so nothing is
  dropped) and the named result :class:`Integration`.

Steps are clipped at the finger motion's segment breaks so no step straddles a jump of
acceleration. Everything runs inside one compiled call per push; nothing per step touches
Python.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from pushpose.analytic.integrator.events import G_FRICTION, N_EVENT_FUNCTIONS, event_values, first_event
from pushpose.analytic.integrator.output import (
    EventLog,
    Integration,
    event_log,
    fill_rest,
    fill_rows,
    log_event,
    new_event_log,
    new_rows,
)
from pushpose.analytic.integrator.step import _A, _B, _C, _E, _P, N_STAGES, dense, dp_step
from pushpose.analytic.integrator.transitions import (
    EV_CONTACT_LOST,
    EV_EDGE_TO_VERTEX,
    EV_NAMES,
    EV_OFF_END,
    EV_REST,
    EV_SLIDE_TO_STICK,
    EV_SLIP_REVERSAL,
    EV_STICK_TO_SLIDE,
    EV_VERTEX_TO_EDGE,
    enter_mode,
    friction_transition,
    geometric_transition,
)
from pushpose.analytic.kernels import FREE

__all__ = [
    "EV_CONTACT_LOST",
    "EV_EDGE_TO_VERTEX",
    "EV_NAMES",
    "EV_OFF_END",
    "EV_REST",
    "EV_SLIDE_TO_STICK",
    "EV_SLIP_REVERSAL",
    "EV_STICK_TO_SLIDE",
    "EV_VERTEX_TO_EDGE",
    "STATUS_TEXT",
    "ST_NONFINITE",
    "ST_OK",
    "ST_PAINLEVE",
    "ST_STEP_LIMIT",
    "ST_UNDERFLOW",
    "EventLog",
    "Integration",
    "integrate",
]

# the tableau, re-exported for the test that compares it with scipy's
_TABLEAU = (_A, _B, _C, _E, _P)

ST_OK = 0
ST_STEP_LIMIT = 1
ST_NONFINITE = 2
ST_UNDERFLOW = 3
ST_PAINLEVE = 4

STATUS_TEXT = {
    ST_STEP_LIMIT: "step limit reached",
    ST_NONFINITE: "non-finite state",
    ST_UNDERFLOW: "step size underflow",
    ST_PAINLEVE: "sliding friction at the finger has no consistent solution (Painleve-type)",
}


@njit(cache=True, inline="always")
def _next_break(breaks, t, t_end):
    """The first break of the finger's acceleration after t, or t_end."""
    t_stop = t_end
    for bi in range(breaks.shape[0]):
        if breaks[bi] > t + 1e-15 and breaks[bi] < t_stop:
            t_stop = breaks[bi]
    return t_stop


@njit(cache=True)
def integrate(model, form, y0, mode0, k0, fs0, t0, t_grid, rtol, atol, h_max, line_half, max_steps):
    """Integrate from (t0, y0) in contact mode (mode0, k0) and finger-friction state fs0
    over the output grid ``t_grid``.

    ``model`` a :class:`pushpose.analytic.kernels.KernelModel`; ``form`` FORM_PAPER or
    FORM_MULTIPLIER; ``y0`` (8,) the state at t0 (s); ``t_grid`` (n,) increasing output times
    (rows before t0 are left for the caller). ``rtol``/``atol`` the error tolerances,
    ``h_max`` the largest step (s), ``line_half`` a line finger's half-length (m, inf
    otherwise), ``max_steps`` the step limit. Returns an :class:`Integration`; its status
    is ST_OK, or ST_STEP_LIMIT, ST_NONFINITE, ST_UNDERFLOW, ST_PAINLEVE (sliding friction
    at the finger has no consistent solution).
    """
    nout = t_grid.shape[0]
    rows = new_rows(nout)
    ev_t, ev_i, n_ev = new_event_log()
    t_end = t_grid[nout - 1]
    n_fill = 0
    while n_fill < nout and t_grid[n_fill] < t0:
        n_fill += 1
    y = y0.copy()
    t = t0
    K = np.zeros((N_STAGES, 8))
    Ys = np.zeros((N_STAGES, 8))
    dyn = np.zeros((N_STAGES, 4))
    Gs = np.zeros((N_STAGES, N_EVENT_FUNCTIONS))
    ynew = np.zeros(8)
    ymid = np.zeros(8)
    f = np.zeros(8)
    g_old = np.zeros(N_EVENT_FUNCTIONS)
    g_new = np.zeros(N_EVENT_FUNCTIONS)
    g_tmp = np.zeros(N_EVENT_FUNCTIONS)
    mode, k, fs, ev_t, ev_i, n_ev, nrhs = enter_mode(
        t, y, mode0, k0, fs0, model, form, f, line_half, g_old, ev_t, ev_i, n_ev
    )
    K[0, :] = f
    h = min(h_max, 1e-4 * max(t_end - t0, 1e-3))
    steps = 0
    status = ST_OK
    stopped = False
    while t < t_end and not stopped:
        if steps >= max_steps:
            status = ST_STEP_LIMIT
            break
        t_stop = _next_break(model.breaks, t, t_end)  # no step across a jump of acceleration
        h = min(h, t_stop - t)
        if h < 1e-14 * max(1.0, abs(t)):
            status = ST_UNDERFLOW
            break
        err = dp_step(t, y, h, mode, k, fs, model, form, K, Ys, dyn, ynew, f, atol, rtol)
        nrhs += N_STAGES - 1
        steps += 1
        if not math.isfinite(err):
            h *= 0.25
            if h < 1e-14:
                status = ST_NONFINITE
                break
            continue
        if err > 1.0:
            h *= max(0.2, 0.9 * err**-0.2)
            continue
        if dyn[N_STAGES - 1, 3] == 0.0 and mode != FREE:
            status = ST_PAINLEVE
            break
        # accepted: the first event inside the step
        event_values(ynew, mode, k, fs, model, dyn[6, 0], dyn[6, 1], dyn[6, 2], line_half, g_new, y)
        hit, x_hit, n = first_event(
            t, y, h, K, Ys, dyn, Gs, g_old, g_new, mode, k, fs, model, form, line_half, ymid, f, g_tmp
        )
        nrhs += n
        t_acc = t + h if hit < 0 else t + x_hit * h
        n_fill, n = fill_rows(t, h, t_acc, y, K, mode, k, fs, model, form, t_grid, n_fill, rows, ymid, f)
        nrhs += n
        h_next = h * min(5.0, max(0.2, 0.9 * max(err, 1e-10) ** -0.2))
        if hit < 0:
            t = t + h
            y[:] = ynew
            K[0, :] = K[N_STAGES - 1, :]
            g_old[:] = g_new
            if mode == FREE:  # the new step's reference velocity is its own
                event_values(y, mode, k, fs, model, 0.0, 0.0, 0.0, line_half, g_old, y)
            h = min(h_next, h_max)
            continue
        # an event: move to it and change mode
        dense(y, h, K, x_hit, ymid)
        t = t + x_hit * h
        y[:] = ymid
        if hit == G_FRICTION:
            kind, new_fs = friction_transition(t, y, mode, k, fs, model, form, f)
            nrhs += 1
            ev_t, ev_i, n_ev = log_event(ev_t, ev_i, n_ev, t, kind, mode, k, mode, k, fs, new_fs)
            fs = new_fs
        else:
            kind, new_mode, new_k, stopped = geometric_transition(
                mode, k, hit, y, model.S, model.verts.shape[0]
            )
            ev_t, ev_i, n_ev = log_event(ev_t, ev_i, n_ev, t, kind, mode, k, new_mode, new_k, fs, fs)
            mode, k = new_mode, new_k
        if stopped:
            break
        mode, k, fs, ev_t, ev_i, n_ev, n = enter_mode(
            t, y, mode, k, fs, model, form, f, line_half, g_old, ev_t, ev_i, n_ev
        )
        nrhs += n
        K[0, :] = f
        h = max(min(h_next, h_max), 1e-9)
    if stopped and mode == FREE:
        n_fill = fill_rest(y, n_fill, rows)
    Y, modes, ks, lams, phis, fss = rows
    return Integration(
        Y, modes, ks, lams, phis, fss, n_fill, event_log(ev_t, ev_i, n_ev), status, steps, nrhs
    )
