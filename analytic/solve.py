"""One analytic push: start from rest, integrate, check, return the raw solution."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pushpose.analytic.integrator import integrate
from pushpose.analytic.kernels import (
    FORM_MULTIPLIER,
    FORM_PAPER,
    START_NO_CONVERGENCE,
    START_NO_MODE,
    START_NOT_UNIQUE,
    seeded_state,
    start_from_rest,
)
from pushpose.analytic.model import PushModel
from pushpose.errors import BackendError
from pushpose.trajectory import output_grid

__all__ = ["PushSolution", "solve_push"]

_FORMS = {"paper": FORM_PAPER, "multiplier": FORM_MULTIPLIER}


@dataclass(frozen=True, eq=False)
class PushSolution:
    """Kernel output on the grid ``t`` (n,): states ``Y`` (n, 8), ``modes`` and ``ks`` (n,),
    ``lams`` and ``phis`` (n,) normal and tangential finger force per unit mass (m/s^2),
    ``fss`` (n,) finger-friction state (see :mod:`pushpose.analytic.kernels`), events as
    parallel arrays."""

    model: PushModel
    t: np.ndarray
    Y: np.ndarray
    modes: np.ndarray
    ks: np.ndarray
    lams: np.ndarray
    phis: np.ndarray
    fss: np.ndarray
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
    ax, ay, wdot, lam0, phi0, fs0, start = start_from_rest(model.y0, model.mode0, model.k0, arrays)
    if start == START_NO_MODE:
        raise BackendError(
            "no consistent start from rest with finger friction: neither sticking nor sliding "
            "either way satisfies Coulomb's law (a Painleve-type start)",
            kind="painleve",
            t=0.0,
        )
    if start == START_NOT_UNIQUE:
        raise BackendError(
            "the start from rest with finger friction is not unique: sticking and sliding are both "
            "consistent (a Painleve-type start)",
            kind="painleve",
            t=0.0,
        )
    if start == START_NO_CONVERGENCE or not np.isfinite([ax, ay, wdot, lam0]).all():
        raise BackendError("the initial accelerations (Gauss's principle) did not converge", t=0.0)
    if lam0 <= 0.0:
        raise BackendError("the finger does not press on the object at the start", kind="lost_contact", t=0.0)
    d = start_delay
    y = seeded_state(model.y0, ax, ay, wdot, d)
    (Y, modes, ks, lams, phis, fss, n_fill, ev_t, ev_kind, ev_from, ev_to, _n_ev, status, steps, nrhs) = (
        integrate(
            arrays,
            _FORMS[formulation],
            y,
            model.mode0,
            model.k0,
            fs0,
            d,
            grid,
            rtol,
            atol,
            max_step,
            model.line_half_length,
            max_steps,
        )
    )
    if status != 0:
        why = {
            1: "step limit reached",
            2: "non-finite state",
            3: "step size underflow",
            4: "sliding friction at the finger has no consistent solution (Painleve-type)",
        }[int(status)]
        t_fail = float(grid[max(n_fill - 1, 0)])
        kind = "painleve" if status == 4 else "numerical"
        raise BackendError(f"analytic integration failed near t = {t_fail:.4g} s: {why}", kind=kind, t=t_fail)
    # row 0 is the state at rest
    Y[0] = model.y0
    modes[0] = model.mode0
    ks[0] = model.k0
    lams[0] = lam0
    phis[0] = phi0
    fss[0] = fs0
    n = max(int(n_fill), 1)
    return PushSolution(
        model,
        grid[:n],
        Y[:n],
        modes[:n],
        ks[:n],
        lams[:n],
        phis[:n],
        fss[:n],
        ev_t,
        ev_kind,
        ev_from,
        ev_to,
        int(steps),
        int(nrhs),
        (float(ax), float(ay), float(wdot)),
    )
