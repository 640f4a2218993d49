"""Pose from the whole tactile trace: maximum-likelihood s0 from u(t) readings.

A tactile finger reports the contact u at many times t_1 < ... < t_k (u0 = u(0) is the
known start). Under independent Gaussian reading noise of standard deviation sigma the
log-likelihood of an initial contact s0 is

    log L(s0) = -RSS(s0) / (2 sigma^2) - k log(sigma sqrt(2 pi)),
    RSS(s0)   = sum_i (u_i - u(s0, t_i))^2,

with u(s0, t) the analytic push from s0 (internal units: rad, or m for a line finger). An
s0 whose push loses contact before the last reading cannot explain the trace (log L = -inf).

The search is global: log L is evaluated on the precompiled table's s0 grid (every polygon
edge, vertices excluded, or around the ellipse; :mod:`pushpose.analytic.table`), every
local maximum of the grid values is refined by Gauss-Newton on a cubic spline of the
table in s0, and every optimum the likelihood-ratio test cannot reject on the table is then
re-evaluated and refined on direct pushes. Where the table's grid crosses a loss-of-contact
frontier (one node keeps contact to the last reading, its neighbour does not), the
maximum can lie between the two, out of the spline's reach; such pairs are bracketed and
refined on direct pushes too (:mod:`pushpose.analytic.trace_frontier`). The survivors are
judged by the same tests:

* ``none``: the best fit fails a chi-square goodness-of-fit test at 99.9 %
  (RSS / sigma^2 above the 0.999 quantile of chi2 with k - p degrees of freedom, p the
  number of estimated parameters), or nothing can explain the trace;
* ``unique``: every other optimum is rejected by the likelihood-ratio test at 99 %
  (2 (log L_best - log L_other) > the 0.99 quantile of chi2 with 1 degree of freedom);
* ``ambiguous`` otherwise, candidates best first.

``s0_std`` is the 1-sigma uncertainty from the likelihood's curvature (the Gauss-Newton
Fisher information sum_i (du/ds0)^2 / sigma^2, inverted). With friction unknown
(:func:`sense_trace_joint`), the same is done over (s0, mu) with a stack of tables over mu.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from numba import njit
from scipy import stats

from pushpose.analytic.batch import initial_states, push_many
from pushpose.analytic.model import PushModel, build_model
from pushpose.analytic.sensing import POSE_TOLERANCE_DEG, POSE_TOLERANCE_M, pose_distance
from pushpose.analytic.table import SenseTable, table_for
from pushpose.analytic.trace_frontier import FRONTIER_SCREEN, MAX_FRONTIERS, bracket_frontier, frontier_pairs
from pushpose.analytic.trace_polish import kept_start, polish_joint
from pushpose.errors import ScenarioError
from pushpose.geometry import PolygonShape
from pushpose.scenario import Scenario

__all__ = [
    "GOF_LEVEL",
    "LR_LEVEL",
    "TraceCandidate",
    "TraceResult",
    "check_trace",
    "grid_optima",
    "grid_optima_2d",
    "log_likelihood",
    "read_trace_csv",
    "sense_trace",
    "sense_trace_model",
    "table_lookup",
]

#: the likelihood-ratio test's level: an optimum is rejected at this confidence
LR_LEVEL = 0.99
#: the goodness-of-fit test's level: no s0 explains the trace above this quantile
GOF_LEVEL = 0.999
DEFAULT_SIGMA_DEG = 0.5
#: table optima within this much (in 2 delta log L) of the LR threshold are re-checked on
#: direct pushes: the table's interpolation error (measured in tests/test_trace.py) moves
#: 2 log L by far less than this at the noise levels of interest
RECHECK_MARGIN = 10.0
#: at most this many table optima are re-checked directly (the best ones)
MAX_RECHECK = 6
#: the step (m) of the central difference for du/ds0 on direct pushes
FD_STEP = 2e-6


@dataclass(frozen=True)
class TraceCandidate:
    """One optimum of the likelihood: ``s0`` (m), initial pose ``x, y`` (m), ``theta`` (deg),
    ``residual`` the largest |u_model - u_read| (deg, or m for a line), ``rms`` their root
    mean square, ``s0_std`` (m), ``log_likelihood``, and ``extra``: estimated friction
    values and their 1-sigma uncertainty (``{"mu": .., "mu_std": ..}``) when estimated."""

    s0: float
    x: float
    y: float
    theta: float
    residual: float
    rms: float
    s0_std: float
    log_likelihood: float
    extra: dict = field(default_factory=dict)

    def as_dict(self) -> dict[str, float]:
        return {
            "s0": self.s0,
            "x": self.x,
            "y": self.y,
            "theta": self.theta,
            "residual": self.residual,
            "s0_std": _finite_or_none(self.s0_std),
            "log_likelihood": self.log_likelihood,
            **{k: _finite_or_none(v) for k, v in self.extra.items()},
        }


def _finite_or_none(v: float) -> float | None:
    """``v``, or None (JSON null) for an infinite uncertainty (a flat likelihood)."""
    return float(v) if math.isfinite(v) else None


@dataclass(frozen=True)
class TraceResult:
    """``status`` (``unique``, ``ambiguous``, ``none``), ``candidates`` best first (those the
    likelihood-ratio test does not reject; the best one also when ``none``), ``sigma`` the
    reading noise (deg, or m), ``readings`` how many were used, ``chi2`` RSS / sigma^2 of the
    best fit and ``chi2_limit`` its 99.9 % limit, ``optima`` how many local optima were
    examined, ``pushes`` how many direct pushes were run."""

    status: str
    candidates: tuple[TraceCandidate, ...]
    sigma: float
    readings: int
    chi2: float
    chi2_limit: float
    optima: int
    pushes: int

    def as_dict(self) -> dict:
        return {
            "status": self.status,
            "candidates": [c.as_dict() for c in self.candidates],
            "sigma": self.sigma,
            "readings": self.readings,
            "chi2": _finite_or_none(self.chi2),
            "chi2_limit": self.chi2_limit,
        }


@functools.lru_cache(maxsize=64)
def lr_threshold(level: float = LR_LEVEL) -> float:
    """2 delta log L above which an optimum is rejected (chi2, 1 degree of freedom)."""
    return float(stats.chi2.ppf(level, 1))


@functools.lru_cache(maxsize=4096)
def gof_limit(readings: int, params: int, level: float = GOF_LEVEL) -> float:
    """The largest RSS / sigma^2 a fit of ``params`` parameters to ``readings`` passes."""
    return float(stats.chi2.ppf(level, max(readings - params, 1)))


# ---------------------------------------------------------------------------------------
# Input
# ---------------------------------------------------------------------------------------


def read_trace_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Times (k,) s and readings (k,) (deg, or m for a line) from a CSV with columns t,u.

    Refuses (ScenarioError naming the file and column) a missing file or column, a value
    that is not a finite number, and times that do not increase.
    """
    import pandas as pd

    p = Path(path)
    try:
        df = pd.read_csv(p, skipinitialspace=True)
    except FileNotFoundError:
        raise ScenarioError("no such file", file=str(p), key="--trace") from None
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ScenarioError(f"not a readable CSV ({reason})", file=str(p), key="--trace") from None
    df.columns = [str(c).strip() for c in df.columns]
    for col in ("t", "u"):
        if col not in df.columns:
            raise ScenarioError(f"missing column '{col}' (need columns t,u)", file=str(p), key=col)
    out = []
    for col in ("t", "u"):
        v = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            raw = df[col].iloc[bad[0]]
            shown = (
                repr(raw) if isinstance(raw, str) else ("an empty or NaN value" if pd.isna(raw) else f"{raw}")
            )
            raise ScenarioError(
                f"row {int(bad[0]) + 2}: {shown} is not a finite number",
                file=str(p),
                key=col,
            )
        out.append(v)
    t, u = out
    if t.size == 0:
        raise ScenarioError("no readings", file=str(p), key="t")
    return t, u


