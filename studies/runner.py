"""``pushpose run``: every sample of every scenario on every backend, resumable.

Layout of the output folder ``DIR``:

* ``data/cache/SCENARIO/BACKEND/NNNN.parquet``: one finished push (the contract columns;
  an empty table for a failed push), written atomically as soon as it finishes, with its
  key (:func:`pushpose.fingerprint.fingerprint` of the package source, the engine and its
  version, the effective settings and the sample's scenario) and its meta in the Parquet
  metadata. A rerun reuses every file whose key still matches; ``force`` recomputes. An
  interrupted run therefore loses nothing already computed. The pushes run through
  :mod:`pushpose.jobs` (local processes, or a Dask cluster).
* ``data/trajectories.parquet``: every trajectory, tidy (scenario, sample, backend, then the
  trajectory columns).
* ``samples.csv`` (every backend, analytic included), ``metrics.csv`` (engines against
  analytic, the contract's columns first), ``summary.md``, ``index.html``.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import platform
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import pandas as pd

from pushpose.atomic import atomic_write, atomic_write_text, output_folder
from pushpose.errors import ScenarioError
from pushpose.fingerprint import engine_identity, fingerprint, scenario_identity, source_hash
from pushpose.jobs import Job, ParquetFile, run_jobs
from pushpose.progress import progress as delayed_progress
from pushpose.scenario import Scenario, load_scenario
from pushpose.schema import METRIC_COLUMNS, REFERENCE, TRAJECTORY_COLUMNS

__all__ = ["Push", "RunResult", "plan_jobs", "run_push", "run_scenarios"]

CACHE_FORMAT = 2  # the layout of a cached push (bump when it changes)


@dataclass(frozen=True)
class Push:
    """One push to run: sample ``index`` of ``scenario`` (already substituted) on
    ``backend``, and its job (key, cache file)."""

    scenario_name: str
    index: int
    value: float | None
    backend: str
    scenario: Scenario
    job: Job


def _events_text(events: Iterable[Any]) -> str:
    return "; ".join(f"{e.t:.4f}:{e.kind}" for e in events)


def run_push(backend: str, sample: Scenario, reference: bool) -> tuple[pd.DataFrame | None, dict[str, Any]]:
    """Job: one push of ``sample`` on ``backend`` -> (trajectory table or None, meta).

    ``meta`` holds ``status`` ("ok" or "failed"), ``error``, ``events`` and the backend's
    meta (wall time, penetration, settings); for the analytic ``reference`` also the
    model's ``sensitivity`` of the sample (:func:`pushpose.studies.compare.sensitivity`).
    A backend failure is a failed result, never an exception.
    """
    from pushpose.registry import make_backend
    from pushpose.studies.compare import sensitivity

    table = None
    try:
        traj = make_backend(backend).run(sample)
    except Exception as exc:  # a backend error, or an engine's unexpected one: a failed sample
        meta: dict[str, Any] = {"status": "failed", "error": f"{type(exc).__name__}: {exc}"}
    else:
        meta = {k: v for k, v in traj.meta.items() if k != "settings"}
        meta.update(settings=traj.meta.get("settings", {}), events=_events_text(traj.events))
        meta.update(status="ok", error="")
        table = traj.to_dataframe()
    if reference:
        s = sensitivity(sample)
        meta["sensitivity"] = {"value": s.value, "sensitive": s.sensitive, "events_change": s.events_change}
    # what the cache gives back on a rerun, so computed and reused runs tabulate alike
    return table, json.loads(json.dumps(meta, default=str))


@dataclass
class RunResult:
    """What a run produced: tables and where they went."""

    out_dir: Path
    samples: pd.DataFrame
    metrics: pd.DataFrame
    computed: int
    reused: int
    skipped: list[tuple[str, str, str]]


def plan_jobs(
    scenarios: Sequence[Scenario], backends: Sequence[str], out: Path
) -> tuple[list[Push], list[tuple[str, str, str]]]:
    """Every (scenario, sample, backend) push, with its cache file and key; and the
    (scenario, backend, reason) pairs skipped because the backend does not model them."""
    from pushpose.registry import get_backend

    pushes = []
    skipped: list[tuple[str, str, str]] = []
    names = set()
    for sc in scenarios:
        if sc.name in names:
            raise ScenarioError(f"two scenarios are named '{sc.name}'", file=sc.source, key="name")
        names.add(sc.name)
        for backend in backends:
            cls = get_backend(backend)
            instance = cls()
            reason = instance.unsupported(sc)
            if reason and backend != REFERENCE:
                skipped.append((sc.name, backend, reason[1] if isinstance(reason, tuple) else reason))
                continue
            engine = engine_identity(backend)
            samples = delayed_progress(
                sc.samples(), total=sc.n_samples, desc=f"planning {sc.name} on {backend}"
            )
            for i, (value, sample) in enumerate(samples):
                settings = instance.settings_for(sample)  # validates [backends.NAME] early
                reference = backend == REFERENCE
                key = fingerprint(
                    "run-push",
                    format=CACHE_FORMAT,
                    engine=engine,
                    settings=settings,
                    scenario=scenario_identity(sample),
                    reference=reference,
                )
                path = out / "data" / "cache" / sc.name / backend / f"{i:04d}.parquet"
                job = Job(
                    key,
                    run_push,
                    (backend, sample, reference),
                    path,
                    cost=0.0 if reference else 1.0,  # slow engines first
                    label=f"{sc.name}[{i}] on {backend}",
                )
                pushes.append(Push(sc.name, i, value, backend, sample, job))
    return pushes, skipped


def _provenance(
    scenarios: Sequence[Scenario], backends: Sequence[str], command: str, started: str
) -> dict[str, Any]:
    from importlib import metadata

    from pushpose.registry import get_backend
    from pushpose.studies.compare import SENSITIVITY_THRESHOLD_DEG_PER_MM

    pkgs = {}
    for name in ("pushpose", "numpy", "scipy", "numba", "pandas", "pymunk", "mujoco", "matplotlib"):
        try:
            pkgs[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pkgs[name] = "not installed"
    files = {}
    for sc in scenarios:
        if sc.source:
            data = Path(sc.source).read_bytes()
            files[sc.name] = {"path": sc.source, "sha256": hashlib.sha256(data).hexdigest()}
    settings = {b: get_backend(b).setting_defaults() for b in backends}
    recipes = {b: get_backend(b)().recipe() for b in backends}
    for sc in scenarios:
        for b, over in sc.backends.items():
            if b in settings:
                settings[f"{b} ({sc.name})"] = {**settings[b], **over}
                recipes[f"{b} ({sc.name})"] = get_backend(b)().recipe_for(sc)
    return {
        "command": command,
        "source_sha256": source_hash(),
        "started": started,
        "finished": datetime.now(UTC).isoformat(timespec="seconds"),
        "packages": pkgs,
        "backend_settings": settings,
        "recipes": recipes,
        "scenario_files": files,
        "machine": {
            "platform": platform.platform(),
            "python": sys.version.split()[0],
            "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(),
        },
        "sensitivity_threshold_deg_per_mm": SENSITIVITY_THRESHOLD_DEG_PER_MM,
    }


def run_scenarios(
    paths: Sequence[str | Path],
    backends: Sequence[str] | None,
    out: str | Path,
    *,
    force: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    report: bool = True,
    command: str = "",
) -> RunResult:
    """Run scenario files on backends into ``out``; see the module docstring for the layout.

    The pushes run through :func:`pushpose.jobs.run_jobs`: ``workers`` local processes
    (default one per core) or the Dask cluster at ``scheduler``."""
    from pushpose.registry import list_backends

    started = datetime.now(UTC).isoformat(timespec="seconds")
    scenarios = [load_scenario(p) for p in paths]
    if backends:
        chosen = list(dict.fromkeys(backends))
    else:
        chosen = [b.name for b in list_backends() if b.available and b.origin == "built-in"]
    if REFERENCE not in chosen:
        chosen.insert(0, REFERENCE)
    out = Path(out)
    pushes, skipped = plan_jobs(scenarios, chosen, out)  # refuses bad input before ``out`` exists
    output_folder(out, "data/cache")
    for name, backend, reason in skipped:
        if progress:
            print(f"skipping {backend} on {name}: {reason}", file=sys.stderr)
    stats = run_jobs(
        [p.job for p in pushes],
        ParquetFile(),
        workers=workers,
        scheduler=scheduler,
        force=force,
        progress=progress,
        desc="pushes",
        unit="push",
    )
    results = {(p.scenario_name, p.index, p.backend): _result(stats.results[p.job.key]) for p in pushes}
    samples, metrics, tidy = _tabulate(scenarios, pushes, results)
    _write_tables(out, samples, metrics, tidy)
    if report:
        from pushpose.reports import build_report

        prov = _provenance(scenarios, chosen, command, started)
        prov["skipped"] = {f"{n} on {b}": r for n, b, r in skipped}
        build_report(out, samples, metrics, tidy, {sc.name: sc for sc in scenarios}, prov)
    return RunResult(out, samples, metrics, computed=stats.computed, reused=stats.reused, skipped=skipped)


def _recipe(backend: str, sample: Scenario, memo: dict[tuple[str, str], str]) -> str:
    """The backend's :meth:`~pushpose.simulator.PushSimulator.recipe` under the sample's
    ``[backends.NAME]`` settings (computed here, so a failed push or an older cache has it)."""
    from pushpose.registry import make_backend

    key = (backend, repr(sorted(sample.backends.get(backend, {}).items())))
    if key not in memo:
        memo[key] = make_backend(backend).recipe_for(sample)
    return memo[key]


def _result(value: tuple[pd.DataFrame | None, dict[str, Any]]) -> tuple[str, pd.DataFrame | None, dict]:
    table, meta = value
    return meta["status"], table, meta


def _tabulate(scenarios, jobs, results):
    from pushpose.studies.compare import TOLERANCE_METRIC, agreement, final_contact, tolerance_for

    recipes: dict[tuple[str, str], str] = {}

    by_name = {sc.name: sc for sc in scenarios}
    sample_rows = []
    tidy_parts = []
    for job in jobs:
        status, df, meta = results[(job.scenario_name, job.index, job.backend)]
        sc = by_name[job.scenario_name]
        row = {
            "scenario": job.scenario_name,
            "sample": job.index,
            "parameter": sc.sweep.parameter if sc.sweep else "",
            "value": job.value if job.value is not None else math.nan,
            "backend": job.backend,
            "recipe": _recipe(job.backend, job.scenario, recipes),
            "status": status,
            "error": meta.get("error", "") if status != "ok" else "",
            "u_end_deg": math.nan,
            "theta_end_deg": math.nan,
            "wall_time_s": meta.get("wall_time_s", math.nan),
            "penetration_max_m": meta.get("penetration_max_m", math.nan),
            "tracking_error_max_m": meta.get("tracking_error_max_m", math.nan),
            "events": meta.get("events", ""),
        }
        if df is not None:
            row["u_end_deg"] = final_contact(df)
            row["theta_end_deg"] = float(df["theta"].iloc[-1])
            tidy_parts.append(df.assign(scenario=job.scenario_name, sample=job.index, backend=job.backend))
        sample_rows.append(row)
    samples = pd.DataFrame(sample_rows)

    metric_rows = []
    for job in jobs:
        if job.backend == REFERENCE:
            continue
        sc = job.scenario
        status, df, meta = results[(job.scenario_name, job.index, job.backend)]
        rstatus, rdf, rmeta = results[(job.scenario_name, job.index, REFERENCE)]
        tol = tolerance_for(sc, job.backend)
        s = rmeta["sensitivity"]  # the analytic model's, computed with its push
        row = {
            "scenario": job.scenario_name,
            "sample": job.index,
            "backend": job.backend,
            "parameter": sc.sweep.parameter if sc.sweep else "",
            "value": job.value if job.value is not None else math.nan,
            "recipe": _recipe(job.backend, job.scenario, recipes),
            "status": status,
            "error": meta.get("error", "") if status != "ok" else "",
            "sensitive": bool(s["sensitive"]),
            "sensitivity_deg_per_mm": float(s["value"]),
            "events_change": bool(s["events_change"]),
            "tolerance_u_max_deg": tol["u_max_deg"],
            "tolerance_theta_end_deg": tol["theta_end_deg"],
            "tolerance_position_end_m": tol["position_end_m"],
            "tolerance_contact_mismatch": tol["contact_mismatch"],
            "include_sensitive": bool(sc.tolerance.get("include_sensitive", False)),
            "penetration_max_m": meta.get("penetration_max_m", math.nan),
            "tracking_error_max_m": meta.get("tracking_error_max_m", math.nan),
            "wall_time_s": meta.get("wall_time_s", math.nan),
            "events": meta.get("events", ""),
            "analytic_events": rmeta.get("events", ""),
            "u_end_deg": final_contact(df) if df is not None else math.nan,
            "analytic_u_end_deg": final_contact(rdf) if rdf is not None else math.nan,
        }
        if rstatus != "ok":
            row.update(status="failed", error=f"analytic reference failed: {rmeta.get('error', '')}")
        if df is not None and rdf is not None:
            row.update(agreement(rdf, df))
        else:
            row.update(
                u_max_deg=math.nan,
                u_rms_deg=math.nan,
                theta_end_deg=math.nan,
                position_end_m=math.nan,
                contact_mismatch_fraction=math.nan,
            )
        row["within_tolerance"] = bool(
            row["status"] == "ok" and all(row[col] <= tol[key] for key, col in TOLERANCE_METRIC.items())
        )
        metric_rows.append(row)
    metrics = pd.DataFrame(metric_rows, columns=list(METRIC_COLUMNS))
    cols = list(TRAJECTORY_COLUMNS)
    tidy = pd.concat(tidy_parts, ignore_index=True)[cols] if tidy_parts else pd.DataFrame(columns=cols)
    return samples, metrics, tidy


def _write_tables(out: Path, samples: pd.DataFrame, metrics: pd.DataFrame, tidy: pd.DataFrame) -> None:
    atomic_write_text(out / "samples.csv", samples.to_csv(index=False))
    atomic_write_text(out / "metrics.csv", metrics.to_csv(index=False))
    atomic_write(out / "data" / "trajectories.parquet", lambda p: tidy.to_parquet(p, index=False))
