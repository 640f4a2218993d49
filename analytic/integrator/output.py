"""What the integrator hands back: output rows on the time grid, the event log, the result.

The event log grows as needed (doubling), so no event is ever dropped. Events carry named
fields: the kind (``EV_*`` of :mod:`pushpose.analytic.integrator.transitions`), the contact
mode and feature index before and after, and the finger-friction state before and after.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from pushpose.analytic.integrator.step import dense
from pushpose.analytic.kernels import FREE, FS_NONE, contact_dynamics

__all__ = ["EventLog", "Integration", "fill_rest", "fill_rows", "log_event", "new_event_log"]

#: Initial capacity of the event log (it grows beyond).
EVENT_LOG_START = 64

# columns of the integer part of the event log
E_KIND, E_MODE_FROM, E_K_FROM, E_MODE_TO, E_K_TO, E_FS_FROM, E_FS_TO = 0, 1, 2, 3, 4, 5, 6


class EventLog(NamedTuple):
    """Events in time order, parallel arrays (n,): ``t`` s, ``kind`` (EV_*), contact mode and
    feature index (polygon edge or vertex k, -1 for none) before and after, finger-friction
    state (FS_*) before and after."""

    t: np.ndarray
    kind: np.ndarray
    mode_from: np.ndarray
    k_from: np.ndarray
    mode_to: np.ndarray
    k_to: np.ndarray
    fs_from: np.ndarray
    fs_to: np.ndarray


class Integration(NamedTuple):
    """One integration on the output grid (n,): states ``Y`` (n, 8), contact ``modes`` and
    ``ks`` (n,), ``lams``/``phis`` (n,) normal and tangential finger force per unit mass
    (m/s^2), ``fss`` (n,) finger friction state; ``n_filled`` rows written; ``events``;
    ``status`` (ST_* of :mod:`pushpose.analytic.integrator`); step and right-hand-side
    counts."""

    Y: np.ndarray
    modes: np.ndarray
    ks: np.ndarray
    lams: np.ndarray
    phis: np.ndarray
    fss: np.ndarray
    n_filled: int
    events: EventLog
    status: int
    n_steps: int
    n_rhs: int


@njit(cache=True)
def new_event_log():
    """An empty event log: (times (cap,), integer fields (cap, 7), count 0)."""
    return np.zeros(EVENT_LOG_START), np.zeros((EVENT_LOG_START, 7), dtype=np.int64), 0


@njit(cache=True)
def log_event(ev_t, ev_i, n, t, kind, mode_from, k_from, mode_to, k_to, fs_from, fs_to):
    """Append one event, doubling the log when it is full. Returns (ev_t, ev_i, n + 1)."""
    if n == ev_t.shape[0]:
        t_new = np.zeros(2 * n)
        i_new = np.zeros((2 * n, 7), dtype=np.int64)
        t_new[:n] = ev_t
        i_new[:n] = ev_i
        ev_t = t_new
        ev_i = i_new
    ev_t[n] = t
    row = ev_i[n]
    row[E_KIND] = kind
    row[E_MODE_FROM] = mode_from
    row[E_K_FROM] = k_from
    row[E_MODE_TO] = mode_to
    row[E_K_TO] = k_to
    row[E_FS_FROM] = fs_from
    row[E_FS_TO] = fs_to
    return ev_t, ev_i, n + 1


@njit(cache=True)
def event_log(ev_t, ev_i, n):
    """The first n logged events as an :class:`EventLog`."""
    return EventLog(
        ev_t[:n].copy(),
        ev_i[:n, E_KIND].copy(),
        ev_i[:n, E_MODE_FROM].copy(),
        ev_i[:n, E_K_FROM].copy(),
        ev_i[:n, E_MODE_TO].copy(),
        ev_i[:n, E_K_TO].copy(),
        ev_i[:n, E_FS_FROM].copy(),
        ev_i[:n, E_FS_TO].copy(),
    )


@njit(cache=True)
def new_rows(nout):
    """Output arrays for nout grid rows, unfilled: (Y, modes, ks, lams, phis, fss)."""
    return (
        np.full((nout, 8), np.nan),
        np.full(nout, -1, dtype=np.int64),
        np.full(nout, -1, dtype=np.int64),
        np.full(nout, np.nan),
        np.full(nout, np.nan),
        np.zeros(nout, dtype=np.int64),
    )


@njit(cache=True)
def fill_rows(t, h, t_acc, y, K, mode, k, fs, model, form, t_grid, n_fill, rows, ymid, f):
    """Write the grid rows with t_grid[n_fill] <= t_acc from the dense output of the step
    (t, h); ``rows`` = (Y, modes, ks, lams, phis, fss). Returns (n_fill, rhs evaluations)."""
    Y, modes, ks, lams, phis, fss = rows
    nout = t_grid.shape[0]
    nrhs = 0
    while n_fill < nout and t_grid[n_fill] <= t_acc + 1e-15:
        x = min((t_grid[n_fill] - t) / h, 1.0)
        dense(y, h, K, x, ymid)
        lam, phi, _slip, _ok = contact_dynamics(t_grid[n_fill], ymid, mode, k, fs, model, form, f)
        nrhs += 1
        Y[n_fill, :] = ymid
        modes[n_fill] = mode
        ks[n_fill] = k
        free = mode == FREE
        lams[n_fill] = 0.0 if free else lam
        phis[n_fill] = 0.0 if free else phi
        fss[n_fill] = FS_NONE if free else fs
        n_fill += 1
    return n_fill, nrhs


@njit(cache=True)
def fill_rest(y, n_fill, rows):
    """At rest: the remaining rows keep the final pose, with zero velocity. Returns n rows."""
    Y, modes, ks, lams, phis, fss = rows
    nout = Y.shape[0]
    while n_fill < nout:
        Y[n_fill, :] = y
        Y[n_fill, 3:6] = 0.0
        modes[n_fill] = FREE
        ks[n_fill] = -1
        lams[n_fill] = 0.0
        phis[n_fill] = 0.0
        fss[n_fill] = FS_NONE
        n_fill += 1
    return n_fill