def check_trace(model: PushModel, t: np.ndarray, u: np.ndarray, *, source: str | None = None) -> None:
    """Refuse readings that are not finite, not increasing in time, or outside [0, T]."""
    key = "--trace"
    if t.shape != u.shape or t.ndim != 1 or t.size == 0:
        raise ScenarioError("give one u per time (two equal-length 1-D arrays)", file=source, key=key)
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(u))):
        raise ScenarioError("a reading is not a finite number", file=source, key=key)
    d = np.diff(t)
    if np.any(d <= 0):
        i = int(np.flatnonzero(d <= 0)[0])
        raise ScenarioError(
            f"times do not increase (row {i + 3}: t = {t[i + 1]:g} s after {t[i]:g} s)", file=source, key="t"
        )
    duration = model.scenario.duration
    if t[0] < 0 or t[-1] > duration * (1 + 1e-12):
        raise ScenarioError(
            f"readings span [{t[0]:g}, {t[-1]:g}] s, outside the push [0, {duration:g}] s",
            file=source,
            key="t",
        )
    if not np.any(t > 0):
        raise ScenarioError("give at least one reading after t = 0", file=source, key="t")
    if model.finger.kind == "line" and np.any(np.abs(u) >= model.finger.length / 2):
        raise ScenarioError("a reading is off the line finger", file=source, key="u")


# ---------------------------------------------------------------------------------------
# The likelihood on a grid and its local optima
# ---------------------------------------------------------------------------------------


def log_likelihood(u_pred: np.ndarray, u_read: np.ndarray, sigma: float) -> np.ndarray:
    """log L for predictions ``u_pred`` (n, k) of readings ``u_read`` (k,), noise ``sigma``
    (same units): (n,), -inf where a prediction is undefined (contact lost)."""
    r = u_pred - u_read[None, :]
    rss = np.sum(r * r, axis=1)
    k = u_read.size
    ll = -0.5 * rss / sigma**2 - k * math.log(sigma * math.sqrt(2 * math.pi))
    return np.where(np.isfinite(ll), ll, -np.inf)


def grid_optima(values: np.ndarray, piece: np.ndarray, *, wrap: bool = False) -> np.ndarray:
    """Indices of the local maxima of ``values`` (n,) on a grid split into ``piece`` (n,)
    (no comparison across pieces; a piece's end point is a maximum when it beats its one
    neighbour; with ``wrap`` the grid is periodic, one piece). Plateaus give their first
    point; -inf values are never maxima."""
    v = np.asarray(values, dtype=float)
    piece = np.asarray(piece)
    n = v.size
    if n == 0:
        return np.zeros(0, dtype=int)
    if wrap:
        left, right = np.roll(v, 1), np.roll(v, -1)
        has_left = has_right = np.ones(n, dtype=bool)
    else:
        left = np.concatenate([[-np.inf], v[:-1]])
        right = np.concatenate([v[1:], [-np.inf]])
        has_left = np.concatenate([[False], piece[1:] == piece[:-1]])
        has_right = np.concatenate([piece[:-1] == piece[1:], [False]])
    ok_left = ~has_left | (v > left)
    ok_right = ~has_right | (v >= right)
    return np.flatnonzero(np.isfinite(v) & ok_left & ok_right)


