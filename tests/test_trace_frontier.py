"""The loss-of-contact frontier in trace sensing (pushpose.analytic.trace_frontier) and the
2-D grid maxima of joint sensing, against their definitions, a constructed frontier, and
the three 2 s pushes of the duration study that the table search got wrong or found
nothing for (the global maximum's likelihood must reach the true start's)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from pushpose.analytic.batch import push_many
from pushpose.analytic.model import build_model
from pushpose.analytic.sensing import scan_grid
from pushpose.analytic.table import SenseTable
from pushpose.analytic.trace import grid_optima, grid_optima_2d, sense_trace_model
from pushpose.analytic.trace_frontier import bracket_frontier, frontier_pairs
from pushpose.studies.trace_study import _load, analytic_trace, is_right, noisy, output_times, with_duration


def test_frontier_pairs_match_the_definition():
    rng = np.random.default_rng(0)
    n, k = 40, 5
    s0 = np.arange(n) * 1e-3
    piece = np.repeat([0, 1], 20)
    U = rng.normal(size=(n, k))
    lost = rng.random(n) < 0.4
    U[lost, -1] = np.nan  # these lose contact before the last reading
    u = rng.normal(size=k)
    rss = np.where(lost, np.nan, np.sum((U - u) ** 2, axis=1))
    got = {
        (round(a, 9), round(b, 9))
        for _, a, b, _ in frontier_pairs(s0, piece, U, u, rss, perimeter=1, wrap=False)
    }
    want = set()
    for i in range(n - 1):
        if piece[i] == piece[i + 1] and lost[i] != lost[i + 1]:
            a, b = (i, i + 1) if not lost[i] else (i + 1, i)
            want.add((round(s0[a], 9), round(s0[b], 9)))
    assert got == want and want


def test_frontier_estimate_is_exact_for_residuals_linear_in_s0():
    """Where u is linear in s0 the interpolated residual is exact: the estimate is the
    least RSS over the pair on the readings both nodes predict (closed form)."""
    k = 6
    slope = np.linspace(1.0, 2.0, k)
    s0 = np.array([0.0, 1.0, 2.0])
    U = s0[:, None] * slope[None, :]
    U[2, -1] = np.nan
    u = 1.37 * slope + 0.01
    rss = np.array([np.sum((U[0] - u) ** 2), np.sum((U[1] - u) ** 2), np.nan])
    ((est, s_in, s_out, s_far),) = frontier_pairs(s0, np.zeros(3), U, u, rss, perimeter=9, wrap=False)
    assert (s_in, s_out, s_far) == (1.0, 2.0, 0.0)
    a, b = slope[:-1], u[:-1]  # least squares of s a ~ b; its minimiser lies in (1, 2)
    assert 1 < (a @ b) / (a @ a) < 2
    assert est == pytest.approx(float(b @ b - (a @ b) ** 2 / (a @ a)), rel=1e-9)


def test_bracket_frontier_on_a_known_frontier():
    """Starts below s_b = 0.1234567 lose contact before the last reading: the bracket's
    feasible end is within (points - 1)^-rounds of the pair spacing of s_b, on its side."""
    s_b, k = 0.1234567, 4
    calls = []

    def push_u(xs):
        calls.append(len(xs))
        U = np.outer(xs, np.ones(k))
        U[xs < s_b, -1] = np.nan
        return U

    lo, hi = 0.1232, 0.1236
    s, s_best, r_best = bracket_frontier(push_u, hi, lo, np.full(k, s_b), rounds=3, points=9)
    assert s_b <= s <= s_b + (hi - lo) / 8**3
    assert s_best == s and r_best == pytest.approx(k * (s - s_b) ** 2)
    assert calls == [9, 9, 9]


def test_grid_optima_2d_match_the_definition():
    rng = np.random.default_rng(5)
    v = rng.normal(size=(6, 30))
    piece = np.repeat([0, 1], 15)
    got = set(grid_optima_2d(v, piece))
    want = set()
    for j in range(6):
        for i in range(30):
            nb = [
                v[jj, ii]
                for jj in (j - 1, j, j + 1)
                for ii in (i - 1, i, i + 1)
                if (jj, ii) != (j, i) and 0 <= jj < 6 and 0 <= ii < 30 and piece[ii] == piece[i]
            ]
            if all(v[j, i] > w for w in nb):
                want.add((j, i))
    assert got == want


def test_a_diagonal_ridge_has_one_2d_maximum():
    """A ridge running diagonally in (s0, p) has a maximum in every row; a comparison with
    the rows above and below at the same s0 keeps all of them (what joint sensing did,
    crowding its re-checks with copies of one optimum); the eight-neighbour test one. A
    ridge steeper than one node per row still gives one per row (the grid's own maxima),
    which is why the refined optima are merged by pose before the re-check."""
    J, n = 8, 40
    jj, ii = np.meshgrid(np.arange(J), np.arange(n), indexing="ij")
    piece = np.zeros(n, dtype=int)
    v = -((ii - 10 - jj) ** 2) - 0.3 * (jj - 5) ** 2
    rows = [(j, int(i)) for j in range(J) for i in grid_optima(v[j], piece)]
    old = [(j, i) for j, i in rows if v[j, i] >= max(v[max(j - 1, 0), i], v[min(j + 1, J - 1), i])]
    assert len(old) > 1  # several copies of the one optimum
    assert grid_optima_2d(v, piece) == [(5, 15)]
    steep = -((ii - 10 - 2 * jj) ** 2) - 0.3 * (jj - 5) ** 2
    assert len(grid_optima_2d(steep, piece)) > 1


# ---------------------------------------------------------------------------------------
# The duration study's 2 s pushes (reports/trace/duration.csv at the commit before the
# frontier search: 4 wrong and 8 none of 244, from three starts)
# ---------------------------------------------------------------------------------------

#: (sweep start, the old outcome)
CASES = [(0.05225, "wrong"), (0.292333, "none"), (0.18625, "none")]
#: half-width (m) of the table window around the true start (the table's own nodes)
WINDOW_M = 2e-3


@pytest.fixture(scope="module")
def long_push():
    tri = _load("figure5-triangle")
    sc = replace(with_duration(tri, 2.0), sweep=tri.sweep)
    base = replace(sc, sweep=None)
    model = build_model(base)
    return sc, base, model, output_times(base)


def _window_table(model, s_true: float) -> SenseTable:
    """The rows of the full table (3000 starts per metre, 2 ms) within WINDOW_M of s_true,
    built the way :func:`pushpose.analytic.table.table_for` builds them."""
    s0, piece = scan_grid(model, 3000.0)
    sel = np.abs(s0 - s_true) <= WINDOW_M
    n_t = round(model.scenario.duration / 0.002)
    t = np.linspace(0.0, model.scenario.duration, n_t + 1)
    u = push_many(model, s0[sel], t).u
    return SenseTable("window", s0[sel], piece[sel], t, u, model.shape.perimeter)


@pytest.mark.parametrize("target,old", CASES)
def test_long_push_finds_the_optimum_at_the_frontier(long_push, target, old):
    """The study's trace of this start (sigma = 1 deg, noise draw 0): its true start is
    within micrometres of the frontier where contact is lost just after the last reading.
    The answer's log-likelihood reaches the true start's (exact pushes) and the true pose
    is among the candidates; before, no table node on the far side let the spline reach
    it (the old outcome: ``old``)."""
    sc, base, model, times = long_push
    s0 = min((v for v, _ in sc.samples()), key=lambda v: abs(v - target))
    (tr,) = analytic_trace(model, [s0], times)
    assert tr.t[-1] < tr.lost_t <= 2.0  # lost partway: the trace ends at the loss
    u = noisy(tr.u, 1.0, 0, base.name, f"{s0:.9f}", "analytic", 0, f"{base.duration:g}")
    sig = math.radians(1.0)
    res = sense_trace_model(model, tr.t, np.radians(u), sig, table=_window_table(model, s0))
    ut = push_many(model, np.array([s0]), np.concatenate([[0.0], tr.t])).u[0, 1:]
    ll_truth = -0.5 * float(np.sum((ut - np.radians(u)) ** 2)) / sig**2 - len(u) * math.log(
        sig * math.sqrt(2 * math.pi)
    )
    assert res.status in ("unique", "ambiguous")
    # the global maximum is at least the truth's likelihood (0.5: a tenth of the LR
    # threshold; the study measured a largest shortfall of 0.16 over 488 long traces)
    assert res.candidates[0].log_likelihood >= ll_truth - 0.5
    x, y, th = build_model(base, s0=s0).pose0
    assert any(is_right((c.x, c.y, c.theta), (x, y, math.degrees(th)), 1) for c in res.candidates)


def test_bounded_step_on_a_bound_solves_the_free_coordinate():
    """Linear residuals r(x) = J x - b with x[1] on its upper bound and the joint step
    pointing out: the step keeps x[1] and is the least-squares step of x[0] alone (closed
    form); inside the bounds it is the joint Gauss-Newton step."""
    from pushpose.analytic.trace import _bounded_step

    rng = np.random.default_rng(9)
    J = rng.normal(size=(12, 2))
    x_true = np.array([0.3, 2.0])  # the unconstrained optimum, beyond x[1] <= 1
    b = J @ x_true
    x = np.array([0.0, 1.0])
    r = J @ x - b
    step = _bounded_step(J, r, x, ((-5.0, 5.0), (0.0, 1.0)))
    j0 = J[:, 0]
    assert step[1] == 0.0 and step[0] == pytest.approx(-(j0 @ r) / (j0 @ j0), rel=1e-12)
    inside = _bounded_step(J, r, x, ((-5.0, 5.0), (0.0, 3.0)))
    np.testing.assert_allclose(x + inside, x_true, rtol=0, atol=1e-12)
