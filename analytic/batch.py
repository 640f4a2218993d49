"""Many analytic pushes at once: one compiled call over initial contacts s0.

Sensing, its table and the Table 1 reproduction run thousands of pushes that share
everything but s0. :func:`push_many` sets the initial poses up vectorised and runs the start
from rest and the integration of every s0 in compiled loops on threads (the loop releases
the GIL). It calls the same kernels as a single push: there is one copy of the physics.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from numba import njit

from pushpose.analytic.integrator import integrate
from pushpose.analytic.kernels import EDGE, FREE, SMOOTH, START_OK, seeded_state, start_from_rest
from pushpose.analytic.model import PushModel
from pushpose.analytic.solve import _FORMS, check_start_delay
from pushpose.geometry import EllipseShape, PolygonShape
from pushpose.jobs import thread_budget

__all__ = ["BatchResult", "initial_states", "push_many"]

STATUS_NO_START = 10  # the start from rest failed (no convergence, or no push)


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Pushes for ``s0`` (n,) on the grid ``t`` (m,).

    ``u`` (n, m) finger contact (internal units: rad, or m for a line), NaN once contact is
    lost; ``theta`` (n, m) rad; ``x``, ``y`` (n, m) m; ``status`` (n,) 0 when the push ran
    (see :func:`pushpose.analytic.integrator.integrate`, 10 when the start failed).
    """

    s0: np.ndarray
    t: np.ndarray
    u: np.ndarray
    theta: np.ndarray
    x: np.ndarray
    y: np.ndarray
    status: np.ndarray


def initial_states(model: PushModel, s0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Initial states (n, 8), modes (n,) and edge indices (n,) for arc lengths s0 (n,)."""
    shape, finger = model.shape, model.finger
    s0 = np.mod(np.asarray(s0, dtype=float), shape.perimeter)
    u0 = model.y0[6]
    nf = finger.normal(u0)
    af = finger.point(u0)
    nb = shape.normal(s0)
    beta = shape.point(s0)
    theta = math.atan2(-nf[1], -nf[0]) - np.arctan2(nb[:, 1], nb[:, 0])
    theta = np.remainder(theta + math.pi, 2 * math.pi) - math.pi
    c, s = np.cos(theta), np.sin(theta)
    x = af[0] - (c * beta[:, 0] - s * beta[:, 1])
    y = af[1] - (s * beta[:, 0] + c * beta[:, 1])
    n = len(s0)
    Y0 = np.zeros((n, 8))
    Y0[:, 0], Y0[:, 1], Y0[:, 2], Y0[:, 6] = x, y, theta, u0
    if isinstance(shape, PolygonShape):
        Y0[:, 7] = s0
        ks = np.clip(np.searchsorted(shape.S, s0, side="right") - 1, 0, len(shape.vertices) - 1)
        modes = np.full(n, EDGE, dtype=np.int64)
    else:
        assert isinstance(shape, EllipseShape)
        Y0[:, 7] = shape.param_of_s(s0)
        ks = np.zeros(n, dtype=np.int64)
        modes = np.full(n, SMOOTH, dtype=np.int64)
    return model.to_kernel(Y0), modes, ks.astype(np.int64)


@njit(cache=True, nogil=True)
def _run_batch(
    arrays,
    form,
    Y0,
    modes,
    ks,
    t_grid,
    rtol,
    atol,
    h_max,
    line_half,
    max_steps,
    delay,
    lo,
    hi,
    U,
    TH,
    X,
    YY,
    status,
):
    """Pushes lo..hi-1, written into the output arrays (rows of those indices)."""
    for i in range(lo, hi):
        y0 = Y0[i].copy()
        ax, ay, wdot, lam, _phi, fs0, start = start_from_rest(y0, modes[i], ks[i], arrays)
        if start != START_OK or not lam > 0.0:
            status[i] = STATUS_NO_START
            continue
        y = seeded_state(y0, ax, ay, wdot, delay)
        res = integrate(
            arrays, form, y, modes[i], ks[i], fs0, delay, t_grid, rtol, atol, h_max, line_half, max_steps
        )
        Yo = res.Y
        mo = res.modes
        nfill = res.n_filled
        status[i] = res.status
        U[i, 0] = y0[6]
        TH[i, 0] = y0[2]
        X[i, 0] = y0[0]
        YY[i, 0] = y0[1]
        for j in range(1, nfill):
            TH[i, j] = Yo[j, 2]
            X[i, j] = Yo[j, 0]
            YY[i, j] = Yo[j, 1]
            if mo[j] != FREE:
                U[i, j] = Yo[j, 6]


def push_many(
    model: PushModel,
    s0: np.ndarray,
    t_grid: np.ndarray,
    *,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    formulation: str = "paper",
    max_step: float = 0.05,
    start_delay: float = 1e-9,
    max_steps: int = 200000,
    threads: int | None = None,
) -> BatchResult:
    """Push ``model``'s object from every initial contact ``s0`` (n,) and sample ``t_grid``.

    ``t_grid`` must start at 0. Settings as :class:`pushpose.analytic.backend.AnalyticSimulator`;
    ``threads`` defaults to this process's budget (:func:`pushpose.jobs.thread_budget`:
    one per core, or the job layer's share in a worker, so workers x threads never exceeds
    the cores).
    """
    check_start_delay(start_delay)
    s0 = np.ascontiguousarray(s0, dtype=float)
    t_grid = np.ascontiguousarray(t_grid, dtype=float)
    if t_grid[0] != 0.0:
        raise ValueError("t_grid must start at 0")
    Y0, modes, ks = initial_states(model, s0)
    n, m = len(s0), len(t_grid)
    U, TH, X, YY = (np.full((n, m), np.nan) for _ in range(4))
    status = np.zeros(n, dtype=np.int64)
    args = (
        model.arrays,
        _FORMS[formulation],
        Y0,
        modes,
        ks,
        t_grid,
        rtol,
        atol,
        max_step,
        model.line_half_length,
        max_steps,
        start_delay,
    )
    outs = (U, TH, X, YY, status)
    n_threads = max(1, min(threads or thread_budget(), n // 8 or 1))
    if n_threads == 1:
        _run_batch(*args, 0, n, *outs)
    else:
        # interleaved chunks balance slow and fast pushes between the threads
        bounds = np.linspace(0, n, 8 * n_threads + 1).astype(int)
        with ThreadPoolExecutor(n_threads) as pool:
            list(
                pool.map(lambda k: _run_batch(*args, bounds[k], bounds[k + 1], *outs), range(len(bounds) - 1))
            )
    X, YY = model.contract_xy(X, YY, TH)
    return BatchResult(s0, t_grid, U, TH, X, YY, status)