def grid_optima_2d(values: np.ndarray, piece: np.ndarray, *, wrap: bool = False) -> list[tuple[int, int]]:
    """The local maxima ``(j, i)`` of ``values`` (J, n) on a grid of J rows (a parameter) by
    n columns split into ``piece`` (n,) (as :func:`grid_optima`: no comparison across
    pieces, periodic columns with ``wrap``): the row maxima of :func:`grid_optima` that
    are at least their eight neighbours' values (strictly above those of the rows before,
    so a plateau gives one point per column run)."""
    v = np.asarray(values, dtype=float)
    J, n = v.shape
    out = []
    for j in range(J):
        for i in grid_optima(v[j], piece, wrap=wrap):
            ok = True
            for dj in (-1, 1):
                jj = j + dj
                if not 0 <= jj < J:
                    continue
                for di in (-1, 0, 1):
                    ii = i + di
                    if wrap:
                        ii %= n
                    elif not (0 <= ii < n and piece[ii] == piece[i]):
                        continue
                    w = v[jj, ii]
                    if (dj < 0 and not v[j, i] > w) or (dj > 0 and not v[j, i] >= w):
                        ok = False
            if ok:
                out.append((j, int(i)))
    return out


# ---------------------------------------------------------------------------------------
# Refinement: on the table's spline in s0, then on direct pushes
# ---------------------------------------------------------------------------------------


def _piece_bounds(model: PushModel, piece_id: int) -> tuple[float, float]:
    shape = model.shape
    if isinstance(shape, PolygonShape):
        a, b = float(shape.S[piece_id]), float(shape.S[piece_id + 1])
        eps = 1e-7 * (b - a)
        return a + eps, b - eps
    return -math.inf, math.inf


@njit(cache=True, nogil=True)
def _cubic_at(xs, ys, nvalid, s, out, dout):
    """The piecewise cubic through ``xs[:nvalid]`` (Lagrange over the four nearest nodes)
    with values ``ys`` (w, k), and its derivative, at ``s``: written into out, dout (k,)."""
    j = 0
    while j + 4 < nvalid and xs[j + 2] < s:
        j += 1
    for c in range(out.shape[0]):
        out[c] = 0.0
        dout[c] = 0.0
    for a in range(4):
        den = 1.0
        for b in range(4):
            if b != a:
                den *= xs[j + a] - xs[j + b]
        w = 1.0
        for b in range(4):
            if b != a:
                w *= s - xs[j + b]
        dw = 0.0
        for b in range(4):
            if b == a:
                continue
            term = 1.0
            for c2 in range(4):
                if c2 != a and c2 != b:
                    term *= s - xs[j + c2]
            dw += term
        w /= den
        dw /= den
        for c in range(out.shape[0]):
            out[c] += w * ys[j + a, c]
            dout[c] += dw * ys[j + a, c]


@njit(cache=True, nogil=True)
def _rss(p, u_read):
    acc = 0.0
    for c in range(p.shape[0]):
        d = p[c] - u_read[c]
        acc += d * d
    return acc


@njit(cache=True, nogil=True)
def _refine_windows(XW, IW, U, u_read, LO, HI, start, S, RSS, FI):
    """Gauss-Newton on the table's piecewise cubic in s0 for every optimum m: nodes XW[m]
    (m, w) (unwrapped s0) holding table rows IW[m] (-1: absent), search within [LO, HI],
    start at node ``start[m]``; results into S, RSS, FI (m,)."""
    k = u_read.shape[0]
    w = XW.shape[1]
    p = np.empty(k)
    g = np.empty(k)
    for m in range(XW.shape[0]):
        # the run of defined nodes around the start
        xs = np.empty(w)
        ys = np.empty((w, k))
        i0 = start[m]
        a = i0
        while a > 0 and IW[m, a - 1] >= 0 and np.all(np.isfinite(U[IW[m, a - 1]])):
            a -= 1
        b = i0
        while b < w - 1 and IW[m, b + 1] >= 0 and np.all(np.isfinite(U[IW[m, b + 1]])):
            b += 1
        r0 = _rss(U[IW[m, i0]], u_read)
        if b - a < 3:
            S[m], RSS[m], FI[m] = XW[m, i0], r0, 0.0
            continue
        nv = b - a + 1
        for q in range(nv):
            xs[q] = XW[m, a + q]
            ys[q] = U[IW[m, a + q]]
        lo = max(LO[m], xs[0])
        hi = min(HI[m], xs[nv - 1])
        s = XW[m, i0]
        best = r0
        for _ in range(16):
            _cubic_at(xs, ys, nv, s, p, g)
            jj = 0.0
            gr = 0.0
            for c in range(k):
                jj += g[c] * g[c]
                gr += g[c] * (p[c] - u_read[c])
            if not jj > 0.0:
                break
            s_new = min(max(s - gr / jj, lo), hi)
            _cubic_at(xs, ys, nv, s_new, p, g)
            r_new = _rss(p, u_read)
            tries = 0
            while r_new > best and tries < 10:  # halve an overshooting step
                s_new = 0.5 * (s_new + s)
                _cubic_at(xs, ys, nv, s_new, p, g)
                r_new = _rss(p, u_read)
                tries += 1
            if r_new > best:
                break
            done = abs(s_new - s) < 1e-11
            s = s_new
            best = r_new
            if done:
                break
        _cubic_at(xs, ys, nv, s, p, g)
        jj = 0.0
        for c in range(k):
            jj += g[c] * g[c]
        S[m], RSS[m], FI[m] = s, best, jj


