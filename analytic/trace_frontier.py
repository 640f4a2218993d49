"""The loss-of-contact frontier of the trace likelihood (used by :mod:`pushpose.analytic.trace`).

A start whose push loses contact before the last reading cannot explain the trace, so on
a long push the set of starts that can is cut by *frontiers*: points s_b where the time
contact is lost crosses the last reading's time. Near such a frontier u(s0, t) at the late
readings is steep, and the maximum of the likelihood is often at the frontier itself (or
within a few micrometres of it), between two table nodes of which only one keeps contact
to the end (``s_in``) and the other does not (``s_out``). The table's spline cannot reach
that maximum, because it has no defined node on the far side: this module finds those
node pairs, estimates the best RSS between them from the table, and brackets the frontier
on direct pushes.

The estimate: the residual vectors of ``s_in`` and ``s_out`` on the readings both predict
(all but the last few), linearly interpolated between the two nodes and minimised in
closed form. It is not a bound (u is not linear in s0 over a node spacing near a
frontier), so a pair is refined when its estimate is below :data:`FRONTIER_SCREEN` times
the goodness-of-fit limit: every start that passes that test has chi2 below the limit. How
far the estimate is from the true start's chi2 is measured by
``python -m pushpose.studies.trace_study --part frontier`` (``reports/trace/frontier.md``:
on the 44 long-push traces whose true start lies in a frontier pair, the estimate was at
most 1.12 times the limit).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = ["FRONTIER_SCREEN", "MAX_FRONTIERS", "bracket_frontier", "frontier_pairs"]

#: a frontier pair is refined on pushes when its table estimate of chi2 (RSS / sigma^2) is
#: below this multiple of the goodness-of-fit limit (see the module docstring)
FRONTIER_SCREEN = 2.0
#: at most this many frontier pairs (the lowest estimates) are refined per trace
MAX_FRONTIERS = 6


def frontier_pairs(
    s0: np.ndarray,
    piece: np.ndarray,
    U: np.ndarray,
    u_read: np.ndarray,
    rss: np.ndarray,
    *,
    perimeter: float,
    wrap: bool,
) -> list[tuple[float, float, float, float]]:
    """The frontier pairs of a table: adjacent nodes of one piece (around the seam too when
    ``wrap``), one of which predicts every reading (finite ``rss``) and one not.

    ``s0`` (n,) m and ``piece`` (n,) are the table's grid, ``U`` (n, k) its predictions at
    the readings (NaN where contact is lost), ``u_read`` (k,) the readings, ``rss`` (n,)
    their RSS per node (NaN where any prediction is undefined). Returns
    ``[(estimate, s_in, s_out, s_far)]`` lowest estimate first: the estimated smallest RSS
    between the two nodes (see the module docstring), the node that keeps contact, the one
    that does not (unwrapped next to ``s_in`` across the seam), and the next node beyond
    ``s_in`` in the same piece (``s_in`` itself if there is none or it loses contact).
    """
    n = len(s0)
    fin = np.isfinite(rss)
    idx = np.arange(n - 1) if not wrap else np.arange(n)
    nxt = (idx + 1) % n
    cut = (fin[idx] != fin[nxt]) & ((piece[idx] == piece[nxt]) | wrap)
    out = []
    for i, j in zip(idx[cut], nxt[cut], strict=True):
        a, b = (int(i), int(j)) if fin[i] else (int(j), int(i))  # a keeps contact, b does not
        step = s0[b] - s0[a]
        if wrap:
            step = (step + perimeter / 2) % perimeter - perimeter / 2
        s_in, s_out = float(s0[a]), float(s0[a] + step)
        common = np.isfinite(U[a]) & np.isfinite(U[b])
        ra, rb = (U[a] - u_read)[common], (U[b] - u_read)[common]
        d = ra - rb
        dd = float(d @ d)
        lam = min(max(-float(rb @ d) / dd, 0.0), 1.0) if dd > 0 else 1.0
        est = float(np.sum((rb + lam * d) ** 2))
        far = a - (1 if step > 0 else -1)
        if wrap:
            far %= n
        if 0 <= far < n and (wrap or piece[far] == piece[a]) and fin[far]:
            d_far = s0[far] - s0[a]
            if wrap:
                d_far = (d_far + perimeter / 2) % perimeter - perimeter / 2
            s_far = s_in + float(d_far)
        else:
            s_far = s_in
        out.append((est, s_in, s_out, s_far))
    out.sort(key=lambda r: r[0])
    return out


def bracket_frontier(
    push_u: Callable[[np.ndarray], np.ndarray],
    s_in: float,
    s_out: float,
    u_read: np.ndarray,
    *,
    rounds: int = 3,
    points: int = 9,
) -> tuple[float, float, float]:
    """Bracket the frontier between ``s_in`` (keeps contact to the last reading) and
    ``s_out`` (does not) on direct pushes: ``rounds`` scans of ``points`` starts, each
    narrowing to the two scan points around the first start (from the ``s_out`` side)
    that keeps contact; the bracket ends (points - 1)^-rounds times the pair's spacing wide.

    ``push_u(s0 (m,)) -> u (m, k)`` predicts the readings. Returns ``(s_b, s_best, rss_best)``:
    the frontier's side that keeps contact, and the scanned start of least RSS (``s_b`` with
    RSS inf when no scanned start keeps contact: the pushes disagree with the table).
    """
    a, b = float(s_out), float(s_in)
    best_s, best_r = b, math.inf
    for _ in range(rounds):
        xs = np.linspace(a, b, points)
        U = push_u(xs)
        ok = np.all(np.isfinite(U), axis=1)
        if not ok.any():
            return b, b, math.inf
        r = np.where(ok, np.sum((np.where(ok[:, None], U, 0.0) - u_read) ** 2, axis=1), np.inf)
        q = int(np.argmin(r))
        if r[q] < best_r:
            best_s, best_r = float(xs[q]), float(r[q])
        first = int(np.argmax(ok))
        if first == 0:  # the "outside" end keeps contact on a push: no frontier to narrow
            return float(xs[0]), best_s, best_r
        a, b = float(xs[first - 1]), float(xs[first])
    return b, best_s, best_r
