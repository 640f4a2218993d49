"""Pose from the whole tactile trace, measured: trace sensing against an ideal observer.

The study behind issue 14's targets (``python -m pushpose.studies.trace_study --out
reports/trace``). A push is run on a backend (the analytic model or an engine: by default
every engine available here, :func:`default_backends`); its
trace u(t) is read at every output time after 0 up to the first loss of contact; Gaussian
noise N(0, sigma) is added to every reading; and three methods sense the initial pose:

* ``trace``: :func:`pushpose.analytic.trace.sense_trace` (the table, then direct pushes);
* ``three_contact``: the paper's method on the same noisy readings at T/2 and T
  (:func:`pushpose.analytic.table.sense_with_table`, tolerance max(0.05 deg, 3 sigma), as
  :mod:`pushpose.studies.experiment`);
* ``ideal``: the test oracle, :class:`IdealObserver`: the exact likelihood (direct pushes
  on a dense grid of s0, 0.1 mm) at the same reading times, the same likelihood-ratio and
  goodness-of-fit tests, no table, no refinement.

The sensing assumes reading noise ``max(sigma, SIGMA_FLOOR_DEG)``: a likelihood needs a
noise level, and at sigma = 0 the engines' own difference from the analytic model is the
noise. Its RMS over a trace is the column ``model_rms_deg`` of ``reports/trace/sweeps.csv``
(on the Figure 5 triangle sweep: median 0.017 deg and largest 0.035 deg for pymunk, median
0.067 deg and largest 0.098 deg for MuJoCo).

Outcomes per method: ``success`` (unique and the true pose: centroid within 1 mm and
orientation within 0.5 deg, up to the shape's symmetry), ``wrong`` (unique, not the true
pose), ``ambiguous`` (with ``true_found``: whether a candidate is the true pose), ``none``
(nothing explains the readings), ``no_data`` (the push failed, or lost contact before the
method's readings). Ratios are over ALL traces.

Beside the strict 1 mm criterion, the likelihood-ratio view (trace and ideal; columns
``M_truth_rejected``, ``M_truth_in_interval``, ``truth_ll``): whether the same 99 % test
rejects the true start against the method's best, and whether the truth lies inside one
of the method's candidates' 99 % likelihood-ratio intervals on the ideal observer's grid.
The summaries print both (``ambiguous_true_found``, the target's, and
``ambiguous_true_in_lr``) and split the strict misses of ambiguous answers into: truth
inside a candidate's interval but > 1 mm from its point; truth not rejected yet outside
every candidate's interval (a surviving optimum the method did not report: a search
miss); truth rejected.

Data: ``analytic``, an engine, or ``ENGINE@RECIPE`` (a scorecard recipe, e.g. ``mujoco@best``,
with the engine's own noise draws so that recipes are compared on the same noise).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import re
import sys
import time
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pushpose.analytic.batch import push_many
from pushpose.analytic.model import PushModel, build_model
from pushpose.analytic.sensing import pose_distance, scan_grid
from pushpose.analytic.trace import (
    GOF_LEVEL,
    LR_LEVEL,
    gof_limit,
    grid_optima,
    log_likelihood,
    lr_threshold,
)
from pushpose.analytic.trace_polish import polish_joint
from pushpose.atomic import atomic_write, atomic_write_bytes, atomic_write_text, output_folder
from pushpose.errors import ScenarioError
from pushpose.geometry import PolygonShape
from pushpose.scenario import Scenario

__all__ = [
    "IdealObserver",
    "Trace",
    "analytic_trace",
    "backend_spec",
    "default_backends",
    "engine_trace",
    "is_right",
    "lr_interval_contains",
    "merge_sweeps",
    "noise_source",
    "noisy",
    "run_trace_study",
    "with_duration",
]

#: the true pose: centroid within this (m) ...
POSITION_TOL_M = 1e-3
#: ... and orientation within this (deg), up to the shape's symmetry
THETA_TOL_DEG = 0.5
#: the smallest reading noise the sensing assumes (deg); see the module docstring
SIGMA_FLOOR_DEG = 0.1
#: grid spacing of the ideal observer (m)
IDEAL_SPACING_M = 1e-4
METHODS = ("trace", "three_contact", "ideal")
#: recipes the sweeps run beside their engine's default when that engine is available:
#: MuJoCo at its best recipe (``mujoco@best``: the engine's error against the model is
#: smaller, the noise draws are MuJoCo's own, so the two MuJoCo rows are a paired comparison)
RECIPE_BACKENDS = {"mujoco": ("mujoco@best",)}
OUTCOMES = ("success", "ambiguous", "wrong", "none", "no_data")


@dataclass(frozen=True)
class Trace:
    """Readings of one push: times ``t`` (k,) s (after 0, up to the first loss of contact),
    ``u`` (k,) deg, ``lost_t`` the time contact was lost (NaN if never), ``status`` ``ok``
    or why there is no trace."""

    t: np.ndarray
    u: np.ndarray
    lost_t: float = math.nan
    status: str = "ok"


def default_backends(report: bool = True) -> tuple[list[str], dict[str, str]]:
    """The sweeps' data without ``--backend``: analytic and every engine available here
    (:func:`pushpose.studies.experiment.default_backends`, the registry's availability as
    ``pushpose backends`` decides it), each followed by its :data:`RECIPE_BACKENDS`.
    Returns (backends, {unavailable engine: the registry's reason with its install hint});
    with ``report`` the unavailable ones are printed to stderr as ``skipped-unavailable``."""
    from pushpose.studies.experiment import default_backends as available

    names, skipped = available(report)
    return [x for n in names for x in (n, *RECIPE_BACKENDS.get(n, ()))], skipped


def check_backends(backends: Sequence[str]) -> None:
    """Refuse a backend that cannot run here: ScenarioError for an unknown engine or recipe
    (key ``--backend``), BackendUnavailable (with the install hint) for an engine that is
    not installed."""
    from pushpose.registry import get_backend

    for b in backends:
        if b != "analytic":
            get_backend(backend_spec(b)[0])


def merge_sweeps(old: pd.DataFrame, new: pd.DataFrame) -> pd.DataFrame:
    """The rows of ``old`` whose (scenario, backend) is not in ``new``, then ``new``:
    a run on some backends replaces exactly their rows and keeps every other data source."""
    ran = set(zip(new["scenario"], new["backend"], strict=True))
    keep = [(sc, b) not in ran for sc, b in zip(old["scenario"], old["backend"], strict=True)]
    df = pd.concat([old[keep], new], ignore_index=True)
    # each scenario's rows together, in the order the scenarios first appear (stable)
    order = {sc: i for i, sc in enumerate(dict.fromkeys([*old["scenario"], *new["scenario"]]))}
    return df.sort_values("scenario", key=lambda c: c.map(order), kind="stable", ignore_index=True)


def with_duration(sc: Scenario, duration: float) -> Scenario:
    """The scenario with its (single-segment) finger motion lasting ``duration`` s."""
    if len(sc.motion) != 1:
        raise ValueError("with_duration needs a single motion segment")
    return replace(sc, motion=[replace(sc.motion[0], duration=float(duration))], sweep=None)


def output_times(sc: Scenario) -> np.ndarray:
    """The output grid after 0 (s): dt, 2 dt, ..., T."""
    n = round(sc.duration / sc.output_dt)
    return sc.duration * np.arange(1, n + 1) / n


def _truncate(t: np.ndarray, u: np.ndarray, contact: np.ndarray | None = None) -> Trace:
    bad = ~np.isfinite(u) if contact is None else (contact == "none") | ~np.isfinite(u)
    keep = t > 0
    idx = np.flatnonzero(bad & keep)
    if idx.size:
        lost = float(t[idx[0]])
        sel = keep & (t < lost)
    else:
        lost, sel = math.nan, keep
    if not sel.any():
        return Trace(np.zeros(0), np.zeros(0), lost, "lost_contact")
    return Trace(t[sel].copy(), u[sel].copy(), lost)


def analytic_trace(model: PushModel, s0s: Sequence[float], times: np.ndarray) -> list[Trace]:
    """Noise-free analytic traces (deg) from every start in ``s0s`` at ``times`` (k,)."""
    b = push_many(model, np.asarray(s0s, dtype=float), np.concatenate([[0.0], times]))
    out = []
    for i in range(len(s0s)):
        if b.status[i] != 0 and not np.any(np.isfinite(b.u[i, 1:])):
            out.append(Trace(np.zeros(0), np.zeros(0), math.nan, "failed"))
            continue
        out.append(_truncate(times, np.degrees(b.u[i, 1:])))
    return out


def backend_spec(spec: str) -> tuple[str, dict[str, Any]]:
    """``ENGINE`` or ``ENGINE@RECIPE`` (a recipe of the engine's ``scorecard_recipes``, e.g.
    ``mujoco@best``) -> (engine name, constructor settings). Unknown recipe: ScenarioError
    naming the known ones (key ``--backend``)."""
    from pushpose.studies.scorecard import recipes_for

    name, _, recipe = spec.partition("@")
    if not recipe:
        return name, {}
    known = {r.name: dict(r.settings) for r in recipes_for(name)}
    if recipe not in known:
        raise ScenarioError(
            f"unknown recipe '{recipe}' of '{name}' (known: {', '.join(known)})", key="--backend"
        )
    return name, known[recipe]


def engine_trace(sample: Scenario, backend: str, cache: Path) -> Trace:
    """The trace of ``sample`` on ``backend`` (deg; ``ENGINE`` or ``ENGINE@RECIPE``,
    :func:`backend_spec`), cached in ``cache`` under the job layer's fingerprint: the
    package's source hash, the engine's name and version, its effective settings and the
    sample (:func:`pushpose.fingerprint.fingerprint`)."""
    from pushpose.errors import BackendError
    from pushpose.fingerprint import engine_identity, fingerprint, scenario_identity
    from pushpose.registry import make_backend

    engine, overrides = backend_spec(backend)
    be = make_backend(engine, **overrides)
    key = fingerprint(
        "trace_study.engine_trace",
        engine=engine_identity(engine),
        settings=be.settings_for(sample),
        sample=scenario_identity(sample),
    )[:16]
    path = cache / engine / f"{sample.name}-{sample.start.s0:.6f}-{key}.npz"
    if path.exists():
        with np.load(path) as z:
            return Trace(z["t"], z["u"], float(z["lost_t"]), str(z["status"]))
    try:
        traj = be.run(sample)
        tr = _truncate(np.asarray(traj.t, float), np.asarray(traj.u, float), np.asarray(traj.contact))
    except BackendError as exc:
        tr = Trace(np.zeros(0), np.zeros(0), math.nan, f"failed: {exc}".splitlines()[0])
    import io

    buf = io.BytesIO()
    np.savez(buf, t=tr.t, u=tr.u, lost_t=tr.lost_t, status=tr.status)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, buf.getvalue())
    return tr


def noise_source(backend: str) -> str:
    """The name that seeds ``backend``'s noise draws: the engine's for ``ENGINE@RECIPE``
    (so that an engine's recipes are a paired comparison on the same noise), else ``backend``."""
    return backend.partition("@")[0]


def noisy(u: np.ndarray, sigma: float, *parts: Any) -> np.ndarray:
    """``u`` plus N(0, sigma) noise seeded by ``parts`` (ints and strings)."""
    if sigma == 0.0:
        return u.copy()
    seq = [zlib.crc32(str(p).encode()) for p in parts] + [round(sigma * 1e6)]
    return u + np.random.default_rng(np.random.SeedSequence(seq)).normal(0.0, sigma, u.shape)


def is_right(pose: tuple[float, float, float], truth: tuple[float, float, float], symmetry: int) -> bool:
    """Whether ``pose`` (m, m, deg) is the true pose (1 mm, 0.5 deg, up to symmetry)."""
    d, a = pose_distance(pose, truth, symmetry)
    return d <= POSITION_TOL_M and a <= THETA_TOL_DEG


class IdealObserver:
    """The test oracle: the exact log-likelihood on a dense s0 grid.

    ``U`` (n, m) is u(s0, t) in rad from direct pushes (no table, no interpolation) for the
    grid ``s0`` (n,) (every polygon edge, vertices excluded; spacing ``spacing`` m) at
    ``times`` (m,). :meth:`observe` applies the same tests as the trace sensing to the grid
    optima: unique when every other optimum is rejected at 99 %, none when the best fails
    the 99.9 % goodness of fit; candidates are merged by pose (up to symmetry).
    """

    def __init__(self, model: PushModel, times: np.ndarray, spacing: float = IDEAL_SPACING_M):
        self.model = model
        self.times = np.asarray(times, dtype=float)
        self.s0, self.piece = scan_grid(model, 1.0 / spacing)
        b = push_many(model, self.s0, np.concatenate([[0.0], self.times]))
        self.U = b.u[:, 1:]
        Y0 = np.stack([b.x[:, 0], b.y[:, 0], b.theta[:, 0]], axis=1)
        self.poses = np.column_stack([Y0[:, 0], Y0[:, 1], np.degrees(Y0[:, 2])])
        self.wrap = not isinstance(model.shape, PolygonShape)
        shape = model.shape
        self.edge_bounds = (
            [(float(shape.S[k]), float(shape.S[k + 1])) for k in range(len(shape.vertices))]
            if isinstance(shape, PolygonShape)
            else []
        )

    def observe(self, u_deg: np.ndarray, sigma_deg: float) -> dict[str, Any]:
        """Status and candidates for readings ``u_deg`` (k,) at the first k times."""
        k = len(u_deg)
        sigma = math.radians(sigma_deg)
        ll = log_likelihood(self.U[:, :k], np.radians(u_deg), sigma)
        opt = grid_optima(ll, self.piece, wrap=self.wrap)
        if opt.size == 0:
            return {"status": "none", "candidates": []}
        opt = opt[np.argsort(-ll[opt])]
        sym = self.model.shape.symmetry_order()
        merged: list[int] = []
        for i in opt:
            if not any(
                pose_distance(tuple(self.poses[i]), tuple(self.poses[j]), sym)[0] <= 5e-4
                and pose_distance(tuple(self.poses[i]), tuple(self.poses[j]), sym)[1] <= 0.5
                for j in merged
            ):
                merged.append(int(i))
        best = merged[0]
        chi2 = -2 * (ll[best] + k * math.log(sigma * math.sqrt(2 * math.pi)))
        keep = [i for i in merged if 2 * (ll[best] - ll[i]) <= lr_threshold()]
        if chi2 > gof_limit(k, 1):
            status, keep = "none", keep[:1]
        else:
            status = "unique" if len(keep) == 1 else "ambiguous"
        return {
            "status": status,
            "candidates": [tuple(self.poses[i]) for i in keep],
            "s0": [float(self.s0[i]) for i in keep],
            "ll": ll,
            "ll_best": float(ll[best]),
        }

    def in_lr_interval(self, ll: np.ndarray, ll_best: float, s_true: float, s_cands: Sequence[float]) -> bool:
        """Whether the start ``s_true`` (m) lies in the likelihood-ratio interval of one of
        the candidates ``s_cands`` (m) (:func:`lr_interval_contains`) for this observer's
        grid log-likelihood ``ll`` (n,) of the readings, against the best ``ll_best``. A
        symmetric shape's equivalent starts of ``s_true`` count too. The caller checks that
        the truth itself is not rejected (the grid brackets it, it does not evaluate it)."""
        per = self.model.shape.perimeter
        sym = self.model.shape.symmetry_order()
        return lr_interval_contains(
            self.s0,
            self.piece,
            2.0 * (ll_best - ll) <= lr_threshold(),
            [(s_true + q * per / sym) % per for q in range(sym)],
            s_cands,
            perimeter=per,
            wrap=self.wrap,
            edge_bounds=self.edge_bounds,
        )


def lr_interval_contains(
    s0: np.ndarray,
    piece: np.ndarray,
    keep: np.ndarray,
    truths: Sequence[float],
    s_cands: Sequence[float],
    *,
    perimeter: float,
    wrap: bool,
    edge_bounds: Sequence[tuple[float, float]] = (),
) -> bool:
    """Whether one of the starts ``truths`` (m) lies in a candidate's likelihood-ratio
    interval on a grid: ``s0`` (n,) m increasing, ``piece`` (n,) its pieces, ``keep`` (n,)
    the grid starts the test does not reject. A candidate ``s_cands[i]`` (m; a survivor,
    so not rejected itself) has the grid starts kept on each side of it (on its piece;
    around the closed boundary with ``wrap``), and its interval reaches out to
    (excluding) the first rejected start on each side, or the piece's end
    ``edge_bounds[piece]`` (lo, hi) m. The interval is thus exact up to one grid spacing
    on each side, also when it is narrower than the spacing (a candidate between two
    rejected grid starts has the interval between them)."""
    n = len(s0)
    per = perimeter
    for sc in s_cands:
        if wrap:
            sc = sc % per
            r = int(np.searchsorted(s0, sc))  # first grid start at or after sc (n: past the end)
            lo_i, hi_i = r - 1, r  # unwrapped indices: walk outwards while kept
            steps = 0
            while keep[lo_i % n] and steps < n:
                lo_i, steps = lo_i - 1, steps + 1
            while keep[hi_i % n] and steps < n:
                hi_i, steps = hi_i + 1, steps + 1
            if steps >= n:
                return True
            lo = s0[lo_i % n] + (lo_i // n) * per
            hi = s0[hi_i % n] + (hi_i // n) * per
            if any(lo < st + shift < hi for st in truths for shift in (-per, 0.0, per)):
                return True
            continue
        # the candidate's piece: the edge holding it
        pid = next((k for k, (e0, e1) in enumerate(edge_bounds) if e0 <= sc <= e1), None)
        if pid is None:
            continue
        on = np.flatnonzero(piece == pid)
        xs = s0[on]
        r = int(np.searchsorted(xs, sc))
        lo_i, hi_i = r - 1, r
        while lo_i >= 0 and keep[on[lo_i]]:
            lo_i -= 1
        while hi_i < len(on) and keep[on[hi_i]]:
            hi_i += 1
        lo = xs[lo_i] if lo_i >= 0 else edge_bounds[pid][0]
        hi = xs[hi_i] if hi_i < len(on) else edge_bounds[pid][1]
        if any(lo < st < hi for st in truths):
            return True
    return False


def _outcome(status: str, poses: list, truth, symmetry: int) -> tuple[str, bool]:
    right = [is_right(tuple(p), truth, symmetry) for p in poses]
    if status == "unique":
        return ("success" if right[0] else "wrong"), right[0]
    if status == "ambiguous":
        return "ambiguous", any(right)
    return "none", False


def _three_contact(sc: Scenario, tr: Trace, u_noisy: np.ndarray, sigma: float, table, truth, sym):
    from pushpose.analytic.table import sense_with_table
    from pushpose.studies.experiment import noise_tolerance_deg

    T = sc.duration
    idx = []
    for t in (T / 2, T):
        j = np.flatnonzero(np.abs(tr.t - t) <= 1e-9 * T)
        if not j.size:
            return "no_data", False
        idx.append(int(j[0]))
    contacts = [(float(tr.t[i]), float(u_noisy[i])) for i in idx]
    try:
        res = sense_with_table(sc, contacts, tolerance=noise_tolerance_deg(sigma), table=table)
    except ScenarioError:
        return "none", False
    return _outcome(res.status, [(c.x, c.y, c.theta) for c in res.candidates], truth, sym)


def evaluate(
    sc: Scenario,
    model: PushModel,
    table,
    ideal: IdealObserver,
    s0: float,
    tr: Trace,
    sigma: float,
    rep: int,
    backend: str,
    seed: int = 0,
) -> dict[str, Any]:
    """One row: the three methods on one noisy trace (see the module docstring)."""
    from pushpose.analytic.trace import sense_trace

    sym = model.shape.symmetry_order()
    m_true = build_model(sc, s0=s0)
    x, y, th = m_true.pose0
    truth = (float(x), float(y), math.degrees(th))
    row: dict[str, Any] = {
        "scenario": sc.name,
        "duration": sc.duration,
        "backend": backend,
        "sigma_deg": sigma,
        "s0": s0,
        "rep": rep,
        "readings": len(tr.t),
        "lost_t": tr.lost_t,
    }
    if tr.status != "ok" or len(tr.t) == 0:
        for m in METHODS:
            row[f"{m}_outcome"], row[f"{m}_true_found"] = "no_data", False
        return row
    # an engine's recipes (ENGINE@RECIPE) get the engine's noise draws: a paired comparison
    engine = noise_source(backend)
    u = noisy(tr.u, sigma, seed, sc.name, f"{s0:.9f}", engine, rep, f"{sc.duration:g}")
    sig_used = max(sigma, SIGMA_FLOOR_DEG)
    t0 = time.perf_counter()
    res = sense_trace(sc, tr.t, u, sigma=sig_used, table=table)
    row["trace_ms"] = 1e3 * (time.perf_counter() - t0)
    row["trace_outcome"], row["trace_true_found"] = _outcome(
        res.status, [(c.x, c.y, c.theta) for c in res.candidates], truth, sym
    )
    row["trace_n"] = len(res.candidates)
    if res.candidates:
        # the candidate nearest the truth: its centroid distance (m) and s0 error in its s0_std
        near = min(res.candidates, key=lambda c: pose_distance((c.x, c.y, c.theta), truth, sym))
        row["trace_nearest_m"] = pose_distance((near.x, near.y, near.theta), truth, sym)[0]
        err = _s0_error(near.s0, s0, model, (near.x, near.y, near.theta), truth, sym)
        row["trace_nearest_z"] = abs(err) / near.s0_std if near.s0_std > 0 else math.inf
        c = res.candidates[0]
        row["trace_s0"], row["trace_s0_std"] = c.s0, c.s0_std
        row["trace_ll"] = c.log_likelihood
        row["trace_s0_err"] = _s0_error(c.s0, s0, model, (c.x, c.y, c.theta), truth, sym)
    row["three_contact_outcome"], row["three_contact_true_found"] = _three_contact(
        sc, tr, u, sigma, table, truth, sym
    )
    obs = ideal.observe(u, sig_used)
    row["ideal_outcome"], row["ideal_true_found"] = _outcome(obs["status"], obs["candidates"], truth, sym)
    _lr_checks(row, model, ideal, obs, s0, tr, u, sig_used, res)
    return row


def _lr_checks(row: dict, model: PushModel, ideal: IdealObserver, obs: dict, s0: float, tr, u, sig_used, res):
    """The likelihood-ratio view of the answer, beside the strict 1 mm one: the exact
    log-likelihood of the true start (``truth_ll``), and per method (trace, ideal)
    whether the same 99 % test rejects the truth against the method's best
    (``M_truth_rejected``: 2 (log L_best - log L_truth) > the threshold; Wilks: about 1 %
    of traces) and whether the truth lies in one of the method's candidates' likelihood
    -ratio intervals on the ideal observer's grid (``M_truth_in_interval``,
    :meth:`IdealObserver.in_lr_interval`)."""
    sig = math.radians(sig_used)
    ut = push_many(model, np.array([s0]), np.concatenate([[0.0], tr.t])).u[0, 1:]
    rss = float(np.sum((ut - np.radians(u)) ** 2))
    k = len(u)
    truth_ll = (
        -0.5 * rss / sig**2 - k * math.log(sig * math.sqrt(2 * math.pi)) if math.isfinite(rss) else -math.inf
    )
    row["truth_ll"] = truth_ll
    thr = lr_threshold()
    answers = {
        "trace": (res.candidates[0].log_likelihood, [c.s0 for c in res.candidates])
        if res.candidates
        else None,
        "ideal": (obs["ll_best"], obs["s0"]) if obs["candidates"] else None,
    }
    for m, ans in answers.items():
        if ans is None:
            row[f"{m}_truth_rejected"], row[f"{m}_truth_in_interval"] = True, False
            continue
        ll_best, s_cands = ans
        rejected = not 2.0 * (ll_best - truth_ll) <= thr
        row[f"{m}_truth_rejected"] = rejected
        row[f"{m}_truth_in_interval"] = (not rejected) and ideal.in_lr_interval(
            obs["ll"], ll_best, s0, s_cands
        )


def _mismatch(tr: Trace, ref: Trace) -> float:
    """RMS (deg) of a trace's difference from the analytic one, over their common times."""
    k = min(len(tr.t), len(ref.t))
    if k == 0 or not np.allclose(tr.t[:k], ref.t[:k], rtol=0, atol=1e-9):
        return math.nan
    return float(np.sqrt(np.mean((tr.u[:k] - ref.u[:k]) ** 2)))


def _s0_error(s_est: float, s_true: float, model: PushModel, pose, truth, sym: int) -> float:
    """s_est - s_true (m) along the boundary, shortest way round; for a symmetric shape
    the equivalent start nearest the estimate."""
    per = model.shape.perimeter
    best = math.inf
    for q in range(sym):
        d = (s_est - (s_true + q * per / sym) + per / 2) % per - per / 2
        if abs(d) < abs(best):
            best = d
    return float(best)


# ---------------------------------------------------------------------------------------
# Summaries
# ---------------------------------------------------------------------------------------


def summarize(df: pd.DataFrame, keys: Sequence[str]) -> pd.DataFrame:
    """Per group of ``keys`` and method: counts of each outcome and the targets' ratios."""
    rows = []
    for vals, g in df.groupby(list(keys), sort=False):
        vals = vals if isinstance(vals, tuple) else (vals,)
        base = dict(zip(keys, vals, strict=True))
        n = len(g)
        ideal_right = g["ideal_outcome"] == "success"
        for m in METHODS:
            o = g[f"{m}_outcome"]
            counts = {k: int((o == k).sum()) for k in OUTCOMES}
            amb = o == "ambiguous"
            r = {
                **base,
                "method": m,
                "traces": n,
                **counts,
                "success_all": counts["success"] / n if n else math.nan,
                "wrong_all": counts["wrong"] / n if n else math.nan,
                "ambiguous_true_found": float(g.loc[amb, f"{m}_true_found"].mean())
                if amb.any()
                else math.nan,
                "success_where_ideal_success": float((o[ideal_right] == "success").mean())
                if ideal_right.any()
                else math.nan,
                **_lr_summary(g, m, amb),
            }
            rows.append(r)
    return pd.DataFrame(rows)


#: the likelihood-ratio columns of :func:`summarize` (trace and ideal only)
LR_COLUMNS = (
    "ambiguous_true_in_lr",
    "ambiguous_true_found_or_in_lr",
    "ambiguous_misses",
    "misses_in_interval",
    "misses_not_rejected_outside",
    "misses_rejected",
    "truth_not_rejected",
    "search_misses",
)


#: the counts among them (printed as integers)
COUNT_COLUMNS = frozenset(
    [
        "ambiguous_misses",
        "misses_in_interval",
        "misses_not_rejected_outside",
        "misses_rejected",
        "search_misses",
    ]
)


def _lr_summary(g: pd.DataFrame, m: str, amb: pd.Series) -> dict[str, float]:
    """The likelihood-ratio measures beside the strict ones (NaN where not measured):
    ``ambiguous_true_in_lr`` the share of ambiguous answers whose true start lies in a
    candidate's 99 % likelihood-ratio interval (``ambiguous_true_found_or_in_lr``: that or
    a candidate within 1 mm / 0.5 deg); of the ambiguous answers without a
    candidate within 1 mm (``ambiguous_misses``), how many have the truth inside a
    candidate's interval, not rejected yet outside every candidate's interval (a surviving
    optimum the method did not report), or rejected by the test; ``truth_not_rejected``
    over every answered trace (Wilks: about 99 %); ``search_misses`` (trace) the traces whose
    best log-likelihood is below the true start's by more than 0.5."""
    out = dict.fromkeys(LR_COLUMNS, math.nan)
    col_in, col_rej = f"{m}_truth_in_interval", f"{m}_truth_rejected"
    if col_in not in g:
        return out
    inside = g[col_in].fillna(False).astype(bool)
    rejected = g[col_rej].fillna(True).astype(bool)
    answered = g[f"{m}_outcome"].isin(["success", "wrong", "ambiguous"])
    miss = amb & ~g[f"{m}_true_found"].fillna(False).astype(bool)
    out["ambiguous_true_in_lr"] = float(inside[amb].mean()) if amb.any() else math.nan
    found = g[f"{m}_true_found"].fillna(False).astype(bool)
    out["ambiguous_true_found_or_in_lr"] = float((inside | found)[amb].mean()) if amb.any() else math.nan
    out["ambiguous_misses"] = int(miss.sum())
    out["misses_in_interval"] = int((miss & inside).sum())
    out["misses_not_rejected_outside"] = int((miss & ~inside & ~rejected).sum())
    out["misses_rejected"] = int((miss & rejected).sum())
    out["truth_not_rejected"] = float((~rejected[answered]).mean()) if answered.any() else math.nan
    if m == "trace" and "truth_ll" in g:
        out["search_misses"] = int(((g["truth_ll"] - g["trace_ll"]) > 0.5).sum())
    return out


def calibration(df: pd.DataFrame) -> dict[str, float]:
    """Share of unique trace answers (right or wrong) whose true s0 is within 2 s0_std."""
    u = df[(df["trace_outcome"].isin(["success", "wrong"])) & np.isfinite(df.get("trace_s0_std", np.nan))]
    inside = (u["trace_s0_err"].abs() <= 2 * u["trace_s0_std"]).mean() if len(u) else math.nan
    return {"unique_answers": len(u), "inside_2_std": float(inside)}


def calibration_by_backend(df: pd.DataFrame) -> dict[str, dict[str, float]]:
    """:func:`calibration` of each data source's rows at sigma > 0, in the rows' order of
    backends. The issue's target (95 % +- 3 %) is the analytic data's: ``s0_std`` carries the
    reading noise only, not an engine's own error from the model."""
    d = df[df["sigma_deg"] > 0]
    return {str(b): calibration(d[d["backend"] == b]) for b in dict.fromkeys(d["backend"])}


def _calibration_line(info: dict) -> str:
    """The summary's calibration sentence: per data source (when recorded), then pooled."""
    pooled = info["calibration"]
    per = info.get("calibration_by_backend") or {}
    parts = [f"{b} {100 * c['inside_2_std']:.1f} % of {c['unique_answers']}" for b, c in per.items()]
    head = "Calibration (unique trace answers, sigma > 0): the true s0 within 2 s0_std in "
    if not parts:
        return head + f"{100 * pooled['inside_2_std']:.1f} % of {pooled['unique_answers']}."
    return (
        head
        + "; ".join(parts)
        + f"; all sources pooled {100 * pooled['inside_2_std']:.1f} % of {pooled['unique_answers']}. "
        + "The target (95 % +- 3 %) is the analytic data's: s0_std carries the reading noise, not an "
        + "engine's own error from the model."
    )


def render_summary(out_dir: str | Path) -> dict[str, Any]:
    """Rewrite ``summary.md`` (and the calibration entries of ``info.json``) from the
    committed ``sweeps.csv``, ``sweeps_summary.csv``, ``duration_summary.csv`` and
    ``info.json`` of ``out_dir``, without running anything; returns the new info."""
    out = Path(out_dir)
    df = pd.read_csv(out / "sweeps.csv")
    summ = pd.read_csv(out / "sweeps_summary.csv")
    dsum = pd.read_csv(out / "duration_summary.csv")
    info = json.loads((out / "info.json").read_text())
    info["calibration"] = calibration(df[df["sigma_deg"] > 0])
    info["calibration_by_backend"] = calibration_by_backend(df)
    atomic_write_text(out / "info.json", json.dumps(info, indent=1) + "\n")
    _write_md(out / "summary.md", summ, dsum, info)
    return info


def _md_table(df: pd.DataFrame, cols: Sequence[str]) -> list[str]:
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        cells = []
        for c in cols:
            v = r[c]
            if isinstance(v, float) and c in COUNT_COLUMNS:
                cells.append(f"{int(v)}" if math.isfinite(v) else "")
            elif isinstance(v, float):
                cells.append("" if not math.isfinite(v) else (f"{v:.3f}" if abs(v) < 10 else f"{v:.0f}"))
            else:
                cells.append(str(v))
        out.append("| " + " | ".join(cells) + " |")
    return out


# ---------------------------------------------------------------------------------------
# The study
# ---------------------------------------------------------------------------------------


def _load(name: str) -> Scenario:
    from pushpose.studies.experiment import resolve_scenario

    return resolve_scenario(f"scenarios/{name}.toml")


def sweep_rows(
    sc: Scenario,
    backends: Sequence[str],
    sigmas: Sequence[float],
    reps: int,
    cache: Path,
    samples: int | None = None,
    progress: bool = True,
) -> list[dict[str, Any]]:
    """Every (backend, sample, sigma, repetition) of ``sc``'s start.s0 sweep."""
    from pushpose.analytic.table import table_for

    base = replace(sc, sweep=None)
    values = [v for v, _ in sc.samples()] if sc.sweep is not None else [sc.start.s0]
    if samples is not None and samples < len(values):
        values = [values[i] for i in np.round(np.linspace(0, len(values) - 1, samples)).astype(int)]
    model = build_model(base)
    table = table_for(model)
    times = output_times(base)
    ideal = IdealObserver(model, times)
    reference = analytic_trace(model, values, times)
    rows = []
    for backend in backends:
        if backend == "analytic":
            traces = reference
        else:
            traces = [engine_trace(base.replace_value("start.s0", v), backend, cache) for v in values]
        for s0, tr, ref in zip(values, traces, reference, strict=True):
            mismatch = _mismatch(tr, ref)
            for sigma in sigmas:
                for rep in range(reps if sigma > 0 else 1):
                    row = evaluate(base, model, table, ideal, s0, tr, sigma, rep, backend)
                    row["model_rms_deg"] = mismatch
                    rows.append(row)
        if progress:
            print(f"  {sc.name} {backend}: {len(values)} pushes", file=sys.stderr)
    return rows


def run_trace_study(
    out_dir: str | Path = "reports/trace",
    *,
    scenarios: Sequence[str] = ("figure5-triangle", "hexagon"),
    backends: Sequence[str] | None = None,
    sigmas: Sequence[float] = (0.0, 0.5, 1.0, 2.0),
    reps: int = 3,
    durations: Sequence[float] = (0.25, 0.5, 0.75, 1.0, 1.5, 2.0),
    duration_reps: int = 4,
    samples: int | None = None,
    cache: str | Path | None = None,
    progress: bool = True,
    command: str = "python -m pushpose.studies.trace_study --out reports/trace",
    merge: bool = False,
) -> dict[str, Any]:
    """Run the sweeps and the push-duration study; write ``out_dir``/sweeps.csv,
    sweeps_summary.csv, duration.csv, duration.png, summary.md, info.json; return the
    summary tables. ``backends``: ``analytic`` or ``ENGINE[@RECIPE]`` (:func:`backend_spec`);
    None for :func:`default_backends` (the unavailable engines printed as skipped and listed
    in info.json). ``command`` is recorded in summary.md and info.json with the code's commit.

    ``merge``: keep the rows of ``out_dir``/sweeps.csv whose (scenario, backend) this run
    does not produce (:func:`merge_sweeps`), so that a run on new engines adds their rows
    beside the earlier ones and every summary covers all of them; the earlier runs'
    commands and commits stay in info.json's ``sources``. The existing duration part
    (analytic data) is kept too unless ``analytic`` is among ``backends``. The earlier run
    must have had the same ``reps``, ``samples``, sigmas and scenarios (ScenarioError, key
    ``--merge``, otherwise), so that its rows are comparable."""

    commit = _commit()  # before any results file is written
    skipped: dict[str, str] = {}
    if backends is None:
        backends, skipped = default_backends(progress)
    check_backends(backends)
    out = Path(out_dir)
    prev = _previous_run(out, reps, samples, sigmas, scenarios) if merge else None
    output_folder(out)
    cache_p = Path(cache) if cache else out / "pushes"
    t0 = time.perf_counter()
    rows = []
    for name in scenarios:
        rows += sweep_rows(_load(name), backends, sigmas, reps, cache_p, samples, progress)
    df = pd.DataFrame(rows)
    this_run = {"command": command, "commit": commit, "backends": list(backends)}
    sources = [this_run]
    if prev is not None:
        ran = set(zip(df["scenario"], df["backend"], strict=True))
        old = prev["sweeps"]
        kept = {b for sc, b in zip(old["scenario"], old["backend"], strict=True) if (sc, b) not in ran}
        merged = merge_sweeps(prev["sweeps"], df)
        for src in prev["sources"]:
            left = [b for b in src["backends"] if b in kept]
            if left:
                sources.insert(len(sources) - 1, {**src, "backends": left})
        df = merged
    summ = summarize(df, ["scenario", "backend", "sigma_deg"])
    calib = calibration(df[df["sigma_deg"] > 0])

    # how long to push: the Figure 5 triangle at sigma = 1 deg, analytic data
    if prev is not None and "analytic" not in backends and prev["duration"] is not None:
        ddf, duration_source = prev["duration"], prev["duration_source"]
        if list(durations) != prev["info"].get("durations") or duration_reps != prev["info"].get(
            "duration_reps"
        ):
            raise ScenarioError(
                "the kept duration part has other durations or reps than this run", key="--merge"
            )
    else:
        drows = []
        tri = _load("figure5-triangle")
        for T in durations:
            sc_T = replace(with_duration(tri, T), sweep=tri.sweep)
            drows += sweep_rows(sc_T, ["analytic"], [1.0], duration_reps, cache_p, samples, progress)
        ddf, duration_source = pd.DataFrame(drows), {"command": command, "commit": commit}
    dsum = summarize(ddf, ["duration"])
    elapsed = time.perf_counter() - t0
    this_run["elapsed_s"] = elapsed

    info = {
        "command": command,
        "commit": commit,
        "backends": list(dict.fromkeys(df["backend"])),
        "skipped": skipped,
        "sources": sources,
        "duration_source": duration_source,
        "samples": samples,
        "durations": list(durations),
        "elapsed_s": elapsed,
        "calibration": calib,
        "calibration_by_backend": calibration_by_backend(df),
        "reps": reps,
        "duration_reps": duration_reps,
        "sigmas": [float(x) for x in sigmas],
        "scenarios": list(scenarios),
        "sigma_floor_deg": SIGMA_FLOOR_DEG,
        "lr_level": LR_LEVEL,
        "gof_level": GOF_LEVEL,
    }
    atomic_write_text(out / "sweeps.csv", df.to_csv(index=False, float_format="%.9g"))
    atomic_write_text(out / "sweeps_summary.csv", summ.to_csv(index=False, float_format="%.6g"))
    atomic_write_text(out / "duration.csv", ddf.to_csv(index=False, float_format="%.9g"))
    atomic_write_text(out / "duration_summary.csv", dsum.to_csv(index=False, float_format="%.6g"))
    _plot_duration(out / "duration.png", dsum)
    atomic_write_text(out / "info.json", json.dumps(info, indent=1) + "\n")
    _write_md(out / "summary.md", summ, dsum, info)
    return {"summary": summ, "duration": dsum, "info": info}


def _previous_run(
    out: Path, reps: int, samples: int | None, sigmas: Sequence[float], scenarios: Sequence[str]
) -> dict[str, Any] | None:
    """What ``merge`` keeps from ``out``: its sweeps.csv rows, duration.csv rows (None if
    absent), info.json and the sources of its rows (an info.json written before sources
    were recorded is one source: its command, commit, backends and wall time). None when
    ``out`` has no sweeps.csv. ScenarioError (key ``--merge``) when that run's reps,
    samples, sigmas or scenarios differ from this one's."""

    sweeps = out / "sweeps.csv"
    if not sweeps.exists():
        return None
    info_p = out / "info.json"
    if not info_p.exists():
        raise ScenarioError(f"{info_p} is missing: cannot tell how its rows were made", key="--merge")
    info = json.loads(info_p.read_text())
    old = pd.read_csv(sweeps)
    mine = {"reps": reps, "samples": samples}
    theirs = {k: info.get(k) for k in mine}
    if theirs != mine:
        raise ScenarioError(f"{info_p} has {theirs}, this run {mine}: rows not comparable", key="--merge")
    old_sigmas = sorted(set(old["sigma_deg"].astype(float)))
    old_scen = set(old["scenario"])
    if old_sigmas != sorted(float(x) for x in sigmas) or not old_scen <= set(scenarios):
        raise ScenarioError(
            f"{sweeps} has sigmas {old_sigmas} and scenarios {sorted(old_scen)}: rows not comparable",
            key="--merge",
        )
    sources = info.get("sources") or [
        {k: info.get(k) for k in ("command", "commit", "backends", "elapsed_s")}
    ]
    dpath = out / "duration.csv"
    return {
        "sweeps": old,
        "info": info,
        "sources": sources,
        "duration": pd.read_csv(dpath) if dpath.exists() else None,
        "duration_source": info.get("duration_source")
        or {"command": info.get("command"), "commit": info.get("commit")},
    }


def _plot_duration(path: Path, dsum: pd.DataFrame) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.5, 3.8), layout="constrained")
    ax = fig.subplots()
    for m, g in dsum.groupby("method", sort=False):
        g = g.sort_values("duration")
        ax.plot(g["duration"], 100 * g["success_all"], marker="o", label=str(m))
    ax.axhline(95, color="0.5", ls=":", lw=1)
    ax.set_xlabel("push duration T (s)")
    ax.set_ylabel("success (% of all traces)")
    ax.set_title("Figure 5 triangle, σ = 1°, analytic data")
    ax.set_ylim(-3, 103)
    ax.grid(alpha=0.3)
    ax.legend()
    atomic_write(path, lambda p: fig.savefig(p, format="png", dpi=110, bbox_inches="tight"))


def _write_md(path: Path, summ: pd.DataFrame, dsum: pd.DataFrame, info: dict) -> None:
    cols = [
        "method",
        "traces",
        "success",
        "ambiguous",
        "wrong",
        "none",
        "no_data",
        "success_all",
        "wrong_all",
        "ambiguous_true_found",
        "success_where_ideal_success",
    ]
    samples = (
        "every start of each sweep" if info["samples"] is None else f"{info['samples']} starts per sweep"
    )
    sources = info.get("sources") or [info]
    if len(sources) == 1:
        made = [
            f"Written by `{info['command']}` at commit `{info['commit']}` "
            f"(wall time {info['elapsed_s']:.0f} s). See the module docstring for the methods and outcomes."
        ]
    else:
        made = [
            "Written by several runs of the study, merged by (scenario, backend) (`--merge`: each run "
            "replaces the rows of the data it ran and keeps the others); see the module docstring for "
            "the methods and outcomes. The rows of",
            "",
            *[
                f"- {', '.join(src['backends'])}: `{src['command']}` at commit `{src['commit']}` "
                f"(wall time {src['elapsed_s']:.0f} s)"
                for src in sources
            ],
            "",
            f"The duration part: `{info['duration_source']['command']}` at commit "
            f"`{info['duration_source']['commit']}`.",
        ]
    skipped = [f"Skipped (unavailable here): {n}: {why}" for n, why in info.get("skipped", {}).items()]
    lines = [
        "# Pose from the whole tactile trace",
        "",
        *made,
        *skipped,
        f"Data: {', '.join(info['backends'])}; {samples}; "
        f"noise repetitions per sample and sigma > 0: {info['reps']}; sensing assumes noise "
        f"max(sigma, {info['sigma_floor_deg']} deg).",
        "",
        _calibration_line(info),
        "",
        "## Figure 5 sweeps: success over all traces",
        "",
    ]
    piv = summ.pivot_table(
        index=["scenario", "backend", "sigma_deg"], columns="method", values="success_all", sort=False
    ).reset_index()
    lines += _md_table(piv, ["scenario", "backend", "sigma_deg", *METHODS])
    lines += ["", "## Every outcome", ""]
    lines += _md_table(summ, ["scenario", "backend", "sigma_deg", *cols])
    lines += _lr_section(summ, ["scenario", "backend", "sigma_deg"])
    lines += ["", "## How long to push (Figure 5 triangle, sigma = 1 deg, analytic data)", ""]
    lines += _md_table(dsum, ["duration", *cols])
    lines += _lr_section(dsum, ["duration"])
    lines += ["", "![success vs push duration](duration.png)", ""]
    atomic_write_text(path, "\n".join(lines) + "\n")


def _lr_section(summ: pd.DataFrame, keys: list[str]) -> list[str]:
    """The ambiguous answers under both measures (:func:`_lr_summary`), trace and ideal."""
    sub = summ[summ["method"].isin(["trace", "ideal"]) & (summ["ambiguous"] > 0)]
    lines = [
        "",
        "Ambiguous answers, two measures side by side: `ambiguous_true_found` (the target's: a "
        "candidate within 1 mm / 0.5 deg of the truth) and `ambiguous_true_in_lr` (the truth inside a "
        "candidate's 99 % likelihood-ratio interval on the ideal observer's 0.1 mm grid). The strict "
        "misses are split: truth inside a candidate's interval but > 1 mm from its point; truth not "
        "rejected yet outside every candidate's interval (a surviving optimum not reported); truth "
        "rejected by the test. `truth_not_rejected`: over all answered traces (Wilks: about 99 %). "
        "`search_misses`: trace answers whose best log-likelihood is below the truth's by more than 0.5.",
        "",
    ]
    if "ambiguous_true_in_lr" not in sub or not len(sub):
        return lines
    return lines + _md_table(
        sub,
        [
            *keys,
            "method",
            "ambiguous",
            "ambiguous_true_found",
            *LR_COLUMNS,
        ],
    )


#: the joint ideal observer refines every grid optimum within this much (2 delta log L) of
#: the best grid value: a grid point can sit up to half a cell off its optimum, which costs
#: about (h / 2 s0_std)^2, more on a ridge running diagonally in (s0, mu). The largest rise
#: the refinement gave is written in the summary (``reports/trace/mu_summary.md``); where it
#: is near or above this margin, resolution is checked by rerunning the observer on a finer
#: grid (``reports/trace/mu_ideal_convergence.py``)
IDEAL_REFINE_MARGIN = 50.0
#: the joint ideal observer's s0 spacing (m)
IDEAL_JOINT_SPACING_M = 2e-4


class IdealObserverJoint:
    """The oracle with friction unknown: the exact log-likelihood on a dense grid of
    (p, s0) (``p_values`` (J,) of the scenario key ``key``; s0 every ``spacing`` m), the
    same tests (2-D grid optima, likelihood ratio at 99 %, goodness of fit at 99.9 % with
    k - 2 degrees of freedom).

    With ``refine`` (the default) every grid optimum within :data:`IDEAL_REFINE_MARGIN` of
    the best grid value is refined by a continuous maximisation of the exact likelihood
    (:func:`pushpose.analytic.trace_polish.polish_joint`, direct pushes, within its polygon
    edge and the range of p) before the tests, so that a basin narrower than the grid is
    judged at its maximum, not at the nearest grid point."""

    def __init__(
        self,
        sc: Scenario,
        key: str,
        p_values,
        times,
        spacing: float = IDEAL_JOINT_SPACING_M,
        *,
        refine: bool = True,
    ):
        self.sc, self.key, self.refine = sc, key, refine
        self.p = np.asarray(p_values, dtype=float)
        self.times = np.asarray(times, dtype=float)
        models = [build_model(sc.replace_value(key, float(v))) for v in self.p]
        self.model = models[0]
        self.s0, self.piece = scan_grid(self.model, 1.0 / spacing)
        grid = np.concatenate([[0.0], self.times])
        self.U = np.stack([push_many(m, self.s0, grid).u[:, 1:] for m in models])  # (J, n, m)
        b = push_many(self.model, self.s0, np.array([0.0]))
        self.poses = np.column_stack([b.x[:, 0], b.y[:, 0], np.degrees(b.theta[:, 0])])

    def _pose(self, s0: float) -> tuple[float, float, float]:
        x, y, th = build_model(self.sc, s0=s0).pose0
        return (float(x), float(y), math.degrees(th))

    def observe(self, u_deg: np.ndarray, sigma_deg: float) -> dict[str, Any]:
        """Status, candidates (poses), their ``p`` and ``s0``, and ``gain``: the largest
        rise in 2 log L the refinement gave a grid optimum (0 without refinement)."""
        from pushpose.analytic.trace import _piece_bounds

        k = len(u_deg)
        sigma = math.radians(sigma_deg)
        u_rad = np.radians(u_deg)
        ll = np.stack([log_likelihood(Uj[:, :k], u_rad, sigma) for Uj in self.U])
        cand = []
        for j in range(len(self.p)):
            for i in grid_optima(ll[j], self.piece):
                up = ll[j + 1, i] if j + 1 < len(self.p) else -np.inf
                dn = ll[j - 1, i] if j > 0 else -np.inf
                if ll[j, i] >= up and ll[j, i] > dn:
                    cand.append((float(ll[j, i]), float(self.p[j]), float(self.s0[i]), tuple(self.poses[i])))
        if not cand:
            return {"status": "none", "candidates": [], "p": [], "s0": [], "gain": 0.0}
        cand.sort(key=lambda c: -c[0])
        gain = 0.0
        if self.refine:
            const = k * math.log(sigma * math.sqrt(2 * math.pi))
            best_grid = cand[0][0]
            refined = []
            for c in cand:
                if 2 * (best_grid - c[0]) > lr_threshold() + IDEAL_REFINE_MARGIN:
                    refined.append(c)
                    continue
                pid = int(self.piece[np.flatnonzero(self.s0 == c[2])[0]])
                fit = polish_joint(
                    self.sc,
                    self.key,
                    self.times[:k],
                    u_rad,
                    sigma,
                    c[2],
                    c[1],
                    _piece_bounds(self.model, pid),
                    (float(self.p[0]), float(self.p[-1])),
                )
                ll_fit = -0.5 * fit.rss / sigma**2 - const
                if ll_fit > c[0]:
                    gain = max(gain, 2 * (ll_fit - c[0]))
                    refined.append((ll_fit, fit.p, fit.s0, self._pose(fit.s0)))
                else:
                    refined.append(c)
            cand = sorted(refined, key=lambda c: -c[0])
        sym = self.model.shape.symmetry_order()
        merged: list[tuple] = []
        for c in cand:
            if not any(
                pose_distance(c[3], m[3], sym)[0] <= 5e-4 and pose_distance(c[3], m[3], sym)[1] <= 0.5
                for m in merged
            ):
                merged.append(c)
        best = merged[0]
        chi2 = -2 * (best[0] + k * math.log(sigma * math.sqrt(2 * math.pi)))
        keep = [m for m in merged if 2 * (best[0] - m[0]) <= lr_threshold()]
        if chi2 > gof_limit(k, 2):
            status, keep = "none", keep[:1]
        else:
            status = "unique" if len(keep) == 1 else "ambiguous"
        return {
            "status": status,
            "candidates": [m[3] for m in keep],
            "p": [m[1] for m in keep],
            "s0": [m[2] for m in keep],
            "ll_best": best[0],
            "gain": gain,
        }


#: the friction studies: estimate name -> (scenario, scenario key, range, ideal observer's
#: step in the coefficient, starts, output file stem, title)
FRICTION_STUDIES = {
    "mu": ("figure5-triangle", "plane.mu", (0.2, 0.4), 0.01, 30, "mu", "Support friction unknown"),
    "contact.mu": (
        "figure5-triangle-finger-friction",
        "contact.mu",
        (0.1, 0.3),
        0.01,
        40,
        "contact_mu",
        "Finger friction unknown",
    ),
}


#: the ideal observer's columns of a friction study's rows (``--reuse-ideal`` keeps them)
IDEAL_COLUMNS = ("ideal_outcome", "ideal_true_found", "ideal_mu", "ideal_s0", "ideal_ll", "ideal_gain")


def _kept_ideal(path: Path) -> pd.DataFrame:
    """The rows of an earlier friction study's ``path`` whose ideal columns are reused; a
    file from before ``ideal_commit`` was a column gets its summary's commit."""
    if not path.exists():
        raise ScenarioError(
            "no earlier run to reuse the ideal observer of", file=str(path), key="--reuse-ideal"
        )
    df = pd.read_csv(path)
    if "ideal_commit" not in df:
        head = path.with_name(path.stem + "_summary.md").read_text(encoding="utf-8")
        found = re.search(r"at commit `([0-9a-f]+)`", head)
        if not found:
            raise ScenarioError("cannot tell which commit computed it", file=str(path), key="--reuse-ideal")
        df["ideal_commit"] = found.group(1)
    return df


def _kept_row(kept: pd.DataFrame, row: dict[str, Any]) -> dict[str, Any]:
    """The ideal columns of ``row``'s trace in ``kept`` (same backend, sigma, noise draw, s0
    and coefficient, the CSV's 9 digits)."""
    hit = kept[
        (kept["backend"] == row["backend"])
        & (kept["sigma_deg"] == row["sigma_deg"])
        & (kept["rep"] == row["rep"])
        & np.isclose(kept["s0"], row["s0"], rtol=0, atol=1e-8)
        & np.isclose(kept["mu"], row["mu"], rtol=0, atol=1e-8)
    ]
    if len(hit) != 1:
        raise ScenarioError(
            f"{len(hit)} earlier rows match {row['backend']} s0 = {row['s0']:.6f} m, "
            f"sigma {row['sigma_deg']:g}, draw {row['rep']}: not the same run",
            key="--reuse-ideal",
        )
    r = hit.iloc[0]
    return {c: r[c] for c in (*IDEAL_COLUMNS, "ideal_commit")}


def run_mu_study(
    out_dir: str | Path = "reports/trace",
    *,
    name: str = "mu",
    mu_range: tuple[float, float] | None = None,
    sigmas: Sequence[float] = (0.5, 1.0),
    samples: int | None = None,
    reps: int = 2,
    seed: int = 0,
    backends: Sequence[str] = ("analytic",),
    ideal_step: float | None = None,
    ideal_spacing: float = IDEAL_JOINT_SPACING_M,
    cache: str | Path | None = None,
    reuse_ideal: bool = False,
) -> pd.DataFrame:
    """Friction unknown (``name``: ``mu`` the support's, on the Figure 5 triangle, or
    ``contact.mu`` the finger's, on its finger-friction variant; :data:`FRICTION_STUDIES`)
    in ``mu_range``, analytic data, each sample's true value drawn uniformly in the range;
    joint trace sensing (:func:`pushpose.analytic.trace.sense_trace_joint`) against
    :class:`IdealObserverJoint` (s0 every ``ideal_spacing`` m, each grid optimum refined).
    With engine ``backends`` the traces are
    the engines' pushes at the drawn coefficient (cached in ``cache``, default OUT/pushes),
    and the files are STEM_BACKEND[_BACKEND].csv / _summary.md. Writes STEM.csv and
    STEM_summary.md. With ``reuse_ideal`` the trace sensing is run again but the ideal
    observer is not: its columns (and ``ideal_commit``, the commit that computed them) are
    taken from the existing STEM.csv, whose rows must be this run's (ScenarioError, key
    ``--reuse-ideal``, otherwise)."""
    from pushpose.analytic.trace import param_tables, sense_trace_joint

    commit = _commit()  # before any results file is written
    scen, key, rng_default, step, n_default, stem, title = FRICTION_STUDIES[name]
    step = ideal_step or step
    engines = [b for b in backends if b != "analytic"]
    if engines:
        stem = "_".join([stem, *backends])
    cache_p = Path(cache) if cache else Path(out_dir) / "pushes"
    samples = samples or n_default
    out = Path(out_dir)
    output_folder(out)
    t0 = time.perf_counter()
    tri = _load(scen)
    base = replace(tri, sweep=None)
    values = [v for v, _ in tri.samples()]
    values = [values[i] for i in np.round(np.linspace(0, len(values) - 1, samples)).astype(int)]
    times = output_times(base)
    lo, hi = mu_range or rng_default
    kept = None
    if reuse_ideal:  # refused before any table is built
        kept = _kept_ideal(out / f"{stem}.csv")
        plan = {(b, float(sg), r) for b in backends for sg in sigmas for r in range(reps)}
        have = set(zip(kept["backend"], kept["sigma_deg"].astype(float), kept["rep"], strict=True))
        if have != plan or len(kept) != len(plan) * len(values):
            raise ScenarioError(
                f"{stem}.csv holds other backends, sigmas, noise draws or starts than this run",
                file=str(out / f"{stem}.csv"),
                key="--reuse-ideal",
            )
    tables = param_tables(base, key, lo, hi)
    if kept is None:  # its grid of pushes is the study's largest cost
        ideal = IdealObserverJoint(
            base, key, np.round(np.arange(lo, hi + 1e-9, step), 10), times, spacing=ideal_spacing
        )
    rng = np.random.default_rng(seed)
    mus = rng.uniform(lo, hi, len(values))
    rows = []
    for (s0, mu), backend in itertools.product(zip(values, mus, strict=True), backends):
        sc_mu = base.replace_value(key, float(mu))
        m = build_model(sc_mu)
        if backend == "analytic":
            (tr,) = analytic_trace(m, [s0], times)
        else:
            tr = engine_trace(sc_mu.replace_value("start.s0", float(s0)), backend, cache_p)
        x, y, th = build_model(sc_mu, s0=s0).pose0
        truth = (float(x), float(y), math.degrees(th))
        for sigma in sigmas:
            for rep in range(reps):
                row: dict[str, Any] = {
                    "backend": backend,
                    "s0": s0,
                    "mu": float(mu),
                    "sigma_deg": sigma,
                    "rep": rep,
                }
                if tr.status != "ok" or not len(tr.t):
                    row.update(trace_outcome="no_data", ideal_outcome="no_data")
                    rows.append(row)
                    continue
                # the support study's seeds are kept as they were
                parts = ("mu",) if name == "mu" else ("mu", name)
                if backend != "analytic":
                    # an engine's recipes get the engine's draws, as in the sweeps
                    parts = (*parts, noise_source(backend))
                u = noisy(tr.u, sigma, seed, *parts, f"{s0:.9f}", f"{mu:.9f}", rep)
                q0 = time.perf_counter()
                res = sense_trace_joint(
                    base, tr.t, u, sigma=sigma, estimate=[f"{name}={lo}:{hi}"], tables=tables
                )
                row["trace_s"] = time.perf_counter() - q0
                row["trace_outcome"], row["trace_true_found"] = _outcome(
                    res.status, [(c.x, c.y, c.theta) for c in res.candidates], truth, 1
                )
                if res.candidates:
                    c = res.candidates[0]
                    row.update(
                        trace_mu=c.extra[name],
                        trace_mu_std=c.extra[f"{name}_std"],
                        trace_s0=c.s0,
                        trace_s0_std=c.s0_std,
                        trace_ll=c.log_likelihood,
                    )
                ut = push_many(m, np.array([s0]), np.concatenate([[0.0], tr.t])).u[0, 1:]
                sig = math.radians(sigma)
                row["truth_ll"] = -0.5 * float(np.sum((ut - np.radians(u)) ** 2)) / sig**2 - len(
                    u
                ) * math.log(sig * math.sqrt(2 * math.pi))
                if kept is not None:
                    row.update(_kept_row(kept, row))
                    rows.append(row)
                    continue
                obs = ideal.observe(u, sigma)
                row["ideal_outcome"], row["ideal_true_found"] = _outcome(
                    obs["status"], obs["candidates"], truth, 1
                )
                row["ideal_mu"] = obs["p"][0] if obs["p"] else math.nan
                row["ideal_s0"] = obs["s0"][0] if obs["s0"] else math.nan
                row["ideal_ll"] = obs.get("ll_best", math.nan)
                row["ideal_gain"] = obs["gain"]
                row["ideal_commit"] = commit
                rows.append(row)
    df = pd.DataFrame(rows)
    atomic_write_text(out / f"{stem}.csv", df.to_csv(index=False, float_format="%.9g"))
    cmd = " ".join(
        [
            f"python -m pushpose.studies.trace_study --part {name}",
            *(f"--backend {b}" for b in backends if engines),
            f"--samples {samples} --reps {reps} --ideal-step {step:g}",
            *([f"--ideal-spacing {ideal_spacing:g}"] if ideal_spacing != IDEAL_JOINT_SPACING_M else []),
            *(["--reuse-ideal"] if reuse_ideal else []),
            "--out reports/trace",
        ]
    )
    ideal_from = ", ".join(f"`{c}`" for c in dict.fromkeys(df["ideal_commit"].astype(str)))
    lines = [
        f"# {title}: joint (s0, {name}) trace sensing",
        "",
        f"Written by `{cmd}` at commit `{commit}` (wall time {time.perf_counter() - t0:.0f} s). {scen}, "
        f"{len(values)} starts from its sweep, true {name} uniform in [{lo:g}, {hi:g}], {reps} noise draws.",
        f"Data: {', '.join(backends)} pushes (read up to the loss of contact).",
        f"Ideal observer: the exact likelihood on {name} every {step:g} x s0 every "
        f"{1e3 * ideal_spacing:g} mm, every grid optimum within {IDEAL_REFINE_MARGIN:g} "
        "(2 delta log L) of the best refined by a continuous "
        "maximisation of the exact likelihood (direct pushes), same tests. Largest rise in 2 log L the "
        f"refinement gave a grid optimum: {df['ideal_gain'].max():.2f}. Its columns were computed at "
        f"commit {ideal_from}"
        + (" and reused by `--reuse-ideal` (the trace sensing ran again)." if reuse_ideal else "."),
        "",
        "| backend | sigma_deg | method | traces | success | ambiguous | wrong | none | success_all "
        "| wrong_all | ambiguous_true_found | success_where_ideal_success |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (backend, sigma), g in df.groupby(["backend", "sigma_deg"], sort=False):
        ideal_right = g["ideal_outcome"] == "success"
        for m in ("trace", "ideal"):
            o = g[f"{m}_outcome"]
            amb = o == "ambiguous"
            n = len(g)
            tf = float(g.loc[amb, f"{m}_true_found"].mean()) if amb.any() else math.nan
            sw = float((o[ideal_right] == "success").mean()) if ideal_right.any() else math.nan
            lines.append(
                f"| {backend} | {sigma:g} | {m} | {n} | {(o == 'success').sum()} | {amb.sum()} "
                f"| {(o == 'wrong').sum()} "
                f"| {(o == 'none').sum()} | {(o == 'success').mean():.3f} | {(o == 'wrong').mean():.3f} "
                f"| {tf:.3f} | {sw:.3f} |"
            )
    lines += ["", f"{name} from the trace (best candidate of unique-and-right answers):", ""]
    lines += [
        f"| backend | sigma_deg | answers | median abs {name} error | median {name}_std "
        "| abs error <= 2 std |"
    ]
    lines += ["|---|---|---|---|---|---|"]
    for (backend, sigma), g in df.groupby(["backend", "sigma_deg"], sort=False):
        ok = g[g["trace_outcome"] == "success"]
        if len(ok):
            err = (ok["trace_mu"] - ok["mu"]).abs()
            lines.append(
                f"| {backend} | {sigma:g} | {len(ok)} | {err.median():.4f} "
                f"| {ok['trace_mu_std'].median():.4f} "
                f"| {(err <= 2 * ok['trace_mu_std']).mean():.3f} |"
            )
    lines += [
        "",
        f"Calibration of {name}_std over every unique answer (right or not): answers with an infinite std "
        "(a flat likelihood in the coefficient, e.g. a finger that sticks) are counted apart; "
        "z = error / std. "
        "Global search: answers whose log-likelihood is below the true (s0, coefficient)'s by more than 0.5 "
        "(search misses), and below the ideal observer's refined best by more than 0.5 (below ideal).",
        "",
        "| backend | sigma_deg | unique | flat | within 2 std | median abs z | search misses (all traces) "
        "| below ideal (all traces) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for (backend, sigma), g in df.groupby(["backend", "sigma_deg"], sort=False):
        un = g[g["trace_outcome"].isin(["success", "wrong"])]
        fin = un[np.isfinite(un["trace_mu_std"])]
        z = ((fin["trace_mu"] - fin["mu"]) / fin["trace_mu_std"]).abs()
        miss = int(((g["truth_ll"] - g["trace_ll"]) > 0.5).sum())
        below = int(((g["ideal_ll"] - g["trace_ll"]) > 0.5).sum())
        lines.append(
            f"| {backend} | {sigma:g} | {len(un)} | {len(un) - len(fin)} | {(z <= 2).mean():.3f} "
            f"| {z.median():.3f} | {miss} | {below} |"
        )
    atomic_write_text(out / f"{stem}_summary.md", "\n".join(lines) + "\n")
    return df


def _truth_checks(sc: Scenario, rows: list[dict[str, Any]], sigma: float, seed: int = 0) -> None:
    """Add to each analytic-data row of ``sc`` the oracle of the global search: the exact
    log-likelihood of the true start (``truth_ll``; a correct global maximum has
    ``trace_ll >= truth_ll`` up to the refinement's tolerance), and, when the true start
    lies between a frontier pair of the table (:mod:`pushpose.analytic.trace_frontier`),
    that pair's table estimate of chi2 (``frontier_est_chi2``) beside the true start's
    chi2 (``truth_chi2``) and the goodness-of-fit limit (``chi2_limit``)."""
    from pushpose.analytic.table import table_for
    from pushpose.analytic.trace import _table_rss
    from pushpose.analytic.trace_frontier import frontier_pairs

    base = replace(sc, sweep=None)
    model = build_model(base)
    table = table_for(model)
    times = output_times(base)
    sig = math.radians(max(sigma, SIGMA_FLOOR_DEG))
    s0s = sorted({r["s0"] for r in rows})
    traces = dict(zip(s0s, analytic_trace(model, s0s, times), strict=True))
    for r in rows:
        tr = traces[r["s0"]]
        if tr.status != "ok" or not len(tr.t):
            continue
        u = np.radians(
            noisy(tr.u, sigma, seed, base.name, f"{r['s0']:.9f}", "analytic", r["rep"], f"{base.duration:g}")
        )
        grid = np.concatenate([[0.0], tr.t])
        ut = push_many(model, np.array([r["s0"]]), grid).u[0, 1:]
        rss_t = float(np.sum((ut - u) ** 2))
        k = len(u)
        r["truth_chi2"] = rss_t / sig**2
        r["truth_ll"] = -0.5 * rss_t / sig**2 - k * math.log(sig * math.sqrt(2 * math.pi))
        r["chi2_limit"] = gof_limit(k, 1)
        U, rss = _table_rss(table, tr.t, u)
        pairs = frontier_pairs(
            table.s0,
            table.piece,
            U,
            u,
            rss,
            perimeter=table.perimeter,
            wrap=not isinstance(model.shape, PolygonShape),
        )
        for est, s_in, s_out, _ in pairs:
            if min(s_in, s_out) <= r["s0"] <= max(s_in, s_out):
                r["frontier_est_chi2"] = est / sig**2


def run_frontier_study(
    out_dir: str | Path = "reports/trace",
    *,
    durations: Sequence[float] = (1.5, 2.0),
    sigma: float = 1.0,
    reps: int = 4,
    cache: str | Path | None = None,
    progress: bool = True,
) -> pd.DataFrame:
    """The long pushes, where contact is lost before the push ends (the Figure 5 triangle,
    analytic data, sigma = 1 deg, every sweep start, ``reps`` noise draws: the rows of the
    duration study at these durations, same seeds), with the oracle of the global search
    (:func:`_truth_checks`). Writes frontier.csv and frontier.md."""
    commit = _commit()  # before any results file is written
    out = Path(out_dir)
    output_folder(out)
    cache_p = Path(cache) if cache else out / "pushes"
    t0 = time.perf_counter()
    tri = _load("figure5-triangle")
    rows: list[dict[str, Any]] = []
    for T in durations:
        sc_T = replace(with_duration(tri, T), sweep=tri.sweep)
        part = sweep_rows(sc_T, ["analytic"], [sigma], reps, cache_p, None, progress)
        _truth_checks(sc_T, part, sigma)
        rows += part
    df = pd.DataFrame(rows)
    dsum = summarize(df, ["duration"])
    atomic_write_text(out / "frontier.csv", df.to_csv(index=False, float_format="%.9g"))
    lines = [
        "# Long pushes: the loss-of-contact frontier",
        "",
        "Written by `python -m pushpose.studies.trace_study --part frontier --out reports/trace` "
        f"at commit `{commit}` (wall time {time.perf_counter() - t0:.0f} s). "
        "Figure 5 triangle, analytic data, "
        f"sigma = {sigma:g} deg, every start of its sweep x {reps} noise draws "
        "(the duration study's rows and seeds).",
        "",
    ]
    lines += _md_table(
        dsum,
        [
            "duration",
            "method",
            "traces",
            "success",
            "ambiguous",
            "wrong",
            "none",
            "success_all",
            "wrong_all",
            "ambiguous_true_found",
            "success_where_ideal_success",
        ],
    )
    lines += [
        "",
        "Global search oracle: the best candidate's log-likelihood against the true start's "
        "(exact pushes); a miss is trace_ll < truth_ll - 0.5.",
        "",
        "| duration | traces | misses | worst truth_ll - trace_ll |",
        "|---|---|---|---|",
    ]
    for T, g in df.groupby("duration"):
        gap = (g["truth_ll"] - g["trace_ll"]).dropna()
        lines.append(f"| {T:g} | {len(gap)} | {int((gap > 0.5).sum())} | {gap.max():.3g} |")
    f = df.dropna(subset=["frontier_est_chi2"]) if "frontier_est_chi2" in df else df.iloc[:0]
    lines += [
        "",
        "Traces whose true start lies between a frontier pair of the table: the pair's table "
        "estimate of chi2 against the true start's chi2 and the 99.9 % limit.",
        "",
        "| traces | estimate - truth chi2: min | median | max | largest estimate / limit |",
        "|---|---|---|---|---|",
    ]
    if len(f):
        d = f["frontier_est_chi2"] - f["truth_chi2"]
        lines.append(
            f"| {len(f)} | {d.min():.1f} | {d.median():.1f} | {d.max():.1f} "
            f"| {(f['frontier_est_chi2'] / f['chi2_limit']).max():.3f} |"
        )
    atomic_write_text(out / "frontier.md", "\n".join(lines) + "\n")
    return df


def _commit() -> str:
    """The checked-out commit of this code (:func:`pushpose.provenance.checkout_commit`);
    taken when a part starts, since its own results files make the checkout dirty."""
    from pushpose.provenance import checkout_commit

    return checkout_commit()


def _span(v: pd.Series, scale: float = 1.0) -> str:
    """'min to max' of ``v`` x ``scale`` (2 decimals), or '' when empty."""
    return f"{scale * v.min():.2f} to {scale * v.max():.2f}" if len(v) else ""


def mismatch_tail(
    df: pd.DataFrame, backends: Sequence[str], threshold_deg: float = SIGMA_FLOOR_DEG
) -> pd.DataFrame:
    """Per backend of ``backends`` found in ``df`` (sweeps.csv rows), on the Figure 5
    triangle: over its noise-free traces (sigma = 0, one per start) the engine-minus-analytic
    RMS ``model_rms_deg`` (deg): ``starts``, how many are ``above`` ``threshold_deg``, its
    ``median``, ``p90`` and ``largest``; and the ``wrong`` unique trace answers over every
    sigma with how many come from those starts (``wrong_from_above``). One row per backend."""
    rows = []
    for backend in backends:
        m = df[(df["backend"] == backend) & (df["scenario"] == "figure5-triangle")]
        if not len(m):
            continue
        rms = m[m["sigma_deg"] == 0.0].set_index("s0")["model_rms_deg"]
        above = set(rms.index[rms > threshold_deg])
        wrong = m[m["trace_outcome"] == "wrong"]
        rows.append(
            {
                "backend": backend,
                "starts": len(rms),
                "above": len(above),
                "median": float(rms.median()),
                "p90": float(rms.quantile(0.9)),
                "largest": float(rms.max()),
                "wrong": len(wrong),
                "wrong_from_above": int(wrong["s0"].isin(above).sum()),
            }
        )
    return pd.DataFrame(rows)


def mismatch_report(
    out_dir: str | Path = "reports/trace", backends: Sequence[str] = ("mujoco", "mujoco@best")
) -> pd.DataFrame:
    """How far the engine's traces are from the analytic model at the wrong answers, from
    ``out_dir``/sweeps.csv (no new pushes): per ``backends`` entry (an engine, or an
    engine at a recipe, side by side) and wrong unique trace answer on its Figure 5
    triangle data, its s0 error and s0_std, the same sample's answer on the noise-free
    engine trace (at sigma = 0 the error is the model mismatch's bias alone), the
    engine-minus-analytic RMS (``model_rms_deg``) over the assumed noise
    max(sigma, SIGMA_FLOOR_DEG), and that mismatch as chi2 (readings x RMS^2 / sigma^2);
    per backend and sigma also every trace's wrong count and the median mismatch RMS, and
    per backend the noise-free mismatch's tail (:func:`mismatch_tail`).
    Writes mismatch.csv and mismatch.md."""
    commit = _commit()  # before any results file is written
    out = Path(out_dir)
    df = pd.read_csv(out / "sweeps.csv")
    lines = [
        "# Wrong answers on engine data: model mismatch",
        "",
        "Written by `python -m pushpose.studies.trace_study --part mismatch "
        + "".join(f"--backend {b} " for b in backends)
        + f"--out reports/trace` at commit `{commit}` from `reports/trace/sweeps.csv` (no new pushes). "
        "Figure 5 triangle. `bias` is the same sample's "
        "s0 error on the noise-free engine trace (sigma = 0: model mismatch alone); `mismatch` is the "
        "engine-minus-analytic RMS over the trace at the true start, over the assumed noise "
        f"max(sigma, {SIGMA_FLOOR_DEG} deg). `ENGINE@best` is the engine at its best recipe with the same "
        "noise draws as `ENGINE`.",
        "",
        "| backend | sigma_deg | traces | wrong | wrong_all | median mismatch RMS (deg, all traces) "
        "| same edge "
        "| error (mm) | error / s0_std | bias (mm) | bias sign = error sign "
        "| mismatch RMS (deg) | mismatch / sigma | mismatch chi2 | same chi2, right answers (median) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    cols = [
        "backend",
        "sigma_deg",
        "s0",
        "rep",
        "trace_s0_err",
        "trace_s0_std",
        "err_over_std",
        "bias_s0_err",
        "bias_outcome",
        "model_rms_deg",
        "mismatch_over_sigma",
        "mismatch_chi2",
        "ideal_outcome",
    ]
    wrongs = []
    for backend in backends:
        m = df[(df["backend"] == backend) & (df["scenario"] == "figure5-triangle")].copy()
        if not len(m):
            continue
        m["sigma_used"] = m["sigma_deg"].clip(lower=SIGMA_FLOOR_DEG)
        m["mismatch_over_sigma"] = m["model_rms_deg"] / m["sigma_used"]
        m["mismatch_chi2"] = m["readings"] * m["mismatch_over_sigma"] ** 2
        exact = m[m["sigma_deg"] == 0.0].set_index("s0")
        w = m[m["trace_outcome"] == "wrong"].copy()
        w["bias_s0_err"] = exact.loc[w["s0"], "trace_s0_err"].to_numpy()
        w["bias_outcome"] = exact.loc[w["s0"], "trace_outcome"].to_numpy()
        w["err_over_std"] = (w["trace_s0_err"] / w["trace_s0_std"]).abs()
        wrongs.append(w)
        near = w[w["trace_s0_err"].abs() < 0.01]  # the same edge: not another pose
        for sigma, g_all in m.groupby("sigma_deg"):
            g = w[w["sigma_deg"] == sigma]
            ng = near[near["sigma_deg"] == sigma]
            right = g_all[g_all["trace_outcome"] == "success"]
            same_sign = int((np.sign(ng["trace_s0_err"]) == np.sign(ng["bias_s0_err"])).sum())
            lines.append(
                f"| {backend} | {sigma:g} | {len(g_all)} | {len(g)} | {len(g) / len(g_all):.3f} "
                f"| {g_all['model_rms_deg'].median():.3f} | {len(ng)} "
                f"| {_span(ng['trace_s0_err'].abs(), 1e3)} "
                f"| {_span(ng['err_over_std'])} | {_span(ng['bias_s0_err'].abs(), 1e3)} "
                f"| {same_sign} of {len(ng)} | {_span(g['model_rms_deg'])} "
                f"| {_span(g['mismatch_over_sigma'])} | {_span(g['mismatch_chi2'])} "
                f"| {right['mismatch_chi2'].median():.2f} |"
            )
    w = pd.concat(wrongs) if wrongs else pd.DataFrame(columns=cols)
    tail = mismatch_tail(df, backends)
    lines += [
        "",
        f"The engine's error per start (noise-free Figure 5 triangle traces, `model_rms_deg` at sigma = 0) "
        f"and the wrong trace answers (every sigma) from the starts above {SIGMA_FLOOR_DEG} deg RMS, the "
        "noise the sensing assumes at sigma = 0:",
        "",
        f"| backend | starts | above {SIGMA_FLOOR_DEG} deg | median (deg) | 90th percentile (deg) "
        f"| largest (deg) | wrong answers | from those starts |",
        "|---|---|---|---|---|---|---|---|",
        *(
            f"| {r.backend} | {r.starts} | {r.above} | {r.median:.3f} | {r.p90:.3f} | {r.largest:.3f} "
            f"| {r.wrong} | {r.wrong_from_above} |"
            for r in tail.itertuples()
        ),
    ]
    atomic_write_text(out / "mismatch.csv", w[cols].to_csv(index=False, float_format="%.6g"))
    atomic_write_text(out / "mismatch.md", "\n".join(lines) + "\n")
    return w


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m pushpose.studies.trace_study", description=__doc__)
    p.add_argument("--out", default="reports/trace")
    p.add_argument(
        "--reps", type=int, default=None, help="noise draws per sample and sigma > 0 (default 3; frontier 4)"
    )
    p.add_argument("--samples", type=int, default=None, help="s0 samples per scenario (default: all)")
    p.add_argument(
        "--backend",
        action="append",
        dest="backends",
        help="analytic, ENGINE or ENGINE@RECIPE (a scorecard recipe, e.g. mujoco@best); repeatable "
        "(default: analytic and every available engine, mujoco@best beside mujoco)",
    )
    p.add_argument(
        "--ideal-step",
        type=float,
        default=None,
        help="mu, contact.mu: the ideal observer's step in the coefficient",
    )
    p.add_argument(
        "--ideal-spacing",
        type=float,
        default=IDEAL_JOINT_SPACING_M,
        help="mu, contact.mu: the ideal observer's s0 spacing (m)",
    )
    p.add_argument("--cache", default=None, help="engine push cache (default OUT/pushes)")
    p.add_argument(
        "--reuse-ideal",
        action="store_true",
        help="mu, contact.mu: run the trace sensing again but take the ideal observer's columns from "
        "the existing STEM.csv of the same run",
    )
    p.add_argument(
        "--part",
        choices=["sweeps", "mu", "contact.mu", "frontier", "mismatch", "summary"],
        default="sweeps",
        help="sweeps and durations; mu, contact.mu: support, finger friction unknown; frontier: long pushes; "
        "summary: summary.md rewritten from the committed csv files",
    )
    p.add_argument(
        "--merge",
        action="store_true",
        help="sweeps: keep OUT/sweeps.csv's rows of every (scenario, backend) not run now "
        "(and its duration part unless analytic is run); the summaries cover them all",
    )
    args = p.parse_args(argv)
    from pushpose.errors import BackendUnavailable, ScenarioError

    try:
        check_backends(args.backends or ())
    except (ScenarioError, BackendUnavailable) as exc:
        print(f"error: {exc}".splitlines()[0], file=sys.stderr)
        return 2
    if args.part == "summary":
        render_summary(args.out)
        print((Path(args.out) / "summary.md").read_text().split("\n## ")[0])
        return 0
    if args.part == "mismatch":
        mismatch_report(args.out, *([args.backends] if args.backends else []))
        print((Path(args.out) / "mismatch.md").read_text())
        return 0
    if args.part == "frontier":
        run_frontier_study(args.out, reps=args.reps or 4, cache=args.cache)
        print((Path(args.out) / "frontier.md").read_text())
        return 0
    if args.part in FRICTION_STUDIES:
        backends = args.backends or ["analytic"]
        try:
            df = run_mu_study(
                args.out,
                name=args.part,
                reps=args.reps or 2,
                samples=args.samples,
                backends=backends,
                ideal_step=args.ideal_step,
                ideal_spacing=args.ideal_spacing,
                cache=args.cache,
                reuse_ideal=args.reuse_ideal,
            )
        except ScenarioError as exc:
            print(f"error: {exc}".splitlines()[0], file=sys.stderr)
            return 2
        stem = FRICTION_STUDIES[args.part][5]
        if backends != ["analytic"]:
            stem = "_".join([stem, *backends])
        print((Path(args.out) / f"{stem}_summary.md").read_text())
        return 0 if len(df) else 1
    try:
        res = run_trace_study(
            args.out,
            reps=args.reps or 3,
            samples=args.samples,
            backends=args.backends,
            cache=args.cache,
            merge=args.merge,
            command=" ".join(
                ["python -m pushpose.studies.trace_study", *(argv if argv is not None else sys.argv[1:])]
            ),
        )
    except ScenarioError as exc:
        print(f"error: {exc}".splitlines()[0], file=sys.stderr)
        return 2
    print(res["summary"].to_string())
    print(res["duration"].to_string())
    print(res["info"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
