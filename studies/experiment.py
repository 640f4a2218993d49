"""Pose from pushing, closed loop: sensing from engine trajectories.

The harness's stand-in for the paper's robot experiments (its section 4 and Figure 5): a
push is run on a backend (the analytic model itself or an engine; by default analytic and
every engine available here, :func:`default_backends`), the contact on the
finger is read from its trajectory at t0 = 0 (u0, the known start), t1 = T/2 and t2 = T,
Gaussian sensor noise N(0, sigma) is added to u1 and u2, and the *analytic* model senses the
initial pose from (t1, u1), (t2, u2) through the precompiled table
(:func:`pushpose.analytic.table.sense_with_table`). The sensed scenario is the pushed one
(start.u0 is the known u0; start.s0 is what is sensed).

Outcomes of one (scenario, sample, backend, sigma):

* ``success``: a unique candidate, the same pose as the true initial pose
  (:func:`pushpose.analytic.sensing.same_pose`: centroids within 0.5 mm, orientations
  within 0.5 deg up to the shape's symmetry);
* ``ambiguous``: two or more candidates (``true_found`` says whether the true pose is one);
* ``wrong``: a unique candidate that is not the true pose;
* ``not_found``: no candidate, or the sensed contacts are impossible for the model;
* ``no_data``: the push lost contact before T (a ``none`` contact row), left u undefined
  at t1 or t2, or the backend failed; nothing to sense from.

The noise tolerance of the sensing is ``max(0.05 deg, 3 sigma)``. The headline
``success_ratio`` is over all samples, so a backend that loses the object on the hard samples
scores lower (``no_data`` is counted beside it); ``success_ratio_with_data`` is over the
samples with data; ``loose_success_ratio`` counts a unique candidate within 2 mm and 2 deg
of the truth (the near misses that ``wrong`` mostly holds), over all samples too.

Layout of ``out_dir``:

* ``pushes/SCENARIO/BACKEND/s0-S0-KEY.json``: one finished push (its readings at the three
  times, contact modes, when contact was lost, wall time), written atomically as soon as it
  finishes; ``KEY`` is :func:`pushpose.fingerprint.fingerprint` of the package source, the
  engine and its version, its effective settings and the sample's scenario, so a rerun
  reuses every push already computed. The pushes run through :mod:`pushpose.jobs` (local
  processes, or a Dask cluster);
* ``experiment.csv`` (one row per scenario, sample, backend, sigma),
  ``experiment_summary.csv`` and ``.md``, ``experiment.png``;
* ``feasible_poses.md`` and ``.png`` from :func:`feasible_poses`.
"""

from __future__ import annotations

import json
import math
import sys
import time
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pushpose.atomic import atomic_write, atomic_write_text, output_folder
from pushpose.errors import BackendError, BackendUnavailable, ScenarioError
from pushpose.fingerprint import engine_identity, fingerprint, scenario_identity
from pushpose.jobs import Job, JsonFile, run_jobs
from pushpose.scenario import Scenario, load_scenario
from pushpose.scenarios import bundled_path

__all__ = [
    "CORE_BACKENDS",
    "DEFAULT_SCENARIOS",
    "DEFAULT_SIGMAS_DEG",
    "OUTCOMES",
    "PushJob",
    "default_backends",
    "feasible_poses",
    "noise_tolerance_deg",
    "resolve_scenario",
    "run_experiment",
    "summarize",
    "sweep_values",
]

DEFAULT_SCENARIOS = ("scenarios/figure5-triangle.toml", "scenarios/hexagon.toml")
#: the backends listed first when none is chosen; every other available engine of the
#: registry follows them (:func:`default_backends`)
CORE_BACKENDS = ("analytic", "pymunk", "mujoco")
DEFAULT_SIGMAS_DEG = (0.0, 0.5, 1.0, 2.0)
#: s0 values built for a scenario without a [sweep] ...
DEFAULT_SWEEP_SAMPLES = 60
#: ... keep at least this far (m) from every polygon vertex
VERTEX_CLEARANCE_M = 0.002
#: the smallest noise tolerance of the sensing (deg); it is max(this, 3 sigma)
MIN_TOLERANCE_DEG = 0.05
NOISE_TOLERANCE_SIGMAS = 3.0
OUTCOMES = ("success", "ambiguous", "wrong", "not_found", "no_data")
PUSH_FORMAT = 2  # 2: records keep the whole trace (trace_t, trace_u) for trace sensing


# ---------------------------------------------------------------------------------------
# Inputs
# ---------------------------------------------------------------------------------------


def resolve_scenario(path: str | Path) -> Scenario:
    """Load a scenario file; a ``scenarios/NAME.toml`` that is not found from the current
    folder is looked up among the bundled scenarios."""
    p = Path(path)
    if not p.exists() and p.suffix == ".toml":
        bundled = bundled_path(p.name)
        if bundled.is_file():
            p = bundled
    return load_scenario(p)