@njit(cache=True, nogil=True)
def _lookup(u, tt, times, j0, u_read, out, rss):
    """Cubic Lagrange in t through four table times for every s0 and reading time, and the
    RSS against ``u_read`` per s0 (NaN where a prediction is undefined). Where the stencil
    j0[c]..j0[c]+3 holds a lost contact (NaN), it shifts left by up to two nodes, as long
    as the reading is at most one table step past the stencil's last node (a contact lost
    within the step after that node); NaN otherwise."""
    n, k = out.shape
    m = tt.shape[0]
    W = np.zeros((k, 3, 4))
    usable = np.zeros((k, 3), dtype=np.bool_)
    for c in range(k):
        tq = times[c]
        for shift in range(3):
            j = j0[c] - shift
            if j < 0:
                break
            if shift > 0 and tq > tt[j + 3] + (tt[min(j + 4, m - 1)] - tt[j + 3]):
                break
            usable[c, shift] = True
            for a in range(4):
                w = 1.0
                for b in range(4):
                    if a != b:
                        w *= (tq - tt[j + b]) / (tt[j + a] - tt[j + b])
                W[c, shift, a] = w
    for i in range(n):
        acc_rss = 0.0
        for c in range(k):
            val = np.nan
            for shift in range(3):
                if not usable[c, shift]:
                    break
                j = j0[c] - shift
                v0, v1, v2, v3 = u[i, j], u[i, j + 1], u[i, j + 2], u[i, j + 3]
                if np.isfinite(v0) and np.isfinite(v1) and np.isfinite(v2) and np.isfinite(v3):
                    val = (
                        W[c, shift, 0] * v0 + W[c, shift, 1] * v1 + W[c, shift, 2] * v2 + W[c, shift, 3] * v3
                    )
                    break
            out[i, c] = val
            d = val - u_read[c]
            acc_rss += d * d
        rss[i] = acc_rss


class _Direct:
    """Direct pushes at the reading times, counted."""

    def __init__(self, model: PushModel, times: np.ndarray, settings: dict):
        self.model = model
        self.grid = times if times[0] == 0.0 else np.concatenate([[0.0], times])
        self.off = 0 if times[0] == 0.0 else 1
        self.settings = settings
        self.count = 0

    def u(self, s0: np.ndarray) -> np.ndarray:
        """u (n, k) at the reading times for starts ``s0`` (n,)."""
        res = push_many(self.model, np.asarray(s0, dtype=float), self.grid, threads=1, **self.settings)
        self.count += len(s0)
        return res.u[:, self.off :]


def _refine_direct(
    direct: _Direct, s: float, u_read: np.ndarray, lo: float, hi: float, iterations: int = 4
) -> tuple[float, float, float]:
    """Gauss-Newton on direct pushes from ``s``: (s0, RSS, Fisher sum (du/ds0)^2).

    A start whose push loses contact before the last reading cannot explain the trace;
    when ``s`` is such a start (the table, interpolating near a loss of contact, can put
    an optimum just outside the starts that keep contact), the best start that keeps contact
    in its basin is taken first (:func:`~pushpose.analytic.trace_polish.kept_start`); a
    Gauss-Newton step that leaves those starts is halved back.
    """
    U0 = direct.u(np.array([s]))[0]
    if not np.all(np.isfinite(U0)):
        found = kept_start(direct.u, s, lo, hi, u_read)
        if found is None:
            return s, math.inf, 0.0
        s = found[0]
    best = (s, math.inf, 0.0)
    for _ in range(iterations):
        a, b = max(s - FD_STEP, lo), min(s + FD_STEP, hi)
        U = direct.u(np.array([s, a, b]))
        if not np.all(np.isfinite(U[0])):
            break
        r = U[0] - u_read
        rss = float(r @ r)
        if np.all(np.isfinite(U[1:])):
            g = (U[2] - U[1]) / (b - a)
        elif np.all(np.isfinite(U[1])):
            g = (U[0] - U[1]) / (s - a)
        elif np.all(np.isfinite(U[2])):
            g = (U[2] - U[0]) / (b - s)
        else:
            g = np.zeros_like(r)
        jj = float(g @ g)
        if rss < best[1]:
            best = (s, rss, jj)
        else:
            # the step made things worse (or left the starts that keep contact): halve it
            s = 0.5 * (s + best[0])
            continue
        if jj <= 0:
            break
        s_new = min(max(s - float(g @ r) / jj, lo), hi)
        if abs(s_new - s) < 1e-11:
            break
        s = s_new
    return best


# ---------------------------------------------------------------------------------------
# Sensing
# ---------------------------------------------------------------------------------------


def _candidate(
    model: PushModel,
    s0: float,
    rss: float,
    fisher: float,
    u_pred: np.ndarray,
    u_read: np.ndarray,
    sigma: float,
    pose: np.ndarray,
    extra: dict | None = None,
) -> TraceCandidate:
    k = u_read.size
    ext = model.finger.u_external
    ll = -0.5 * rss / sigma**2 - k * math.log(sigma * math.sqrt(2 * math.pi))
    std = math.sqrt(sigma**2 / fisher) if fisher > 0 else math.inf
    return TraceCandidate(
        float(s0 % model.shape.perimeter),
        float(pose[0]),
        float(pose[1]),
        math.degrees(float(pose[2])),
        float(ext(np.max(np.abs(u_pred - u_read)))),
        float(ext(math.sqrt(rss / k))),
        std,
        float(ll),
        dict(extra or {}),
    )


def table_lookup(table: SenseTable, times: np.ndarray) -> np.ndarray:
    """u at ``times`` (k,) for every s0 of ``table``: (n, k), the cubic Lagrange
    interpolation in t of :meth:`SenseTable.lookup`; near a loss of contact the stencil
    shifts to the last defined table times (see ``_lookup``), so a reading just before the
    loss is still predicted."""
    return _table_rss(table, times, np.zeros(len(times)))[0]


