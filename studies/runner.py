"""``pushpose run``: every sample of every scenario on every backend, resumable.

Layout of the output folder ``DIR``:

* ``data/cache/SCENARIO/BACKEND/NNNN.parquet``: one finished push (the contract columns),
  written atomically by the worker as soon as it finishes, with a key (hash of the sample's
  scenario, the backend and its settings) in the Parquet metadata. A failed push leaves
  ``NNNN.failed.json``. A rerun reuses every file whose key still matches; ``force``
  recomputes. An interrupted run therefore loses nothing already computed.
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
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import pandas as pd

from pushpose.atomic import atomic_write, atomic_write_text, output_folder
from pushpose.errors import BackendError, ScenarioError
from pushpose.progress import progress as delayed_progress
from pushpose.scenario import Scenario, load_scenario

__all__ = ["Job", "RunResult", "run_scenarios"]

REFERENCE = "analytic"
METRIC_COLUMNS = [
    "scenario",
    "sample",
    "backend",
    "u_max_deg",
    "theta_end_deg",
    "position_end_m",
    "sensitive",
    "within_tolerance",
    "status",
    "error",
    "parameter",
    "value",
    "u_rms_deg",
    "u_end_deg",
    "analytic_u_end_deg",
    "sensitivity_deg_per_mm",
    "events_change",
    "tolerance_u_max_deg",
    "tolerance_theta_end_deg",
    "tolerance_position_end_m",
    "include_sensitive",
    "penetration_max_m",
    "tracking_error_max_m",
    "wall_time_s",
    "events",
    "analytic_events",
]


@dataclass(frozen=True)
class Job:
    """One push to run: sample ``index`` of ``scenario`` (already substituted) on ``backend``."""

    scenario_name: str
    index: int
    value: float | None
    backend: str
    scenario: Scenario
    key: str
    path: Path


def _scenario_key(sample: Scenario, backend: str, settings: dict[str, Any]) -> str:
    payload = repr((asdict(sample) | {"source": None}, backend, sorted(settings.items())))
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


def _events_text(events: Iterable[Any]) -> str:
    return "; ".join(f"{e.t:.4f}:{e.kind}" for e in events)


def _run_job(job: Job) -> dict[str, Any]:
    """Worker: run one push and persist it (or its failure) atomically. Returns its record."""
    from pushpose.registry import make_backend

    record: dict[str, Any] = {"scenario": job.scenario_name, "sample": job.index, "backend": job.backend}
    try:
        traj = make_backend(job.backend).run(job.scenario)
    except Exception as exc:  # a backend error, or an engine's unexpected one: a failed sample, not a crash
        record.update(status="failed", error=f"{type(exc).__name__}: {exc}", key=job.key)
        atomic_write_text(job.path.with_suffix(".failed.json"), json.dumps(record))
        job.path.unlink(missing_ok=True)
        return record
    meta = {k: v for k, v in traj.meta.items() if k != "settings"}
    meta["settings"] = traj.meta.get("settings", {})
    meta["events"] = _events_text(traj.events)
    meta["key"] = job.key
    table = traj.to_dataframe()
    import pyarrow as pa
    import pyarrow.parquet as pq

    tab = pa.Table.from_pandas(table, preserve_index=False)
    tab = tab.replace_schema_metadata({b"pushpose": json.dumps(meta, default=str).encode()})
    atomic_write(job.path, lambda p: pq.write_table(tab, p))
    job.path.with_suffix(".failed.json").unlink(missing_ok=True)
    record.update(status="ok", error="", key=job.key)
    return record


def _load_cached(job: Job) -> tuple[str, pd.DataFrame | None, dict[str, Any]] | None:
    """(status, trajectory, meta) from the cache if its key matches, else None."""
    import pyarrow.parquet as pq

    if job.path.exists():
        try:
            tab = pq.read_table(job.path)
            meta = json.loads(tab.schema.metadata[b"pushpose"])
        except Exception:
            return None
        if meta.get("key") != job.key:
            return None
        return "ok", tab.to_pandas(), meta
    failed = job.path.with_suffix(".failed.json")
    if failed.exists():
        try:
            rec = json.loads(failed.read_text())
        except (OSError, json.JSONDecodeError):
            return None
        if rec.get("key") == job.key:
            return "failed", None, rec
    return None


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
) -> tuple[list[Job], list[tuple[str, str, str]]]:
    """Every (scenario, sample, backend) push, with its cache path and key; and the
    (scenario, backend, reason) pairs skipped because the backend does not model them."""
    from pushpose.registry import get_backend

    jobs = []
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
            samples = delayed_progress(
                sc.samples(), total=sc.n_samples, desc=f"planning {sc.name} on {backend}"
            )
            for i, (value, sample) in enumerate(samples):
                settings = instance.settings_for(sample)  # validates [backends.NAME] early
                key = _scenario_key(sample, backend, settings)
                path = out / "data" / "cache" / sc.name / backend / f"{i:04d}.parquet"
                jobs.append(Job(sc.name, i, value, backend, sample, key, path))
    return jobs, skipped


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
    for sc in scenarios:
        for b, over in sc.backends.items():
            if b in settings:
                settings[f"{b} ({sc.name})"] = {**settings[b], **over}
    return {
        "command": command,
        "started": started,
        "finished": datetime.now(UTC).isoformat(timespec="seconds"),
        "packages": pkgs,
        "backend_settings": settings,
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
    progress: bool = True,
    report: bool = True,
    command: str = "",
) -> RunResult:
    """Run scenario files on backends into ``out``; see the module docstring for the layout."""
    from tqdm import tqdm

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
    output_folder(out, "data/cache")
    jobs, skipped = plan_jobs(scenarios, chosen, out)
    for name, backend, reason in skipped:
        if progress:
            print(f"skipping {backend} on {name}: {reason}", file=sys.stderr)
    for job in jobs:
        job.path.parent.mkdir(parents=True, exist_ok=True)

    results: dict[tuple[str, int, str], tuple[str, pd.DataFrame | None, dict[str, Any]]] = {}
    todo = []
    for job in delayed_progress(jobs, total=len(jobs), desc="reading the cache", unit="push"):
        cached = None if force else _load_cached(job)
        if cached is None:
            todo.append(job)
        else:
            results[(job.scenario_name, job.index, job.backend)] = cached
    reused = len(results)
    n_workers = workers or min(os.cpu_count() or 1, max(1, len(todo)))
    bar = tqdm(total=len(todo), desc="pushes", unit="push", disable=not progress or not todo, file=sys.stderr)
    if todo:
        # slow engines first so the pool stays busy to the end
        order = sorted(todo, key=lambda j: j.backend == REFERENCE)
        if n_workers == 1:
            for job in order:
                _run_job(job)
                bar.update()
        else:
            with ProcessPoolExecutor(max_workers=n_workers, mp_context=get_context("spawn")) as pool:
                futures = [pool.submit(_run_job, job) for job in order]
                for fut in as_completed(futures):
                    fut.result()
                    bar.update()
    bar.close()
    for job in todo:
        cached = _load_cached(job)
        if cached is None:
            raise BackendError(f"push {job.scenario_name}[{job.index}] on {job.backend} left no result")
        results[(job.scenario_name, job.index, job.backend)] = cached

    samples, metrics, tidy = _tabulate(scenarios, chosen, jobs, results, progress)
    _write_tables(out, samples, metrics, tidy)
    if report:
        from pushpose.reports import build_report

        prov = _provenance(scenarios, chosen, command, started)
        prov["skipped"] = {f"{n} on {b}": r for n, b, r in skipped}
        build_report(out, samples, metrics, tidy, {sc.name: sc for sc in scenarios}, prov)
    return RunResult(out, samples, metrics, computed=len(todo), reused=reused, skipped=skipped)


def _tabulate(scenarios, backends, jobs, results, progress):
    from tqdm import tqdm

    from pushpose.studies.compare import agreement, final_contact, sensitivity, tolerance_for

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

    # the analytic model's sensitivity of every sample, then the engine metrics
    sens = {}
    ref_jobs = [j for j in jobs if j.backend == REFERENCE]
    for job in tqdm(ref_jobs, desc="sensitivity", unit="sample", disable=not progress, file=sys.stderr):
        sens[(job.scenario_name, job.index)] = sensitivity(job.scenario)
    metric_rows = []
    for job in jobs:
        if job.backend == REFERENCE:
            continue
        sc = job.scenario
        status, df, meta = results[(job.scenario_name, job.index, job.backend)]
        rstatus, rdf, rmeta = results[(job.scenario_name, job.index, REFERENCE)]
        tol = tolerance_for(sc, job.backend)
        s = sens[(job.scenario_name, job.index)]
        row = {
            "scenario": job.scenario_name,
            "sample": job.index,
            "backend": job.backend,
            "parameter": sc.sweep.parameter if sc.sweep else "",
            "value": job.value if job.value is not None else math.nan,
            "status": status,
            "error": meta.get("error", "") if status != "ok" else "",
            "sensitive": s.sensitive,
            "sensitivity_deg_per_mm": s.value,
            "events_change": s.events_change,
            "tolerance_u_max_deg": tol["u_max_deg"],
            "tolerance_theta_end_deg": tol["theta_end_deg"],
            "tolerance_position_end_m": tol["position_end_m"],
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
                u_max_deg=math.nan, u_rms_deg=math.nan, theta_end_deg=math.nan, position_end_m=math.nan
            )
        row["within_tolerance"] = bool(
            row["status"] == "ok"
            and row["u_max_deg"] <= tol["u_max_deg"]
            and row["theta_end_deg"] <= tol["theta_end_deg"]
            and row["position_end_m"] <= tol["position_end_m"]
        )
        metric_rows.append(row)
    metrics = pd.DataFrame(metric_rows, columns=METRIC_COLUMNS)
    cols = [
        "scenario",
        "sample",
        "backend",
        "t",
        "finger_x",
        "finger_y",
        "x",
        "y",
        "theta",
        "u",
        "s",
        "contact",
        "normal_force",
    ]
    tidy = pd.concat(tidy_parts, ignore_index=True)[cols] if tidy_parts else pd.DataFrame(columns=cols)
    return samples, metrics, tidy


def _write_tables(out: Path, samples: pd.DataFrame, metrics: pd.DataFrame, tidy: pd.DataFrame) -> None:
    atomic_write_text(out / "samples.csv", samples.to_csv(index=False))
    atomic_write_text(out / "metrics.csv", metrics.to_csv(index=False))
    atomic_write(out / "data" / "trajectories.parquet", lambda p: tidy.to_parquet(p, index=False))
