"""One analytic push: start from rest, integrate, check, return the raw solution."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pushpose.analytic.integrator import ST_OK, ST_PAINLEVE, STATUS_TEXT, EventLog, integrate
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
    ``fss`` (n,) finger-friction state (see :mod:`pushpose.analytic.kernels`), ``events`` the
    integrator's :class:`pushpose.analytic.integrator.EventLog`."""

    model: PushModel
    t: np.ndarray
    Y: np.ndarray
    modes: np.ndarray
    ks: np.ndarray
    lams: np.ndarray
    phis: np.ndarray
    fss: np.ndarray
    events: EventLog
    steps: int
    rhs_evaluations: int
    initial_acceleration: tuple[float, float, float]

    @property
    def ev_t(self) -> np.ndarray:
        """Event times (n_events,), s."""
        return self.events.t

    @property
    def ev_kind(self) -> np.ndarray:
        """Event kinds (n_events,), EV_* of :mod:`pushpose.analytic.integrator`."""
        return self.events.kind


def check_start_delay(start_delay: float) -> None:
    """Refuse a seeding delay that is not positive (ValueError): exactly at rest the friction
    directions are those of the acceleration field, which the integration cannot see."""
    if not start_delay > 0.0:
        raise ValueError(
            f"start_delay must be > 0 s (got {start_delay!r}): the integration is seeded just after "
            "the start from rest, where the object already moves"
        )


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
    check_start_delay(start_delay)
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
    res = integrate(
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
    if res.status != ST_OK:
        t_fail = float(grid[max(res.n_filled - 1, 0)])
        kind = "painleve" if res.status == ST_PAINLEVE else "numerical"
        why = STATUS_TEXT[int(res.status)]
        raise BackendError(f"analytic integration failed near t = {t_fail:.4g} s: {why}", kind=kind, t=t_fail)
    # row 0 is the state at rest
    res.Y[0] = model.y0
    res.modes[0] = model.mode0
    res.ks[0] = model.k0
    res.lams[0] = lam0
    res.phis[0] = phi0
    res.fss[0] = fs0
    n = max(int(res.n_filled), 1)
    return PushSolution(
        model,
        grid[:n],
        res.Y[:n],
        res.modes[:n],
        res.ks[:n],
        res.lams[:n],
        res.phis[:n],
        res.fss[:n],
        res.events,
        int(res.n_steps),
        int(res.n_rhs),
        (float(ax), float(ay), float(wdot)),
    )