def _table_rss(table: SenseTable, times: np.ndarray, u_read: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(:func:`table_lookup`, RSS (n,) of the readings ``u_read`` (k,) for every s0)."""
    times = np.ascontiguousarray(times, dtype=float)
    tt = np.ascontiguousarray(table.t, dtype=float)
    j = np.clip(np.searchsorted(tt, times) - 2, 0, len(tt) - 4).astype(np.int64)
    out = np.empty((len(table.s0), len(times)))
    rss = np.empty(len(table.s0))
    _lookup(np.ascontiguousarray(table.u), tt, times, j, np.ascontiguousarray(u_read, dtype=float), out, rss)
    return out, rss


def _pose(model: PushModel, s0: np.ndarray) -> np.ndarray:
    """Initial poses (n, 3) of the contract's body frame (m, m, rad) for starts ``s0`` (n,)."""
    Y0, _, _ = initial_states(model, np.asarray(s0, dtype=float))
    return model.to_contract(Y0)[:, :3]


WINDOW = 3  # grid nodes each side of a grid optimum in its refinement


def _merge_poses(model: PushModel, optima: list[tuple]) -> list[tuple[tuple, np.ndarray]]:
    """Optima (tuples whose [0] is RSS and [1] is s0) best first, one per distinct initial
    pose: two starts whose poses coincide (the same s0 reached twice, or a symmetric shape's
    equivalent starts, :func:`pushpose.analytic.sensing.same_pose`) are one; with their
    poses (3,) (m, m, rad)."""
    optima = sorted(optima, key=lambda e: e[0])
    poses = _pose(model, np.array([e[1] for e in optima]))
    sym = model.shape.symmetry_order()
    out: list[tuple[tuple, np.ndarray]] = []
    for e, p in zip(optima, poses, strict=True):
        key = (float(p[0]), float(p[1]), math.degrees(float(p[2])))
        same = False
        for _, q in out:
            d, a = pose_distance(key, (float(q[0]), float(q[1]), math.degrees(float(q[2]))), sym)
            if d <= POSE_TOLERANCE_M and a <= POSE_TOLERANCE_DEG:
                same = True
                break
        if not same:
            out.append((e, p))
    return out


def _table_optima(
    model: PushModel,
    table: SenseTable,
    U: np.ndarray,
    u_read: np.ndarray,
    sigma: float,
    rss: np.ndarray | None = None,
) -> tuple[list[tuple[float, float, float, float, float]], int]:
    """Every local optimum of the likelihood on the table, refined on its cubic in s0:
    ([(RSS, s0, Fisher sum (du/ds0)^2, lo, hi)] best first, number of grid optima); lo, hi
    bound the optimum's piece (the polygon edge, vertices excluded)."""
    if rss is None:
        ll_grid = log_likelihood(U, u_read, sigma)
    else:  # the same log L up to a constant, from the fused lookup's RSS
        ll_grid = np.where(np.isfinite(rss), -0.5 * rss / sigma**2, -np.inf)
    wrap = not isinstance(model.shape, PolygonShape)
    opt = grid_optima(ll_grid, table.piece, wrap=wrap)
    n, per, w = len(table.s0), table.perimeter, 2 * WINDOW + 1
    m = len(opt)
    XW = np.zeros((m, w))
    IW = np.full((m, w), -1, dtype=np.int64)
    LO, HI, SLO, SHI = (np.empty(m) for _ in range(4))
    start = np.full(m, WINDOW, dtype=np.int64)
    for q, i in enumerate(opt):
        offs = np.arange(-WINDOW, WINDOW + 1)
        if wrap:
            idx = (i + offs) % n
            XW[q] = table.s0[i] + ((table.s0[idx] - table.s0[i] + per / 2) % per - per / 2)
            IW[q] = idx
            LO[q], HI[q] = XW[q, WINDOW - 1], XW[q, WINDOW + 1]
            SLO[q], SHI[q] = -math.inf, math.inf
        else:
            pid = int(table.piece[i])
            idx = i + offs
            inside = (idx >= 0) & (idx < n)
            inside[inside] &= table.piece[idx[inside]] == pid
            lo_p, hi_p = _piece_bounds(model, pid)
            # the spline's nodes: the piece's points near the optimum, packed from the left
            nodes = idx[inside]
            IW[q, : len(nodes)] = nodes
            XW[q, : len(nodes)] = table.s0[nodes]
            XW[q, len(nodes) :] = np.inf
            start[q] = int(np.flatnonzero(nodes == i)[0])
            # stay in the grid optimum's basin: between its neighbours, or out to the vertex
            LO[q] = table.s0[i - 1] if start[q] > 0 else lo_p
            HI[q] = table.s0[i + 1] if start[q] < len(nodes) - 1 else hi_p
            SLO[q], SHI[q] = lo_p, hi_p
    S, RSS, FI = np.empty(m), np.empty(m), np.empty(m)
    if m:
        _refine_windows(XW, IW, U, u_read, LO, HI, start, S, RSS, FI)
    out = sorted(zip(RSS, S, FI, SLO, SHI, strict=True), key=lambda r: r[0])
    return [tuple(float(v) for v in r) for r in out], m


def _frontier_optima(
    model: PushModel,
    table: SenseTable,
    direct: _Direct,
    U: np.ndarray,
    u_read: np.ndarray,
    rss_grid: np.ndarray,
    sigma: float,
    limit: float,
) -> list[tuple[float, float, float, np.ndarray]]:
    """The optima at loss-of-contact frontiers (:mod:`pushpose.analytic.trace_frontier`):
    every frontier pair whose table estimate of chi2 is below FRONTIER_SCREEN x the
    goodness-of-fit ``limit`` (at most MAX_FRONTIERS) is bracketed on pushes, then refined
    by Gauss-Newton on pushes between the frontier and the node beyond ``s_in``:
    [(RSS, s0, Fisher sum, u (k,))]."""
    pairs = frontier_pairs(
        table.s0,
        table.piece,
        U,
        u_read,
        rss_grid,
        perimeter=table.perimeter,
        wrap=not isinstance(model.shape, PolygonShape),
    )
    out = []
    for est, s_in, s_out, s_far in pairs[:MAX_FRONTIERS]:
        if est / sigma**2 > FRONTIER_SCREEN * limit:
            break
        s_b, s_best, r_best = bracket_frontier(direct.u, s_in, s_out, u_read)
        if not math.isfinite(r_best):
            continue
        lo, hi = sorted((s_b, s_far))
        s, rss, fi = _refine_direct(direct, min(max(s_best, lo), hi), u_read, lo, hi)
        if math.isfinite(rss):
            out.append((rss, s, fi, direct.u(np.array([s]))[0]))
    return out


def sense_trace_model(
    model: PushModel,
    times: np.ndarray,
    u_read: np.ndarray,
    sigma: float,
    *,
    table: SenseTable | None = None,
    settings: dict | None = None,
) -> TraceResult:
    """Sense s0 for ``model`` from readings ``u_read`` (k,) (internal units) at ``times``
    (k,) s, noise ``sigma`` (internal units, > 0). See the module docstring."""
    settings = dict(settings or {})
    times = np.asarray(times, dtype=float)
    u_read = np.asarray(u_read, dtype=float)
    src = model.scenario.source
    if not sigma > 0:
        raise ScenarioError(f"sigma must be > 0, got {sigma!r}", file=src, key="--sigma")
    table = table or table_for(model, settings=settings)
    if times[-1] > table.t[-1] * (1 + 1e-12):
        raise ScenarioError(
            f"reading at t = {times[-1]:g} s is past the table's end {table.t[-1]:g} s", file=src, key="t"
        )
    k = u_read.size
    thr = lr_threshold()
    limit = gof_limit(k, 1)
    sig_ext = float(model.finger.u_external(sigma))
    direct = _Direct(model, times, settings)
    U, rss_grid = _table_rss(table, times, u_read)
    optima, n_grid = _table_optima(model, table, U, u_read, sigma, rss_grid)
    if not optima:
        return TraceResult("none", (), sig_ext, k, math.inf, limit, 0, 0)
    best_table = optima[0][0]
    recheck = [o for o in optima if (o[0] - best_table) / sigma**2 <= thr + RECHECK_MARGIN][:MAX_RECHECK]
    # the exact likelihood of every optimum the test might keep: one direct push each
    Ud = direct.u(np.array([o[1] for o in recheck]))
    exact = []
    for (rss_t, s, fi, lo, hi), ud in zip(recheck, Ud, strict=True):
        r = ud - u_read
        rss = float(r @ r) if np.all(np.isfinite(r)) else math.inf
        if not abs(rss - rss_t) <= sigma**2:
            # the table is not accurate here (a steep or folded u(s0), or a loss of
            # contact near the last reading): refine on pushes
            s, rss, fi = _refine_direct(direct, s, u_read, lo, hi)
            ud = direct.u(np.array([s]))[0] if math.isfinite(rss) else ud
        if math.isfinite(rss):
            exact.append((rss, s, fi, ud))
    exact += _frontier_optima(model, table, direct, U, u_read, rss_grid, sigma, limit)
    if not exact:
        return TraceResult("none", (), sig_ext, k, math.inf, limit, n_grid, direct.count)
    exact.sort(key=lambda r: r[0])
    merged = _merge_poses(model, exact)
    best = merged[0][0]
    chi2 = best[0] / sigma**2
    survivors = [(e, pose) for e, pose in merged if (e[0] - best[0]) / sigma**2 <= thr]
    cands = tuple(
        _candidate(model, s, rss, fi, ud, u_read, sigma, pose) for (rss, s, fi, ud), pose in survivors
    )
    if chi2 > limit:
        status, cands = "none", cands[:1]
    else:
        status = "unique" if len(cands) == 1 else "ambiguous"
    return TraceResult(status, cands, sig_ext, k, float(chi2), limit, n_grid, direct.count)


def sense_trace(
    scenario: Scenario,
    times: Sequence[float] | np.ndarray,
    u: Sequence[float] | np.ndarray,
    *,
    sigma: float = DEFAULT_SIGMA_DEG,
    table: SenseTable | None = None,
    settings: dict | None = None,
    trace_source: str | None = None,
) -> TraceResult:
    """Sense s0 from a scenario and readings ``u`` (k,) in file units (deg, or m for a
    line) at ``times`` (k,) s, reading noise ``sigma`` in file units. ``start.s0`` is
    ignored; ``start.u0`` is the known initial contact. ``trace_source`` (the readings'
    file) is the file an error about the readings names (default: the scenario's)."""
    model = build_model(scenario)
    t = np.asarray(times, dtype=float)
    uu = np.asarray(u, dtype=float)
    check_trace(model, t, uu, source=trace_source or scenario.source)
    if not (math.isfinite(sigma) and sigma > 0):
        raise ScenarioError(f"sigma must be a finite number > 0, got {sigma!r}", key="--sigma")
    return sense_trace_model(
        model,
        t,
        np.asarray(model.finger.u_internal(uu), dtype=float),
        float(model.finger.u_internal(sigma)),
        table=table,
        settings=settings,
    )


# ---------------------------------------------------------------------------------------
# Unknown friction: the likelihood over (s0, p), p the support or the finger friction
# ---------------------------------------------------------------------------------------

#: what ``--estimate`` can name -> the scenario key it varies
ESTIMABLE = {"mu": "plane.mu", "contact.mu": "contact.mu"}
#: spacing of the table nodes over the friction coefficient
PARAM_STEP = 0.02


def parse_estimate(spec: str, scenario: Scenario) -> tuple[str, float, float]:
    """``NAME`` or ``NAME=LO:HI`` -> (scenario key, lo, hi). The default range is the
    scenario's value x [0.5, 1.5] for mu, [0, 0.5] for contact.mu."""
    name, _, rng = spec.partition("=")
    if name not in ESTIMABLE:
        raise ScenarioError(f"cannot estimate '{name}' (only {', '.join(ESTIMABLE)})", key="--estimate")
    key = ESTIMABLE[name]
    if rng:
        try:
            lo, hi = (float(v) for v in rng.split(":"))
        except ValueError:
            raise ScenarioError(f"range {rng!r} is not LO:HI", key="--estimate") from None
    elif name == "mu":
        lo, hi = 0.5 * scenario.plane.mu, 1.5 * scenario.plane.mu
    else:
        lo, hi = 0.0, 0.5
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi) or (name == "mu" and lo <= 0):
        raise ScenarioError(f"range [{lo:g}, {hi:g}] of {name} is not 0 <= LO < HI", key="--estimate")
    return key, lo, hi