def default_backends(report: bool = True) -> tuple[list[str], dict[str, str]]:
    """The backends of a study run without ``--backend``: ``analytic`` and every engine
    of the registry that is available here, decided as ``pushpose backends`` decides it
    (:func:`pushpose.registry.list_backends`: the module imports and ``version()``
    answers), in the order of :data:`CORE_BACKENDS` and then by name. Returns (the
    available ones, {unavailable name: the registry's reason, with its install hint}); with
    ``report`` each unavailable one is printed to stderr as ``skipped-unavailable``.
    Importing a backend's module is what decides it, so every engine is imported here."""
    from pushpose.registry import list_backends

    infos = {info.name: info for info in list_backends()}
    order = [*CORE_BACKENDS, *sorted(n for n in infos if n not in CORE_BACKENDS)]
    chosen, skipped = [], {}
    for name in order:
        info = infos.get(name)
        if info is None:
            continue
        if info.available:
            chosen.append(name)
        else:
            skipped[name] = info.error.splitlines()[0] if info.error else "unavailable"
            if report:
                print(f"skipped-unavailable: {name}: {skipped[name]}", file=sys.stderr)
    return chosen, skipped


def noise_tolerance_deg(sigma_deg: float) -> float:
    """The sensing tolerance for sensor noise sigma: max(0.05 deg, 3 sigma)."""
    return max(MIN_TOLERANCE_DEG, NOISE_TOLERANCE_SIGMAS * float(sigma_deg))


def sweep_values(sc: Scenario, n: int = DEFAULT_SWEEP_SAMPLES) -> list[float]:
    """The s0 values of the experiment on ``sc``: its start.s0 sweep if it has one, else
    ``n`` values around the boundary (on a polygon, spread over the edges in proportion to
    their length, each at least VERTEX_CLEARANCE_M from a vertex)."""
    if sc.sweep is not None:
        if sc.sweep.parameter != "start.s0":
            raise ScenarioError(
                f"the experiment sweeps start.s0, not {sc.sweep.parameter}",
                file=sc.source,
                key="sweep.parameter",
            )
        return [float(v) for v in sc.sweep.values]
    from pushpose.geometry import PolygonShape, make_object

    shape = make_object(sc.object, file=sc.source)
    if not isinstance(shape, PolygonShape):
        return [float(v) for v in shape.perimeter * (np.arange(n) + 0.5) / n]
    lengths = np.diff(shape.S)
    usable = lengths - 2 * VERTEX_CLEARANCE_M
    if np.any(usable <= 0):
        raise ScenarioError(
            f"an edge is shorter than {2 * VERTEX_CLEARANCE_M:g} m: no s0 keeps clear of its vertices",
            file=sc.source,
            key="object.vertices",
        )
    # largest-remainder split of n over the edges by length, at least one per edge
    share = n * lengths / lengths.sum()
    counts = np.maximum(1, np.floor(share).astype(int))
    while counts.sum() < n:
        counts[int(np.argmax(share - counts))] += 1
    while counts.sum() > n and counts.max() > 1:
        counts[int(np.argmax(counts - share))] -= 1
    out: list[float] = []
    for k, m in enumerate(counts):
        a = shape.S[k] + VERTEX_CLEARANCE_M
        b = shape.S[k + 1] - VERTEX_CLEARANCE_M
        out += [float(v) for v in (np.linspace(a, b, m) if m > 1 else [(a + b) / 2])]
    return out


def _select(
    values: list[float], samples: int | Sequence[float] | None, sc: Scenario
) -> list[tuple[int, float]]:
    """(sample index, s0): all values, ``samples`` evenly spread ones, or given s0 values."""
    if samples is None:
        return list(enumerate(values))
    if isinstance(samples, bool):
        raise ScenarioError(f"samples must be a whole number >= 1, got {samples!r}", key="--samples")
    if isinstance(samples, int | np.integer):
        if samples < 1:
            raise ScenarioError(f"samples must be a whole number >= 1, got {samples}", key="--samples")
        if samples >= len(values):
            return list(enumerate(values))
        idx = np.unique(np.round(np.linspace(0, len(values) - 1, int(samples))).astype(int))
        return [(int(i), values[int(i)]) for i in idx]
    chosen = []
    for i, v in enumerate(samples):
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ScenarioError(
                f"s0 sample {i} ({v!r}) is not a finite number", file=sc.source, key="--samples"
            )
        # an explicit s0 keeps the index of an equal sweep value, so their pushes are shared
        match = [j for j, w in enumerate(values) if abs(w - v) <= 1e-12]
        chosen.append((match[0] if match else 100000 + i, float(v)))
    return chosen


# ---------------------------------------------------------------------------------------
# Pushes: run in worker processes, persisted one file each
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PushJob:
    """One push: sample ``index`` (start s0 ``s0``) of ``scenario`` on ``backend``, and its
    job (fingerprinted key, result file)."""

    scenario_name: str
    index: int
    s0: float
    backend: str
    scenario: Scenario
    job: Job

    @property
    def key(self) -> str:
        return self.job.key

    @property
    def path(self) -> Path:
        return self.job.path


def _u_at(traj, t: float) -> tuple[float, str]:
    """u (file units) and contact mode at time t: the output row at t, or linear between the
    two rows around it when both are in contact (NaN otherwise)."""
    tt = np.asarray(traj.t)
    i = int(np.searchsorted(tt, t))
    span = max(float(tt[-1]), 1e-12)
    for j in (i - 1, i):
        if 0 <= j < len(tt) and abs(tt[j] - t) <= 1e-9 * span:
            return float(traj.u[j]), str(traj.contact[j])
    if i <= 0 or i >= len(tt):
        return math.nan, "none"
    a, b = i - 1, i
    if traj.contact[a] == "none" or traj.contact[b] == "none":
        return math.nan, "none"
    w = (t - tt[a]) / (tt[b] - tt[a])
    return float((1 - w) * traj.u[a] + w * traj.u[b]), str(traj.contact[b])


