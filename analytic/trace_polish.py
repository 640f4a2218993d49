"""The exact likelihood over (s0, p) maximised continuously: a bounded Levenberg-Marquardt
(trust-region) polish on direct pushes.

With one friction coefficient p unknown, the log-likelihood of a trace is
-RSS(s0, p) / (2 sigma^2) + const, RSS the sum of squared differences between the readings
(k,) and the analytic push from s0 at the coefficient p. Where the likelihood barely changes
with p (a flat direction), a plain Gauss-Newton step overshoots along it and a search that
stops at the first step that does not improve ends below the optimum. :func:`polish_joint`
minimises the whitened residuals (u(s0, p) - u_read) / sigma with
:func:`scipy.optimize.least_squares` (``trf``: a trust region, i.e. Levenberg-Marquardt
damping, that honours the bounds of the polygon edge and of the range of p), the Jacobian by
central differences on direct pushes (one-sided at a bound). A start whose push loses
contact before the last reading cannot explain the trace; inside the search such a point
gets residuals of :data:`LOST_RESIDUAL` per reading, so the trust region steps back; a
start that loses contact (the tables, interpolating near a loss of contact, can put an
optimum just outside the starts that keep contact) is first moved to the best start that
keeps contact within 2 :data:`FD_STEP_SCAN` of it in s0.

Used by the joint sensing (:func:`pushpose.analytic.trace.sense_trace_joint`) on each
optimum and by the study's ideal observer over (s0, mu) on each of its grid optima.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from pushpose.analytic.batch import push_many
from pushpose.analytic.model import PushModel, build_model
from pushpose.scenario import Scenario

__all__ = ["FD_STEP_SCAN", "LOST_RESIDUAL", "JointFit", "kept_start", "polish_joint"]

#: the whitened residual (in sigma) of each reading of a push that loses contact
LOST_RESIDUAL = 1e3
#: central-difference steps: s0 (m) and the coefficient p
FD_STEP_S = 2e-6
#: half-width (m) of the scan of a start whose push loses contact (:func:`kept_start`; about
#: the tables' s0 spacing)
FD_STEP_SCAN = 3e-4
FD_STEP_P = 1e-5
#: least_squares' limit on residual evaluations per polish
MAX_EVALS = 60


@dataclass(frozen=True)
class JointFit:
    """A polished optimum: ``s0`` (m), ``p``, ``rss`` (internal units squared; inf when the
    start cannot explain the trace), ``jac`` (k, 2) d u / d(s0, p) at the result (internal
    units per m, per unit of p), ``u`` (k,) the push's readings there, ``pushes`` run."""

    s0: float
    p: float
    rss: float
    jac: np.ndarray | None
    u: np.ndarray | None
    pushes: int


class _Pushes:
    """Direct pushes at the reading times for (s0, p), one model per p (cached), counted."""

    def __init__(self, scenario: Scenario, key: str, times: np.ndarray, settings: dict):
        self.scenario, self.key, self.settings = scenario, key, settings
        self.grid = times if times[0] == 0.0 else np.concatenate([[0.0], times])
        self.off = 0 if times[0] == 0.0 else 1
        self.models: dict[float, PushModel] = {}
        self.count = 0

    def u(self, s0: np.ndarray, p: float) -> np.ndarray:
        """u (n, k) at the reading times (internal units) for starts ``s0`` (n,) at ``p``."""
        m = self.models.get(p)
        if m is None:
            if len(self.models) > 64:
                self.models.clear()
            m = self.models[p] = build_model(self.scenario.replace_value(self.key, float(p)))
        self.count += len(s0)
        res = push_many(m, np.asarray(s0, dtype=float), self.grid, threads=1, **self.settings)
        return res.u[:, self.off :]