@dataclass(frozen=True, eq=False)
class ParamTables:
    """Tables over s0 at friction nodes ``values`` (J,) of the scenario key ``key``; every
    table shares one s0 grid."""

    key: str
    values: np.ndarray
    tables: tuple[SenseTable, ...]
    models: tuple[PushModel, ...]


def param_tables(scenario: Scenario, key: str, lo: float, hi: float, settings: dict | None = None):
    """The (cached) tables of ``scenario`` with ``key`` at nodes every ~PARAM_STEP over
    [lo, hi] (at least 4 nodes, for the cubic in p)."""
    n = max(4, math.ceil((hi - lo) / PARAM_STEP) + 1)
    values = np.linspace(lo, hi, n)
    models = tuple(build_model(scenario.replace_value(key, float(v))) for v in values)
    tables = tuple(table_for(m, settings=settings) for m in models)
    return ParamTables(key, values, tables, models)


def _lag_weights(nodes: np.ndarray, x: float) -> tuple[int, np.ndarray, np.ndarray]:
    """(first node j, weights (4,), derivative weights (4,)) of the cubic through the four
    nodes nearest ``x``."""
    j = int(np.clip(np.searchsorted(nodes, x) - 2, 0, len(nodes) - 4))
    xs = nodes[j : j + 4]
    w, dw = np.ones(4), np.zeros(4)
    for a in range(4):
        others = [xs[b] for b in range(4) if b != a]
        den = np.prod([xs[a] - o for o in others])
        d = [x - o for o in others]
        w[a] = d[0] * d[1] * d[2] / den
        dw[a] = (d[1] * d[2] + d[0] * d[2] + d[0] * d[1]) / den
    return j, w, dw


