"""What happens when an event function crosses zero: the mode-transition table.

Geometric events follow :data:`TRANSITIONS`, indexed by (contact mode, event function);
finger-friction events (``G_FRICTION``) depend on the forces and are decided by
:func:`friction_transition`. After every transition :func:`enter_mode` checks the new
mode's own constraints at once: a contact force that would have to pull (lambda <= 0)
loses contact there, and sticking outside the friction cone starts to slide, so a mode is
never entered with a constraint already violated.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from pushpose.analytic.integrator.events import (
    G_END_A,
    G_END_B,
    G_FRICTION,
    G_LINE_END,
    G_PRESS,
    event_values,
)
from pushpose.analytic.integrator.output import log_event
from pushpose.analytic.kernels import (
    EDGE,
    FREE,
    FS_NONE,
    FS_SLIDE_NEG,
    FS_SLIDE_POS,
    FS_STICK,
    SMOOTH,
    VERTEX,
    contact_dynamics,
)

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
    "TRANSITIONS",
    "enter_mode",
    "geometric_transition",
]

EV_EDGE_TO_VERTEX = 1
EV_VERTEX_TO_EDGE = 2
EV_CONTACT_LOST = 3
EV_OFF_END = 4
EV_REST = 5
EV_STICK_TO_SLIDE = 6
EV_SLIDE_TO_STICK = 7
EV_SLIP_REVERSAL = 8

#: The event kinds by name (what trajectories record).
EV_NAMES = {
    EV_EDGE_TO_VERTEX: "edge_to_vertex",
    EV_VERTEX_TO_EDGE: "vertex_to_edge",
    EV_CONTACT_LOST: "contact_lost",
    EV_OFF_END: "off_finger_end",
    EV_REST: "at_rest",
    EV_STICK_TO_SLIDE: "stick_to_slide",
    EV_SLIDE_TO_STICK: "slide_to_stick",
    EV_SLIP_REVERSAL: "slip_reversal",
}

_KEEP = -9  # keep s (or k) as it is
_NONE = 0  # no transition: the event function is inactive in this mode
_STOP = 1

# columns of a table row
T_KIND, T_MODE, T_DK, T_S_AT, T_STOP = 0, 1, 2, 3, 4

#: TRANSITIONS[mode, event function] = (event kind, new mode, change of the vertex/edge
#: index k (_KEEP: k = -1, no feature), new s = S[k_new + T_S_AT] (_KEEP: unchanged),
#: stop the trajectory). Rows EDGE, VERTEX, SMOOTH, FREE; columns G_END_A, G_END_B,
#: G_PRESS, G_LINE_END.
TRANSITIONS = np.zeros((4, 4, 5), dtype=np.int64)
for _mode in (EDGE, VERTEX, SMOOTH):
    TRANSITIONS[_mode, G_PRESS] = (EV_CONTACT_LOST, FREE, _KEEP, _KEEP, 0)
    TRANSITIONS[_mode, G_LINE_END] = (EV_OFF_END, _mode, 0, _KEEP, _STOP)
# edge k: s reaching S[k+1] slides onto vertex k+1, reaching S[k] onto vertex k
TRANSITIONS[EDGE, G_END_A] = (EV_EDGE_TO_VERTEX, VERTEX, 1, 0, 0)
TRANSITIONS[EDGE, G_END_B] = (EV_EDGE_TO_VERTEX, VERTEX, 0, 0, 0)
# vertex k: rolling back onto edge k-1 (s at its end S[k]) or onto edge k (s at its start)
TRANSITIONS[VERTEX, G_END_A] = (EV_VERTEX_TO_EDGE, EDGE, -1, 1, 0)
TRANSITIONS[VERTEX, G_END_B] = (EV_VERTEX_TO_EDGE, EDGE, 0, 0, 0)
# free sliding: at rest (speed, or velocity turned back), the trajectory ends
TRANSITIONS[FREE, G_END_A] = (EV_REST, FREE, _KEEP, _KEEP, _STOP)
TRANSITIONS[FREE, G_END_B] = (EV_REST, FREE, _KEEP, _KEEP, _STOP)


@njit(cache=True)
def geometric_transition(mode, k, e, y, S, n_verts):
    """Apply the table's transition for event function e in mode (mode, k): updates y[7]
    (s) in place. Returns (event kind, new mode, new k, stop)."""
    row = TRANSITIONS[mode, e]
    new_mode = row[T_MODE]
    new_k = -1 if row[T_DK] == _KEEP else (k + row[T_DK]) % n_verts
    if row[T_S_AT] != _KEEP:
        y[7] = S[new_k + row[T_S_AT]]
    return row[T_KIND], new_mode, new_k, row[T_STOP] == _STOP


@njit(cache=True)
def friction_transition(t, y, mode, k, fs, model, form, f):
    """The finger-friction event: sticking that reached the cone's edge starts to slide
    (friction keeping its direction); sliding whose slip reached 0 sticks if the no-slip
    forces lie inside the cone, else the slip reverses. Returns (event kind, new fs)."""
    if fs == FS_STICK:
        _lam, phi, _slip, _ok = contact_dynamics(t, y, mode, k, fs, model, form, f)
        return EV_STICK_TO_SLIDE, (FS_SLIDE_NEG if phi > 0.0 else FS_SLIDE_POS)
    lam_s, phi_s, _slip, _ok = contact_dynamics(t, y, mode, k, FS_STICK, model, form, f)
    if lam_s > 0.0 and abs(phi_s) <= model.mu_c * lam_s:
        return EV_SLIDE_TO_STICK, FS_STICK
    return EV_SLIP_REVERSAL, -fs


@njit(cache=True)
def enter_mode(t, y, mode, k, fs, model, form, f, line_half, g, ev_t, ev_i, n_ev):
    """Enter (mode, k, fs) at (t, y): evaluate the dynamics and event values there, and
    carry out at once the transition of any constraint the new mode already violates
    (lambda <= 0: contact lost; sticking with |phi| > mu_c lambda: sliding), logging it in
    the event log (ev_t, ev_i, n_ev) of :func:`pushpose.analytic.integrator.output.log_event`.

    Event functions of the boundary just crossed start at (or within rounding of) 0 and
    are set to 1e-300: inside the new mode. ``f`` (8,) receives the derivative, ``g`` (5,)
    the event values. Returns (mode, k, fs, ev_t, ev_i, n_ev, right-hand-side evaluations).
    """
    nrhs = 0
    for _ in range(4):
        if mode == FREE:
            fs = FS_NONE
        lam, phi, slip, _ok = contact_dynamics(t, y, mode, k, fs, model, form, f)
        nrhs += 1
        event_values(y, mode, k, fs, model, lam, phi, slip, line_half, g, y)
        if mode == FREE:
            break
        if g[G_PRESS] <= 0.0:
            ev_t, ev_i, n_ev = log_event(ev_t, ev_i, n_ev, t, EV_CONTACT_LOST, mode, k, FREE, -1, fs, FS_NONE)
            mode = FREE
            k = -1
            continue
        if fs == FS_STICK and g[G_FRICTION] < 0.0:
            kind, new_fs = friction_transition(t, y, mode, k, fs, model, form, f)
            nrhs += 1
            ev_t, ev_i, n_ev = log_event(ev_t, ev_i, n_ev, t, kind, mode, k, mode, k, fs, new_fs)
            fs = new_fs
            continue
        break
    for e in (G_END_A, G_END_B, G_LINE_END, G_FRICTION):
        if g[e] <= 0.0:
            g[e] = 1e-300
    return mode, k, fs, ev_t, ev_i, n_ev, nrhs