def readings(traj, duration: float) -> dict[str, Any]:
    """What the experiment keeps of a trajectory: u (deg) and contact mode at 0, T/2 and T,
    and the first time contact was lost (NaN if never)."""
    out: dict[str, Any] = {}
    for name, t in (("0", 0.0), ("1", duration / 2), ("2", duration)):
        u, mode = _u_at(traj, t)
        out[f"t{name}"] = t
        out[f"u{name}"] = u
        out[f"contact{name}"] = mode
    lost = np.flatnonzero(np.asarray(traj.contact) == "none")
    out["lost_contact_t"] = float(traj.t[lost[0]]) if lost.size else math.nan
    out.update(trace_readings(traj))
    return out


def trace_readings(traj) -> dict[str, list[float]]:
    """The whole trace for trace sensing: ``trace_t`` (s) and ``trace_u`` (deg), every output
    row after t = 0 up to (not including) the first loss of contact."""
    t = np.asarray(traj.t, dtype=float)
    u = np.asarray(traj.u, dtype=float)
    bad = (np.asarray(traj.contact) == "none") | ~np.isfinite(u)
    end = int(np.flatnonzero(bad)[0]) if bad.any() else len(t)
    sel = slice(0, end)
    keep = t[sel] > 0
    return {"trace_t": [float(v) for v in t[sel][keep]], "trace_u": [float(v) for v in u[sel][keep]]}


def run_push(backend: str, sample: Scenario) -> dict[str, Any]:
    """Job: one push of ``sample`` on ``backend`` -> its readings (:func:`readings`), its
    ``push_status`` ("ok", "lost_contact" or "failed"), ``error`` and wall time (s)."""
    from pushpose.registry import make_backend

    record: dict[str, Any] = {
        "format": PUSH_FORMAT,
        "scenario": sample.name,
        "s0": sample.start.s0,
        "backend": backend,
    }
    t0 = time.perf_counter()
    try:
        traj = make_backend(backend).run(sample)
    except (BackendError, ScenarioError, BackendUnavailable) as exc:
        kind = getattr(exc, "kind", "")
        record.update(
            push_status="lost_contact" if kind == "lost_contact" else "failed",
            error=f"{type(exc).__name__}: {exc}",
            lost_contact_t=getattr(exc, "t", None) if kind == "lost_contact" else None,
        )
    except Exception as exc:  # an engine's unexpected exception is a failed push, not a crash
        record.update(push_status="failed", error=f"{type(exc).__name__}: {exc}")
    else:
        r = readings(traj, sample.duration)
        lost = math.isfinite(r["lost_contact_t"])
        record.update(r, push_status="lost_contact" if lost else "ok", error="")
        record["lost_contact_t"] = r["lost_contact_t"] if lost else None
    record["wall_time_s"] = time.perf_counter() - t0
    # what the stored file gives back, so computed and reused records are alike
    return json.loads(json.dumps(record, default=_json_default, allow_nan=True))