def _bounded_step(J: np.ndarray, r: np.ndarray, x, bounds) -> np.ndarray:
    """The Gauss-Newton step (2,) for residuals ``r`` (k,) with Jacobian ``J`` (k, 2) at ``x``
    within ``bounds`` ((lo, hi), (lo, hi)): where the joint step leaves the bounds through a
    coordinate that sits on its bound, that coordinate stays and the other is solved alone
    (the constrained optimum on the bound, not the joint step's projection)."""
    step = -np.linalg.lstsq(J, r, rcond=None)[0]
    for a in range(2):
        lo, hi = bounds[a]
        at_lo = x[a] <= lo and step[a] < 0
        at_hi = x[a] >= hi and step[a] > 0
        if at_lo or at_hi:
            b = 1 - a
            jb = J[:, b]
            out = np.zeros(2)
            den = float(jb @ jb)
            out[b] = -float(jb @ r) / den if den > 0 else 0.0
            return out
    return step


def _refine_joint_table(
    s_nodes: np.ndarray, p_nodes: np.ndarray, W: np.ndarray, u_read, s_start, p_start, bounds
) -> tuple[float, float, float]:
    """Gauss-Newton over (s0, p) on the tensor cubic of ``W`` (J, w, k) (p nodes x s0 nodes):
    (s0, p, RSS)."""

    def at(s, p):
        jp, wp, dwp = _lag_weights(p_nodes, p)
        js, ws, dws = _lag_weights(s_nodes, s)
        block = W[jp : jp + 4, js : js + 4]  # (4, 4, k)
        pred = np.einsum("a,b,abk->k", wp, ws, block)
        ds = np.einsum("a,b,abk->k", wp, dws, block)
        dp = np.einsum("a,b,abk->k", dwp, ws, block)
        return pred, np.stack([ds, dp], axis=1)

    (slo, shi), (plo, phi) = bounds
    x = np.array([s_start, p_start])
    pred, _ = at(*x)
    best = float(np.sum((pred - u_read) ** 2))
    if not math.isfinite(best):
        return float(x[0]), float(x[1]), math.inf
    for _ in range(20):
        pred, J = at(*x)
        r = pred - u_read
        try:
            step = _bounded_step(J, r, x, ((slo, shi), (plo, phi)))
        except np.linalg.LinAlgError:
            break
        x_new = np.array([min(max(x[0] + step[0], slo), shi), min(max(x[1] + step[1], plo), phi)])
        r_new = float(np.sum((at(*x_new)[0] - u_read) ** 2))
        tries = 0
        while not r_new <= best and tries < 10:
            x_new = 0.5 * (x_new + x)
            r_new = float(np.sum((at(*x_new)[0] - u_read) ** 2))
            tries += 1
        if not r_new <= best:
            break
        done = np.all(np.abs(x_new - x) < [1e-11, 1e-9])
        x, best = x_new, r_new
        if done:
            break
    return float(x[0]), float(x[1]), best