def kept_start(
    u_at: Callable[[np.ndarray], np.ndarray], s0: float, lo: float, hi: float, u_read: np.ndarray
) -> tuple[float, np.ndarray] | None:
    """The start that keeps contact to the last reading with the least RSS against
    ``u_read`` (k,), among 17 evenly spaced over [s0 - 2 h, s0 + 2 h] within [lo, hi] m
    (h = :data:`FD_STEP_SCAN`): (s0 m, its readings (k,)), or None when none keeps contact.
    ``u_at(xs)`` gives the pushes' readings (n, k) for starts ``xs`` (n,), non-finite where
    contact is lost. Both refinements on direct pushes (the s0-only ``trace._refine_direct``
    and :func:`polish_joint`) scan so from a start whose push loses contact."""
    xs = np.linspace(max(lo, s0 - 2 * FD_STEP_SCAN), min(hi, s0 + 2 * FD_STEP_SCAN), 17)
    Us = u_at(xs)
    keep = np.all(np.isfinite(Us), axis=1)
    if not keep.any():
        return None
    rs = np.where(keep, np.sum((np.where(keep[:, None], Us, 0.0) - u_read) ** 2, axis=1), np.inf)
    best = int(np.argmin(rs))
    return float(xs[best]), Us[best]


def polish_joint(
    scenario: Scenario,
    key: str,
    times: np.ndarray,
    u_read: np.ndarray,
    sigma: float,
    s0: float,
    p: float,
    sbounds: tuple[float, float],
    pbounds: tuple[float, float],
    settings: dict | None = None,
) -> JointFit:
    """Maximise the exact likelihood of readings ``u_read`` (k,) (internal units, noise
    ``sigma``) at ``times`` (k,) s over s0 in ``sbounds`` (m) and the scenario key ``key`` in
    ``pbounds``, from (``s0``, ``p``) (clipped into the bounds)."""
    settings = dict(settings or {})
    times = np.asarray(times, dtype=float)
    u_read = np.asarray(u_read, dtype=float)
    pushes = _Pushes(scenario, key, times, settings)
    lo = np.array([sbounds[0], pbounds[0]], dtype=float)
    hi = np.array([sbounds[1], pbounds[1]], dtype=float)
    x0 = np.clip(np.array([s0, p], dtype=float), lo, hi)
    u0 = pushes.u(np.array([x0[0]]), float(x0[1]))[0]
    if not np.all(np.isfinite(u0)):
        # the tables, interpolating near a loss of contact, can put an optimum just outside
        # the starts that keep contact: polish from the best start that keeps it nearby
        found = kept_start(lambda xs: pushes.u(xs, float(x0[1])), float(x0[0]), lo[0], hi[0], u_read)
        if found is None:
            return JointFit(float(x0[0]), float(x0[1]), math.inf, None, None, pushes.count)
        x0, u0 = np.array([found[0], x0[1]]), found[1]

    def resid(x: np.ndarray) -> np.ndarray:
        u = pushes.u(np.array([x[0]]), float(x[1]))[0]
        return np.where(np.isfinite(u), (u - u_read) / sigma, LOST_RESIDUAL)

    def jac(x: np.ndarray) -> np.ndarray:
        s, q = float(x[0]), float(x[1])
        sa, sb = max(s - FD_STEP_S, lo[0]), min(s + FD_STEP_S, hi[0])
        pa, pb = max(q - FD_STEP_P, lo[1]), min(q + FD_STEP_P, hi[1])
        Us = pushes.u(np.array([sa, sb]), q)
        Ua = pushes.u(np.array([s]), pa)[0]
        Ub = pushes.u(np.array([s]), pb)[0]
        J = np.stack([(Us[1] - Us[0]) / (sb - sa), (Ub - Ua) / (pb - pa)], axis=1) / sigma
        return np.where(np.isfinite(J), J, 0.0)

    if not np.all(lo < hi):
        raise ValueError(f"empty bounds {sbounds}, {pbounds}")
    sol = least_squares(
        resid,
        x0,
        jac=jac,
        bounds=(lo, hi),
        method="trf",
        x_scale="jac",
        ftol=1e-10,
        xtol=1e-12,
        gtol=1e-10,
        max_nfev=MAX_EVALS,
    )
    x = np.clip(sol.x, lo, hi)
    u = pushes.u(np.array([x[0]]), float(x[1]))[0]
    if not np.all(np.isfinite(u)):  # the polish cannot end outside contact, but be exact
        x, u = x0, u0
    r = u - u_read
    rss = float(r @ r)
    r0 = u0 - u_read
    if float(r0 @ r0) < rss:  # never worse than the start
        x, u, rss = x0, u0, float(r0 @ r0)
    J = jac(x) * sigma
    return JointFit(float(x[0]), float(x[1]), rss, J, u, pushes.count)
