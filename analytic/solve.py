"""One analytic push: start from rest, integrate, check, return the raw solution."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pushpose.analytic.integrator import integrate
from pushpose.analytic.kernels import FORM_MULTIPLIER, FORM_PAPER, initial_accelerations
from pushpose.analytic.model import PushModel
from pushpose.errors import BackendError
from pushpose.trajectory import output_grid

__all__ = ["PushSolution", "solve_push"]

_FORMS = {"paper": FORM_PAPER, "multiplier": FORM_MULTIPLIER}


@dataclass(frozen=True, eq=False)
class PushSolution:
    """Kernel output on the grid ``t`` (n,): states ``Y`` (n, 8), ``modes`` and ``ks`` (n,),
    ``lams`` (n,) normal force per unit mass (m/s^2), events as parallel arrays."""

    model: PushModel
    t: np.ndarray
    Y: np.ndarray
    modes: np.ndarray
    ks: np.ndarray
    lams: np.ndarray
    ev_t: np.ndarray
    ev_kind: np.ndarray
    ev_from: np.ndarray
    ev_to: np.ndarray
    steps: int
    rhs_evaluations: int
    initial_acceleration: tuple[float, float, float]


def solve_push(
    model: PushModel,
    *,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    formulation: str = "paper",
    max_step: float = 0.05,
    start_delay: float = 1e-9,
    max_steps: int = 200000,
    t_grid: np.ndarray | None = None,
) -> PushSolution:
    """Integrate one push of ``model`` over ``t_grid`` (default: the scenario's output grid).

    Raises :class:`BackendError` if the start from rest has no solution or the integration
    fails.
    """
    sc = model.scenario
    grid = output_grid(sc.duration, sc.output_dt) if t_grid is None else np.asarray(t_grid, float)
    arrays = model.arrays
    ax, ay, wdot, lam0, iters = initial_accelerations(model.y0, model.mode0, model.k0, arrays)
    if iters < 0 or not np.isfinite([ax, ay, wdot, lam0]).all():
        raise BackendError("the initial accelerations (Gauss's principle) did not converge", t=0.0)
    if lam0 <= 0.0:
        raise BackendError("the finger does not press on the object at the start", kind="lost_contact", t=0.0)
    d = start_delay
    y = model.y0.copy()
    y[0] += 0.5 * ax * d * d
    y[1] += 0.5 * ay * d * d
    y[2] += 0.5 * wdot * d * d
    y[3:6] = (ax * d, ay * d, wdot * d)
    (Y, modes, ks, lams, n_fill, ev_t, ev_kind, ev_from, ev_to, _n_ev, status, steps, nrhs) = integrate(
        arrays,
        _FORMS[formulation],
        y,
        model.mode0,
        model.k0,
        d,
        grid,
        rtol,
        atol,
        max_step,
        model.line_half_length,
        max_steps,
    )
    if status != 0:
        why = {1: "step limit reached", 2: "non-finite state", 3: "step size underflow"}[int(status)]
        t_fail = float(grid[max(n_fill - 1, 0)])
        raise BackendError(f"analytic integration failed near t = {t_fail:.4g} s: {why}", t=t_fail)
    # row 0 is the state at rest
    Y[0] = model.y0
    modes[0] = model.mode0
    ks[0] = model.k0
    lams[0] = lam0
    n = max(int(n_fill), 1)
    return PushSolution(
        model,
        grid[:n],
        Y[:n],
        modes[:n],
        ks[:n],
        lams[:n],
        ev_t,
        ev_kind,
        ev_from,
        ev_to,
        int(steps),
        int(nrhs),
        (float(ax), float(ay), float(wdot)),
    )