def sense_trace_joint(
    scenario: Scenario,
    times: Sequence[float] | np.ndarray,
    u: Sequence[float] | np.ndarray,
    *,
    sigma: float = DEFAULT_SIGMA_DEG,
    estimate: Sequence[str] = ("mu",),
    tables: ParamTables | None = None,
    settings: dict | None = None,
    trace_source: str | None = None,
) -> TraceResult:
    """Sense s0 and one friction coefficient together (``estimate``: ``["mu"]`` or
    ``["contact.mu"]``, optionally ``NAME=LO:HI``); readings and sigma in file units;
    ``trace_source`` as in :func:`sense_trace`.

    The likelihood is evaluated on the tables over (p nodes x s0 grid), every 2-D local
    maximum is refined on their tensor cubic and, if the likelihood-ratio test might keep
    it, by a bounded Levenberg-Marquardt polish of the exact likelihood on direct pushes
    (:func:`pushpose.analytic.trace_polish.polish_joint`); the covariance of (s0, p) is
    sigma^2 (J^T J)^-1. Each candidate's ``extra`` holds the estimate and its ``_std``."""
    settings = dict(settings or {})
    if len(estimate) != 1:
        raise ScenarioError("estimate one friction coefficient at a time", key="--estimate")
    key, lo, hi = parse_estimate(estimate[0], scenario)
    name = estimate[0].partition("=")[0]
    model = build_model(scenario)
    t = np.asarray(times, dtype=float)
    uu = np.asarray(u, dtype=float)
    check_trace(model, t, uu, source=trace_source or scenario.source)
    if not (math.isfinite(sigma) and sigma > 0):
        raise ScenarioError(f"sigma must be a finite number > 0, got {sigma!r}", key="--sigma")
    sig = float(model.finger.u_internal(sigma))
    ur = np.asarray(model.finger.u_internal(uu), dtype=float)
    pt = tables or param_tables(scenario, key, lo, hi, settings)
    k = ur.size
    thr, limit = lr_threshold(), gof_limit(k, 2)
    tab0 = pt.tables[0]
    UU = np.stack([table_lookup(tb, t) for tb in pt.tables])  # (J, n, k)
    ll = np.stack([log_likelihood(Uj, ur, sig) for Uj in UU])  # (J, n)
    # 2-D local maxima: over s0 within a piece (grid_optima per p row), then against the
    # eight neighbours (a ridge running diagonally in (s0, p) gives a row maximum in every
    # row, and only one of them is a maximum among its eight neighbours)
    wrap = not isinstance(model.shape, PolygonShape)
    cand = grid_optima_2d(ll, tab0.piece, wrap=wrap)
    n = len(tab0.s0)
    refined = []
    for j, i in cand:
        pid = int(tab0.piece[i])
        if wrap:
            idx = np.arange(i - WINDOW, i + WINDOW + 1) % n
            xs = tab0.s0[i] + (
                (tab0.s0[idx] - tab0.s0[i] + tab0.perimeter / 2) % tab0.perimeter - tab0.perimeter / 2
            )
            sb = (-math.inf, math.inf)
        else:
            same = np.flatnonzero(tab0.piece == pid)
            idx = np.arange(max(same[0], i - WINDOW), min(same[-1], i + WINDOW) + 1)
            xs = tab0.s0[idx]
            sb = _piece_bounds(model, pid)
        W = UU[:, idx, :]
        if len(idx) < 4 or not np.all(np.isfinite(W)):
            rss_grid = float(np.sum((UU[j, i] - ur) ** 2))
            refined.append((rss_grid, float(tab0.s0[i]), float(pt.values[j]), sb))
            continue
        bounds = ((max(sb[0], xs[0]), min(sb[1], xs[-1])), (lo, hi))
        s, p, rss = _refine_joint_table(xs, pt.values, W, ur, float(tab0.s0[i]), float(pt.values[j]), bounds)
        refined.append((rss, s % tab0.perimeter if wrap else s, p, sb))
    sig_ext = float(model.finger.u_external(sig))
    if not refined:
        return TraceResult("none", (), sig_ext, k, math.inf, limit, 0, 0)
    refined.sort(key=lambda r: r[0])
    best_t = refined[0][0]
    within = [r for r in refined if (r[0] - best_t) / sig**2 <= thr + RECHECK_MARGIN]
    # the best of each initial pose first, then the others: grid maxima of one basin refine
    # to one optimum, and MAX_RECHECK copies of the best would crowd out the other poses;
    # the copies still follow (a copy's table optimum can be a start whose push loses
    # contact, where another copy's is not)
    firsts = [e for e, _ in _merge_poses(model, within)]
    rest = [r for r in within if not any(r is f for f in firsts)]
    recheck = (firsts + rest)[:MAX_RECHECK]
    exact, pushes = [], 0
    for _rss, s, p, sb in recheck:
        fit = polish_joint(scenario, key, t, ur, sig, s, p, sb, (lo, hi), settings)
        pushes += fit.pushes
        if math.isfinite(fit.rss):
            exact.append((fit.rss, fit.s0, fit.p, fit.jac, fit.u))
    if not exact:
        return TraceResult("none", (), sig_ext, k, math.inf, limit, len(cand), pushes)
    merged = _merge_poses(model, exact)
    best = merged[0][0]
    chi2 = best[0] / sig**2
    cands = []
    for (rss, s, p, J, ud), pose in merged:
        if (rss - best[0]) / sig**2 > thr:
            continue
        try:
            cov = sig**2 * np.linalg.inv(J.T @ J)
            s_std, p_std = math.sqrt(cov[0, 0]), math.sqrt(cov[1, 1])
        except np.linalg.LinAlgError:
            s_std = p_std = math.inf
        c = _candidate(model, s, rss, 0.0, ud, ur, sig, pose, {name: float(p), f"{name}_std": float(p_std)})
        cands.append(replace(c, s0_std=s_std))
    if chi2 > limit:
        status, cands = "none", cands[:1]
    else:
        status = "unique" if len(cands) == 1 else "ambiguous"
    return TraceResult(status, tuple(cands), sig_ext, k, float(chi2), limit, len(cand), pushes)