def _json_default(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def _plan(
    scenarios: Sequence[tuple[Scenario, list[tuple[int, float]]]], backends: Sequence[str], out: Path
) -> list[PushJob]:
    from pushpose.geometry import validate_geometry
    from pushpose.registry import get_backend

    jobs = []
    for sc, chosen in scenarios:
        base = replace(sc, sweep=None)
        for backend in backends:
            instance = get_backend(backend)()
            engine = engine_identity(backend)
            for index, s0 in chosen:
                sample = base.replace_value("start.s0", s0)
                validate_geometry(sample, key_hint=None)
                key = fingerprint(
                    "experiment-push",
                    format=PUSH_FORMAT,
                    engine=engine,
                    settings=instance.settings_for(sample),
                    scenario=scenario_identity(sample),
                )
                path = out / "pushes" / sc.name / backend / f"s0-{s0:.6f}-{key[:16]}.json"
                # slow engines first, so the pool stays busy to the end
                cost = {"mujoco": 3.0, "pymunk": 2.0, "analytic": 0.0}.get(backend, 1.0)
                job = Job(key, run_push, (backend, sample), path, cost=cost, label=f"{sc.name} s0={s0:g}")
                jobs.append(PushJob(sc.name, index, s0, backend, sample, job))
    return jobs


def run_pushes(
    jobs: Sequence[PushJob],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
) -> tuple[dict[tuple[str, int, str], dict[str, Any]], int]:
    """Every job's record, from out_dir if already there, else computed by
    :func:`pushpose.jobs.run_jobs` (``workers`` local processes, default 2, or the Dask
    cluster at ``scheduler``); returns (records, number computed)."""
    stats = run_jobs(
        [j.job for j in jobs],
        JsonFile(),
        workers=2 if workers is None and not scheduler else workers,
        scheduler=scheduler,
        progress=progress,
        desc="pushes",
        unit="push",
    )
    records = {(j.scenario_name, j.index, j.backend): stats.results[j.key] for j in jobs}
    return records, stats.computed


# ---------------------------------------------------------------------------------------
# Sensing
# ---------------------------------------------------------------------------------------


def _noise(seed: int, scenario: str, index: int, backend: str, sigma: float) -> np.ndarray:
    """The noise on (u1, u2), deg: N(0, sigma), seeded by (seed, scenario, sample, backend,
    sigma) so every cell of the experiment is reproducible on its own."""
    if sigma == 0.0:
        return np.zeros(2)
    ss = np.random.SeedSequence(
        [
            int(seed),
            zlib.crc32(scenario.encode()),
            int(index),
            zlib.crc32(backend.encode()),
            round(sigma * 1e6),
        ]
    )
    return np.random.default_rng(ss).normal(0.0, sigma, 2)


def _truth(sample: Scenario):
    from pushpose.analytic.model import build_model
    from pushpose.analytic.sensing import Candidate

    model = build_model(sample)
    x, y, th = model.pose0
    return model, Candidate(sample.start.s0, float(x), float(y), math.degrees(th), ())


def _sense_one(job: PushJob, rec: dict[str, Any], sigma: float, seed: int, table) -> dict[str, Any]:
    from pushpose.analytic.sensing import pose_distance, same_pose
    from pushpose.analytic.table import sense_with_table

    tol = noise_tolerance_deg(sigma)
    row: dict[str, Any] = {
        "scenario": job.scenario_name,
        "sample": job.index,
        "s0": job.s0,
        "backend": job.backend,
        "sigma_deg": sigma,
        "tolerance_deg": tol,
        "push_status": rec.get("push_status", "failed"),
        "lost_contact_t": rec.get("lost_contact_t"),
        "u0": rec.get("u0", math.nan),
        "u1": rec.get("u1", math.nan),
        "u2": rec.get("u2", math.nan),
        "contact1": rec.get("contact1", ""),
        "contact2": rec.get("contact2", ""),
        "u1_sensed": math.nan,
        "u2_sensed": math.nan,
        "outcome": "no_data",
        "n_candidates": 0,
        "true_found": False,
        "best_s0": math.nan,
        "best_position_error_m": math.nan,
        "best_theta_error_deg": math.nan,
        "reason": rec.get("error", "") or "",
        "push_wall_time_s": rec.get("wall_time_s", math.nan),
    }
    row["lost_contact_t"] = math.nan if row["lost_contact_t"] is None else float(row["lost_contact_t"])
    if row["push_status"] != "ok":
        if not row["reason"]:
            row["reason"] = f"contact lost at t = {row['lost_contact_t']:.3g} s"
        return row
    u1, u2 = float(row["u1"]), float(row["u2"])
    if not (math.isfinite(u1) and math.isfinite(u2)):
        row["reason"] = "u undefined at t1 or t2"
        return row
    eps = _noise(seed, job.scenario_name, job.index, job.backend, sigma)
    u1s, u2s = u1 + float(eps[0]), u2 + float(eps[1])
    row.update(u1_sensed=u1s, u2_sensed=u2s)
    model, truth = _truth(job.scenario)
    contacts = [(float(rec["t1"]), u1s), (float(rec["t2"]), u2s)]
    try:
        res = sense_with_table(job.scenario, contacts, tolerance=tol, table=table)
    except ScenarioError as exc:  # the sensed contacts are impossible for the model
        row.update(outcome="not_found", reason=exc.reason)
        return row
    cands = res.candidates
    row["n_candidates"] = len(cands)
    row["true_found"] = any(same_pose(c, truth, model) for c in cands)
    if cands:
        best = cands[0]
        d, a = pose_distance(best, truth, model.shape.symmetry_order())
        row.update(best_s0=best.s0, best_position_error_m=d, best_theta_error_deg=a)
    if not cands:
        row["outcome"] = "not_found"
    elif len(cands) > 1:
        row["outcome"] = "ambiguous"
    else:
        row["outcome"] = "success" if row["true_found"] else "wrong"
    row["reason"] = ""
    return row


#: the loose criterion of the summary: a unique candidate within 2 mm and 2 deg of the truth
LOOSE_POSITION_M = 0.002
LOOSE_THETA_DEG = 2.0


def _loose(g: pd.DataFrame) -> pd.Series:
    return (
        g["outcome"].isin(["success", "wrong"])
        & (g["best_position_error_m"] <= LOOSE_POSITION_M)
        & (g["best_theta_error_deg"] <= LOOSE_THETA_DEG)
    )


def summarize(df: pd.DataFrame) -> pd.DataFrame:
    """Counts of every outcome and the success ratios per scenario x backend x sigma."""
    rows = []
    for (scen, backend, sigma), g in df.groupby(["scenario", "backend", "sigma_deg"], sort=False):
        counts = {o: int((g["outcome"] == o).sum()) for o in OUTCOMES}
        n = len(g)
        with_data = n - counts["no_data"]
        rows.append(
            {
                "scenario": scen,
                "backend": backend,
                "sigma_deg": float(sigma),
                "tolerance_deg": noise_tolerance_deg(sigma),
                "samples": n,
                "with_data": with_data,
                **counts,
                "success_ratio": counts["success"] / n if n else math.nan,
                "success_ratio_with_data": counts["success"] / with_data if with_data else math.nan,
                "loose_success_ratio": float(_loose(g).sum()) / n if n else math.nan,
                "true_found_ratio": float(g.loc[g["outcome"] != "no_data", "true_found"].mean())
                if with_data
                else math.nan,
            }
        )
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------------------
# Trace sensing (issue 14): the whole trace, beside the three-contact method
# ---------------------------------------------------------------------------------------

#: the smallest reading noise trace sensing assumes (deg): a likelihood needs a noise
#: level, and at sigma = 0 the engines' own difference from the model is the noise
#: (reports/trace/sweeps.csv, column model_rms_deg: at most 0.098 deg for MuJoCo on the Figure 5 triangle)
TRACE_SIGMA_FLOOR_DEG = 0.1
TRACE_OUTCOMES = ("success", "ambiguous", "wrong", "not_found", "no_data")


def _trace_noise(seed: int, scenario: str, index: int, backend: str, sigma: float, n: int) -> np.ndarray:
    """N(0, sigma) noise on the n readings of a trace, deg, seeded like :func:`_noise` with
    a tag of its own."""
    if sigma == 0.0:
        return np.zeros(n)
    ss = np.random.SeedSequence(
        [
            int(seed),
            zlib.crc32(scenario.encode()),
            int(index),
            zlib.crc32(backend.encode()),
            round(sigma * 1e6),
            zlib.crc32(b"trace"),
        ]
    )
    return np.random.default_rng(ss).normal(0.0, sigma, n)


def sense_trace_one(job: PushJob, rec: dict[str, Any], sigma: float, seed: int, table) -> dict[str, Any]:
    """Trace sensing of one push at noise sigma: ``trace_*`` columns of the experiment row
    (outcomes as the three-contact method's; the true pose within the tolerances of
    :func:`pushpose.analytic.sensing.same_pose`)."""
    from pushpose.analytic.sensing import POSE_TOLERANCE_DEG, POSE_TOLERANCE_M, pose_distance
    from pushpose.analytic.trace import sense_trace

    out: dict[str, Any] = {
        "trace_outcome": "no_data",
        "trace_readings": 0,
        "trace_n_candidates": 0,
        "trace_true_found": False,
        "trace_best_s0": math.nan,
        "trace_s0_std": math.nan,
        "trace_position_error_m": math.nan,
    }
    t = np.asarray(rec.get("trace_t") or [], dtype=float)
    u = np.asarray(rec.get("trace_u") or [], dtype=float)
    if rec.get("push_status") not in ("ok", "lost_contact") or t.size == 0:
        return out
    u = u + _trace_noise(seed, job.scenario_name, job.index, job.backend, sigma, u.size)
    model, truth = _truth(job.scenario)
    try:
        res = sense_trace(job.scenario, t, u, sigma=max(sigma, TRACE_SIGMA_FLOOR_DEG), table=table)
    except ScenarioError:
        out["trace_outcome"] = "not_found"
        return out
    cands = res.candidates
    out["trace_readings"] = int(t.size)
    out["trace_n_candidates"] = len(cands)
    sym = model.shape.symmetry_order()

    def is_truth(c) -> bool:
        d, a = pose_distance((c.x, c.y, c.theta), truth, sym)
        return d <= POSE_TOLERANCE_M and a <= POSE_TOLERANCE_DEG

    out["trace_true_found"] = res.status != "none" and any(is_truth(c) for c in cands)
    if cands:
        d, _ = pose_distance((cands[0].x, cands[0].y, cands[0].theta), truth, sym)
        out.update(trace_best_s0=cands[0].s0, trace_s0_std=cands[0].s0_std, trace_position_error_m=d)
    if res.status == "none":
        out["trace_outcome"] = "not_found"
    elif res.status == "ambiguous":
        out["trace_outcome"] = "ambiguous"
    else:
        out["trace_outcome"] = "success" if out["trace_true_found"] else "wrong"
    return out


def summarize_trace(df: pd.DataFrame) -> pd.DataFrame:
    """Per scenario x backend x sigma: the three-contact and the trace method's outcome
    counts and success over ALL samples."""
    rows = []
    for (scen, backend, sigma), g in df.groupby(["scenario", "backend", "sigma_deg"], sort=False):
        n = len(g)
        r: dict[str, Any] = {"scenario": scen, "backend": backend, "sigma_deg": float(sigma), "samples": n}
        for name, col in (("three_contact", "outcome"), ("trace", "trace_outcome")):
            for o in TRACE_OUTCOMES:
                r[f"{name}_{o}"] = int((g[col] == o).sum())
            r[f"{name}_success_all"] = r[f"{name}_success"] / n if n else math.nan
        rows.append(r)
    return pd.DataFrame(rows)


def write_trace_summary(out: Path, df: pd.DataFrame) -> None:
    """``experiment_trace_summary.csv`` and ``.md``: :func:`summarize_trace` of ``df``."""
    summ = summarize_trace(df)
    atomic_write_text(out / "experiment_trace_summary.csv", summ.to_csv(index=False, float_format="%.6g"))
    lines = [
        "# Trace sensing beside the three-contact method",
        "",
        "Trace: every output reading up to the first loss of contact, each with N(0, sigma) noise,",
        f"sensed by maximum likelihood (pushpose.analytic.trace) assuming noise max(sigma, "
        f"{TRACE_SIGMA_FLOOR_DEG:g} deg). Three-contact: the paper's method (experiment_summary.md).",
        "Success ratios are over ALL samples.",
        "",
    ]
    cols = [
        "scenario",
        "backend",
        "sigma_deg",
        "samples",
        "three_contact_success_all",
        "trace_success_all",
        "trace_success",
        "trace_ambiguous",
        "trace_wrong",
        "trace_not_found",
        "trace_no_data",
    ]
    lines += _md_table(
        summ, cols, {"sigma_deg": "g", "three_contact_success_all": ".3f", "trace_success_all": ".3f"}
    )
    atomic_write_text(out / "experiment_trace_summary.md", "\n".join(lines) + "\n")


# ---------------------------------------------------------------------------------------
# Outputs
# ---------------------------------------------------------------------------------------


def _save_figure(fig, path: Path) -> None:
    atomic_write(path, lambda p: fig.savefig(p, format="png", dpi=110, bbox_inches="tight"))


def _md_table(df: pd.DataFrame, columns: Sequence[str], fmt: dict[str, str]) -> list[str]:
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for _, r in df.iterrows():
        cells = []
        for c in columns:
            v = r[c]
            cells.append(
                format(v, fmt[c]) if c in fmt and isinstance(v, int | float) and math.isfinite(v) else str(v)
            )
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _write_summary_md(path: Path, summary: pd.DataFrame, info: dict[str, Any]) -> None:
    lines = [
        "# Pose from pushing: sensing from engine trajectories",
        "",
        "Each push is run on a backend; u is read at t0 = 0 (the known u0), t1 = T/2 and t2 = T,",
        "Gaussian noise N(0, sigma) is added to u1 and u2, and the analytic model senses the",
        "initial pose (table method). Noise tolerance of the sensing: max(0.05 deg, 3 sigma).",
        "Success: a unique candidate that is the true initial pose (centroid within 0.5 mm,",
        "orientation within 0.5 deg). `wrong`: a unique candidate, not the true pose. `no_data`:",
        "the push lost contact before T or failed. `success_ratio` is over all samples (a push",
        "without data is not a success), `success_ratio_with_data` over the samples with data.",
        "`loose_success_ratio`: a unique candidate within 2 mm and 2 deg of the true pose (most",
        "`wrong` answers are such near misses), over all samples.",
        "",
        f"Pushes: {info['pushes']} ({info['computed']} computed, {info['reused']} reused); "
        f"wall time {info['elapsed_s']:.1f} s.",
        "",
        f"Backends: {', '.join(info['backends'])}.",
        *[f"Skipped (unavailable here): {name}: {why}" for name, why in info["skipped"].items()],
        "",
        *[f"- {name}: {how}" for name, how in info["sampling"].items()],
        "",
    ]
    cols = [
        "scenario",
        "backend",
        "sigma_deg",
        "tolerance_deg",
        "samples",
        "success",
        "ambiguous",
        "wrong",
        "not_found",
        "no_data",
        "success_ratio",
        "success_ratio_with_data",
        "loose_success_ratio",
    ]
    fmt = {
        "sigma_deg": "g",
        "tolerance_deg": "g",
        "success_ratio": ".3f",
        "success_ratio_with_data": ".3f",
        "loose_success_ratio": ".3f",
    }
    lines += _md_table(summary, cols, fmt)
    atomic_write_text(path, "\n".join(lines) + "\n")


def _plot_summary(path: Path, summary: pd.DataFrame) -> None:
    from matplotlib.figure import Figure

    names = list(dict.fromkeys(summary["scenario"]))
    fig = Figure(figsize=(4.6 * len(names), 3.8), layout="constrained")
    axes = fig.subplots(1, len(names), squeeze=False)[0]
    for ax, name in zip(axes, names, strict=True):
        part = summary[summary["scenario"] == name]
        for backend, g in part.groupby("backend", sort=False):
            g = g.sort_values("sigma_deg")
            ax.plot(g["sigma_deg"], 100 * g["success_ratio"], marker="o", label=str(backend))
        ax.set_title(name)
        ax.set_xlabel("sensor noise σ (deg)")
        ax.set_ylabel("success (% of all samples)")
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
        ax.legend()
    _save_figure(fig, path)


# ---------------------------------------------------------------------------------------
# Task A: the experiment
# ---------------------------------------------------------------------------------------


def _check_sigmas(sigmas_deg: Sequence[float]) -> list[float]:
    out = []
    for s in sigmas_deg:
        if (
            isinstance(s, bool)
            or not isinstance(s, int | float | np.floating)
            or not math.isfinite(s)
            or s < 0
        ):
            raise ScenarioError(f"sigma must be a finite number >= 0 deg, got {s!r}", key="--sigma")
        out.append(float(s))
    if not out:
        raise ScenarioError("give at least one sigma", key="--sigma")
    return list(dict.fromkeys(out))


def _check_backends(backends: Sequence[str]) -> list[str]:
    from pushpose.registry import get_backend

    chosen = list(dict.fromkeys(backends))
    if not chosen:
        raise ScenarioError("give at least one backend", key="--backend")
    for b in chosen:
        get_backend(b)  # ScenarioError for an unknown name, BackendUnavailable if not installed
    return chosen


def _load_all(scenarios: Sequence[str | Path | Scenario]) -> list[Scenario]:
    from pushpose.geometry import make_finger

    loaded = [s if isinstance(s, Scenario) else resolve_scenario(s) for s in scenarios]
    if not loaded:
        raise ScenarioError("give at least one scenario", key="scenarios")
    names = set()
    for sc in loaded:
        if sc.name in names:
            raise ScenarioError(f"two scenarios are named '{sc.name}'", file=sc.source, key="name")
        names.add(sc.name)
        if make_finger(sc.finger).kind == "line":
            raise ScenarioError(
                "the experiment adds noise in degrees: use a disc or ellipse finger",
                file=sc.source,
                key="finger.shape",
            )
    return loaded


def run_experiment(
    out_dir: str | Path,
    scenarios: Sequence[str | Path | Scenario] = DEFAULT_SCENARIOS,
    backends: Sequence[str] | None = None,
    sigmas_deg: Sequence[float] = DEFAULT_SIGMAS_DEG,
    samples: int | Sequence[float] | None = None,
    seed: int = 0,
    progress: bool = True,
    workers: int | None = None,
    scheduler: str | None = None,
) -> pd.DataFrame:
    """Run the closed-loop sensing experiment into ``out_dir``; return the per-sample table
    (one row per scenario, sample, backend, sigma; see the module docstring).

    ``backends``: None for :func:`default_backends` (analytic and every available engine;
    the unavailable ones are printed as skipped and listed in the summary). ``samples``:
    None for every s0 of each scenario (its sweep, or 60 values around the boundary), an int
    N for N of them evenly spread, or a list of s0 values (m) for every scenario. ``attrs``
    of the result: ``pushes``, ``pushes_computed``, ``pushes_reused``, ``elapsed_s``,
    ``backends`` (those run), ``skipped`` ({name: why} of the unavailable defaults).
    """
    from tqdm import tqdm

    from pushpose.analytic.model import build_model
    from pushpose.analytic.table import table_for

    t_start = time.perf_counter()
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ScenarioError(f"seed must be a whole number >= 0, got {seed!r}", key="--seed")
    sigmas = _check_sigmas(sigmas_deg)
    skipped: dict[str, str] = {}
    if backends is None:
        backends, skipped = default_backends()
    chosen_backends = _check_backends(backends)
    loaded = _load_all(scenarios)
    out = Path(out_dir)
    output_folder(out)
    plan = [(sc, _select(sweep_values(sc), samples, sc)) for sc in loaded]
    jobs = _plan(plan, chosen_backends, out)
    records, computed = run_pushes(jobs, workers=workers, scheduler=scheduler, progress=progress)

    tables = {sc.name: table_for(build_model(replace(sc, sweep=None))) for sc in loaded}
    rows = []
    bar = tqdm(
        total=len(jobs) * len(sigmas), desc="sensing", unit="query", disable=not progress, file=sys.stderr
    )
    for job in jobs:
        rec = records[(job.scenario_name, job.index, job.backend)]
        for sigma in sigmas:
            rows.append(_sense_one(job, rec, sigma, int(seed), tables[job.scenario_name]))
            rows[-1].update(sense_trace_one(job, rec, sigma, int(seed), tables[job.scenario_name]))
            bar.update()
    bar.close()
    df = pd.DataFrame(rows)
    summary = summarize(df)
    elapsed = time.perf_counter() - t_start
    sampling = {}
    for sc, chosen in plan:
        how = (
            f"its [sweep] of start.s0 ({len(sc.sweep.values)} values)"
            if sc.sweep is not None
            else f"{DEFAULT_SWEEP_SAMPLES} s0 values built around the boundary, "
            f"(on a polygon >= {VERTEX_CLEARANCE_M * 1e3:g} mm from every vertex)"
        )
        sampling[sc.name] = f"{len(chosen)} samples: " + (how if samples is None else f"chosen from {how}")
    info = {
        "pushes": len(jobs),
        "computed": computed,
        "reused": len(jobs) - computed,
        "elapsed_s": elapsed,
        "sampling": sampling,
        "backends": chosen_backends,
        "skipped": skipped,
    }
    atomic_write_text(out / "experiment.csv", df.to_csv(index=False, float_format="%.10g"))
    atomic_write_text(out / "experiment_summary.csv", summary.to_csv(index=False, float_format="%.6g"))
    _write_summary_md(out / "experiment_summary.md", summary, info)
    _plot_summary(out / "experiment.png", summary)
    write_trace_summary(out, df)
    df.attrs.update(
        pushes=len(jobs),
        pushes_computed=computed,
        pushes_reused=len(jobs) - computed,
        elapsed_s=elapsed,
        backends=chosen_backends,
        skipped=skipped,
    )
    return df


# ---------------------------------------------------------------------------------------
# Task B: the feasible poses of one sensed contact (Figure 5, s0 = 11 cm)
# ---------------------------------------------------------------------------------------


def feasible_poses(
    out_dir: str | Path,
    scenario: str | Path | Scenario = "scenarios/figure5-triangle.toml",
    s0: float = 0.11,
    backends: Sequence[str] | None = None,
    tolerance_deg: float = MIN_TOLERANCE_DEG,
    workers: int | None = None,
    progress: bool = False,
    scheduler: str | None = None,
) -> pd.DataFrame:
    """Every initial pose consistent with the FINAL contact alone (one contact at T) of the
    push from ``s0``, sensed by the analytic model (direct method) from each backend's
    push; one row per (backend, candidate) with ``true`` marking the true initial pose.
    Writes ``feasible_poses.md`` and ``feasible_poses.png`` (the finger at the origin and
    every candidate's outline at its initial pose, labelled with its s0). ``backends``:
    None for :func:`default_backends`."""
    from pushpose.analytic.sensing import same_pose, sense

    (sc,) = _load_all([scenario])
    if isinstance(s0, bool) or not isinstance(s0, int | float) or not math.isfinite(s0):
        raise ScenarioError(f"s0 must be a finite number, got {s0!r}", file=sc.source, key="s0")
    if not math.isfinite(tolerance_deg) or tolerance_deg <= 0:
        raise ScenarioError(f"tolerance must be > 0 deg, got {tolerance_deg!r}", key="--tolerance")
    chosen_backends = _check_backends(default_backends()[0] if backends is None else backends)
    out = Path(out_dir)
    output_folder(out)
    values = sweep_values(sc)
    jobs = _plan([(sc, _select(values, [float(s0)], sc))], chosen_backends, out)
    records, _ = run_pushes(jobs, workers=workers, scheduler=scheduler, progress=progress)
    model, truth = _truth(jobs[0].scenario)
    rows = []
    notes = []
    for job in jobs:
        rec = records[(job.scenario_name, job.index, job.backend)]
        u2 = rec.get("u2", math.nan)
        if rec.get("push_status") != "ok" or not math.isfinite(u2):
            notes.append(f"{job.backend}: no final contact ({rec.get('error') or 'contact lost'})")
            continue
        res = sense(job.scenario, [(float(rec["t2"]), float(u2))], tolerance=tolerance_deg)
        for rank, c in enumerate(sorted(res.candidates, key=lambda c: c.s0)):
            rows.append(
                {
                    "backend": job.backend,
                    "u_T_deg": float(u2),
                    "candidate": rank,
                    "s0": c.s0,
                    "x": c.x,
                    "y": c.y,
                    "theta": c.theta,
                    "residual": c.residual,
                    "true": bool(same_pose(c, truth, model)),
                }
            )
    df = pd.DataFrame(
        rows, columns=["backend", "u_T_deg", "candidate", "s0", "x", "y", "theta", "residual", "true"]
    )
    _write_feasible_md(out / "feasible_poses.md", sc, s0, truth, df, tolerance_deg, notes)
    _plot_feasible(out / "feasible_poses.png", sc, s0, df)
    return df


def _write_feasible_md(path, sc, s0, truth, df, tolerance_deg, notes) -> None:
    lines = [
        f"# Feasible poses from one sensed contact: {sc.name}, s0 = {s0:g} m",
        "",
        f"The push from s0 = {s0:g} m (u0 = {sc.start.u0:g} deg) is run on each backend; only its final",
        f"contact u(T), T = {sc.duration:g} s, is sensed, by the analytic model (direct method,",
        f"tolerance {tolerance_deg:g} deg). Every candidate initial pose is listed; `true` marks the",
        f"true one (x = {truth.x:.5f} m, y = {truth.y:.5f} m, theta = {truth.theta:.3f} deg).",
        "The paper (Figure 5) found four feasible poses for its s0 = 11 cm.",
        "",
    ]
    for backend, g in df.groupby("backend", sort=False):
        lines.append(f"## {backend}: u(T) = {g['u_T_deg'].iloc[0]:.4f} deg, {len(g)} feasible poses")
        lines.append("")
        lines += _md_table(
            g,
            ["s0", "x", "y", "theta", "residual", "true"],
            {"s0": ".5f", "x": ".5f", "y": ".5f", "theta": ".3f", "residual": ".2e"},
        )
        lines.append("")
    lines += [f"- {n}" for n in notes]
    atomic_write_text(path, "\n".join(lines).rstrip() + "\n")


def _plot_feasible(path, sc, s0, df) -> None:
    from matplotlib.figure import Figure

    from pushpose.geometry import make_finger, make_object

    shape = make_object(sc.object, file=sc.source)
    finger = make_finger(sc.finger)
    body = shape.outline(200)
    fpts = finger.point(np.linspace(0, 2 * math.pi, 200)) if finger.kind != "line" else None
    groups = list(df.groupby("backend", sort=False)) or [("(no data)", df)]
    fig = Figure(figsize=(5.0 * len(groups), 6.0), layout="constrained")
    axes = fig.subplots(1, len(groups), squeeze=False)[0]
    colours = [
        "tab:blue",
        "tab:orange",
        "tab:green",
        "tab:purple",
        "tab:brown",
        "tab:pink",
        "tab:olive",
        "tab:cyan",
    ]
    for ax, (backend, g) in zip(axes, groups, strict=True):
        if fpts is not None:
            ax.fill(fpts[..., 0], fpts[..., 1], color="0.3", zorder=3)
        k = 0
        for _, c in g.iterrows():
            th = math.radians(c["theta"])
            R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
            pts = body @ R.T + np.array([c["x"], c["y"]])
            if c["true"]:
                kw = {"color": "crimson", "lw": 2.6, "zorder": 4}
            else:
                kw = {"color": colours[k % len(colours)], "lw": 1.2, "ls": "--"}
                k += 1
            label = f"s0 = {c['s0'] * 100:.2f} cm" + (" (true)" if c["true"] else "")
            ax.plot(pts[:, 0], pts[:, 1], label=label, **kw)
            ax.plot([c["x"]], [c["y"]], marker="x" if c["true"] else ".", color=kw["color"], zorder=5)
        ax.legend(
            fontsize=8,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.14),
            ncol=2 if len(g) <= 6 else 3,
            title="candidate initial poses",
        )
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        u = g["u_T_deg"].iloc[0] if len(g) else math.nan
        ax.set_title(
            f"{backend}: {len(g)} feasible poses\nfrom u(T) = {u:.3f} deg (true s0 = {s0 * 100:g} cm)"
        )
    fig.suptitle(f"{sc.name}: initial poses consistent with the final contact only")
    _save_figure(fig, path)
