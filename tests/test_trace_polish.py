"""The Levenberg-Marquardt polish of a joint (s0, mu) optimum (pushpose.analytic.trace_polish)
against oracles: a dense 2-D scan of the exact likelihood, and the exact zero of a noise-free
trace.

The trace is one of the support-friction study's (``reports/trace/mu.csv``: Figure 5
triangle, s0 = 0.230917 m, mu = 0.2644, sigma = 1 deg, noise draw 2) on which the earlier
Gauss-Newton search on direct pushes stopped at (0.230603 m, mu = 0.34), 0.55 in log L below
the true (s0, mu), along a direction where the likelihood barely changes with mu.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from conftest import bundled

from pushpose.analytic.batch import push_many
from pushpose.analytic.model import build_model
from pushpose.analytic.trace import _piece_bounds
from pushpose.analytic.trace_polish import polish_joint
from pushpose.studies.trace_study import analytic_trace, noisy, output_times

S0, MU, SIGMA_DEG, REP = 0.23091666666666666, 0.26437387821518843, 1.0, 2
#: where the Gauss-Newton search of the committed study ended on this trace
OLD_END = (0.230603044, 0.34)


@pytest.fixture(scope="module")
def trace():
    base = replace(bundled("figure5-triangle"), sweep=None)
    times = output_times(base)
    model = build_model(base.replace_value("plane.mu", MU))
    (tr,) = analytic_trace(model, [S0], times)
    u = noisy(tr.u, SIGMA_DEG, 0, "mu", f"{S0:.9f}", f"{MU:.9f}", REP)
    pid = int(np.searchsorted(model.shape.S, S0) - 1)
    return base, model, tr, np.radians(u), _piece_bounds(model, pid)


def _chi2(base, s0s, mu, tr, u_read, sigma):
    grid = np.concatenate([[0.0], tr.t])
    U = push_many(build_model(base.replace_value("plane.mu", float(mu))), np.asarray(s0s), grid).u[:, 1:]
    return np.sum((U - u_read) ** 2, axis=1) / sigma**2


def test_polish_reaches_the_dense_scan_maximum(trace):
    """From the old search's end, the polish reaches the maximum of a dense scan of the
    exact likelihood (s0 every 0.02 mm over +-0.4 mm, mu every 0.008 over [0.2, 0.4]):
    chi2 no larger than the scan's smallest (the scan's points are feasible, so the true
    minimum is at most that), at a point within two scan cells of the scan's best, and
    below the true (s0, mu)'s chi2 (a global maximum cannot be below the truth's)."""
    base, _, tr, u_read, sb = trace
    sigma = math.radians(SIGMA_DEG)
    old = float(_chi2(base, [OLD_END[0]], OLD_END[1], tr, u_read, sigma)[0])
    truth = float(_chi2(base, [S0], MU, tr, u_read, sigma)[0])
    assert (old - truth) / 2 > 0.5  # the oracle is exercised: the old end is a search miss
    fit = polish_joint(base, "plane.mu", tr.t, u_read, sigma, *OLD_END, sb, (0.2, 0.4))
    chi2 = fit.rss / sigma**2
    S = np.linspace(fit.s0 - 4e-4, fit.s0 + 4e-4, 41)
    P = np.linspace(0.2, 0.4, 26)
    C = np.array([_chi2(base, S, p, tr, u_read, sigma) for p in P])
    j, i = np.unravel_index(np.nanargmin(C), C.shape)
    assert chi2 <= C[j, i] + 1e-9, (chi2, C[j, i])
    assert abs(fit.s0 - S[i]) <= 2 * (S[1] - S[0]) and abs(fit.p - P[j]) <= 2 * (P[1] - P[0])
    assert chi2 < truth
    # the reported Jacobian is the pushes' at the result (central differences)
    assert fit.jac.shape == (len(tr.t), 2) and np.all(np.isfinite(fit.jac))


def test_polish_reaches_the_exact_zero_of_a_noise_free_trace(trace):
    """Noise-free readings at the true (s0, mu): from 0.4 mm and 0.04 off, the polish
    ends at the truth (RSS at the integrator's level, mu within 1e-4)."""
    base, _, tr, _, sb = trace
    sigma = math.radians(0.05)
    fit = polish_joint(base, "plane.mu", tr.t, np.radians(tr.u), sigma, S0 + 4e-4, MU + 0.04, sb, (0.2, 0.4))
    assert fit.rss / sigma**2 < 1e-4
    assert fit.p == pytest.approx(MU, abs=1e-4) and fit.s0 == pytest.approx(S0, abs=1e-6)


def test_polish_stays_inside_its_bounds(trace):
    """Bounds are honoured: with mu confined to [0.30, 0.40] (the unconstrained optimum is
    near 0.245) the polish ends on the bound 0.30, at the best s0 for mu = 0.30 (a scan)."""
    base, _, tr, u_read, sb = trace
    sigma = math.radians(SIGMA_DEG)
    fit = polish_joint(base, "plane.mu", tr.t, u_read, sigma, S0, 0.35, sb, (0.30, 0.40))
    assert fit.p == pytest.approx(0.30, abs=1e-9)
    S = np.linspace(fit.s0 - 4e-4, fit.s0 + 4e-4, 81)
    C = _chi2(base, S, 0.30, tr, u_read, sigma)
    assert fit.rss / sigma**2 <= np.nanmin(C) + 1e-9


def test_a_start_that_loses_contact_is_moved_to_one_that_keeps_it():
    """A table optimum can sit just outside the starts that keep contact to the last
    reading (the tables interpolate near a loss of contact; bullet@best's mu study met one,
    reports/trace/mu_bullet_best_none.txt). On the Figure 5 triangle at mu = 0.4 the push
    keeps contact through t = 1 s from s0 >= 0.24355 m and loses it before from 0.2435 m
    down. Noise-free readings from s0 = 0.2437 m: from the start 0.2433 m, whose push loses
    contact, the polish scans the basin and ends at the truth (RSS at the integrator's level)."""
    base = replace(bundled("figure5-triangle"), sweep=None)
    times = output_times(base)
    model = build_model(base.replace_value("plane.mu", 0.4))
    truth, start = 0.2437, 0.2433
    grid = np.concatenate([[0.0], times])
    U = push_many(model, np.array([truth, start]), grid).u[:, 1:]
    assert np.all(np.isfinite(U[0])) and not np.all(np.isfinite(U[1]))  # the case is exercised
    pid = int(np.searchsorted(model.shape.S, truth) - 1)
    sigma = math.radians(0.05)
    fit = polish_joint(
        base, "plane.mu", times, U[0], sigma, start, 0.4, _piece_bounds(model, pid), (0.2, 0.4)
    )
    assert fit.rss / sigma**2 < 1e-4
    assert fit.s0 == pytest.approx(truth, abs=1e-6) and fit.p == pytest.approx(0.4, abs=1e-4)
