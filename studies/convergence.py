"""Convergence study: engine error against support points N and time step dt, with wall time.

For each engine and support recipe (the default and the naive one: pymunk ``implicit`` and
``pivots``, MuJoCo ``feet`` and ``spheres``; pymunk ``pivot_gear`` on request) the study
sweeps ``support_points`` at the recipe's base dt, and ``dt`` at its base N, and pushes a
few Figure 5 triangle samples (non-sensitive s0, see :data:`DEFAULT_SAMPLES`) on every
configuration. Each push is compared with the
analytic backend (exact uniform-pressure Coulomb friction):

* ``u_max_deg``, ``theta_end_deg``, ``position_end_m``: :func:`pushpose.studies.compare.agreement`
  against the analytic push;
* ``u_self_deg``, ``theta_self_deg``: the same against the finest configuration of the same
  sweep (same engine, recipe and sample). Along dt the analytic error of the default
  recipes is dominated by the support quadrature (about 1/N), so this is what shows the
  time-step error alone;
* ``wall_time_s`` per push (``traj.meta["wall_time_s"]``) and the realised support points
  (``traj.meta["support_points"]``).

A failed push (:class:`~pushpose.errors.BackendError`) is a row with ``status = "failed"``
and its kind and message, never an exception; a configuration the backend refuses to build
(its ``unsupported`` reason, e.g. Bullet feet heavier than the object) is a row with
``status = "unsupported"`` and the reason, counted with the failed ones. The base
configuration is each engine's defaults, except that pymunk ``pivots`` uses N = 256 (its
cost grows with N and its error does not depend on N).

Output, each file written atomically: ``convergence.csv`` (one row per push and sweep),
``convergence.md`` (the table of worst-over-samples errors and mean wall time per
configuration) and ``convergence.png`` (log-log error against N and against dt, one line
per engine and recipe, with wall time per push in a second row of panels).

The figures are the output's: ``pushpose convergence`` writes them, and none is typed here.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pushpose.atomic import atomic_write, atomic_write_text, output_folder
from pushpose.errors import BackendError, ScenarioError
from pushpose.fingerprint import engine_identity, fingerprint, scenario_identity
from pushpose.jobs import Job, ParquetFile, run_jobs
from pushpose.scenario import MotionSegment, Scenario
from pushpose.studies.compare import agreement

__all__ = [
    "DEFAULT_DT_VALUES",
    "DEFAULT_SAMPLES",
    "QUICK",
    "RECIPES",
    "Recipe",
    "figure5_scenario",
    "run_study",
    "summarize",
]

#: Figure 5 triangle samples (start.s0, m): none is sensitive (|d u_end / d s0| at most
#: 0.35 deg/mm, no change of the contact-event sequence nearby).
DEFAULT_SAMPLES: tuple[float, ...] = (0.03, 0.05, 0.08, 0.14, 0.26)
#: Time steps (s), each dividing the 10 ms output interval, so the step is the one asked for.
DEFAULT_DT_VALUES: tuple[float, ...] = (5e-3, 2.5e-3, 1e-3, 5e-4, 2.5e-4)
#: Keyword arguments of :func:`run_study` for a smoke run (``pushpose converge --quick``).
QUICK: dict[str, Any] = {"samples": (0.08,), "n_values": (16, 64, 256), "dt_values": (2.5e-3, 1e-3, 5e-4)}

#: Settings the study sets itself; a scenario's [backends.NAME] table may not override them.
_SWEPT = ("support", "support_points", "dt")


@dataclass(frozen=True)
class Recipe:
    """One support recipe of one engine in the study.

    ``base`` holds the settings of the base configuration beyond the engine's defaults;
    ``n_values`` is the recipe's default N sweep (empty when the recipe has no support points).
    """

    engine: str
    support: str
    default: bool
    n_values: tuple[int, ...]
    base: tuple[tuple[str, Any], ...] = ()

    @property
    def label(self) -> str:
        return f"{self.engine} {self.support}" + ("" if self.default else " (naive)")


#: The recipes each engine can be studied with, the first its default; ``default_study``
#: says whether :func:`run_study` includes it when no ``recipes`` are named.
RECIPES: dict[str, tuple[tuple[Recipe, bool], ...]] = {
    "pymunk": (
        (Recipe("pymunk", "implicit", True, (16, 64, 256, 1024, 4096)), True),
        (Recipe("pymunk", "pivots", False, (16, 64, 256, 1024), (("support_points", 256),)), True),
        (Recipe("pymunk", "pivot_gear", False, ()), False),
    ),
    "mujoco": (
        (Recipe("mujoco", "feet", True, (16, 64, 256, 1024)), True),
        (Recipe("mujoco", "spheres", False, (16, 64, 256, 1024)), True),
    ),
    # Bullet's multibody caps the links, so at most 41 feet ("feet") and 124 ("feet_z")
    "bullet": (
        (Recipe("bullet", "feet", True, (9, 18, 36, 63)), True),
        (Recipe("bullet", "feet_z", False, (9, 36, 81)), True),
        (Recipe("bullet", "box", False, ()), False),
    ),
    "drake": (
        (Recipe("drake", "pressed", True, (36, 81, 144, 400)), True),
        (Recipe("drake", "feet", True, (12, 36, 81, 144)), False),
        (Recipe("drake", "spheres", False, (12, 36, 81)), True),
        (Recipe("drake", "hydroelastic", False, (64, 256, 1024)), False),
    ),
}


def figure5_scenario() -> Scenario:
    """The bundled ``figure5-triangle`` scenario, without its sweep."""
    from pushpose.scenario import load_scenario
    from pushpose.scenarios import bundled_path

    sc = load_scenario(bundled_path("figure5-triangle.toml"))
    return dataclasses.replace(sc, sweep=None)


def _select(engines: Sequence[str], recipes: Sequence[str] | None) -> list[Recipe]:
    engines = list(dict.fromkeys(engines))
    if not engines:
        raise ScenarioError("no engine to study", key="--engine")
    for e in engines:
        if e not in RECIPES:
            raise ScenarioError(
                f"no convergence recipes for engine '{e}' (known: {', '.join(sorted(RECIPES))})",
                key="--engine",
            )
    chosen: list[Recipe] = []
    if recipes is None:
        for e in engines:
            chosen += [r for r, in_default in RECIPES[e] if in_default]
        return chosen
    wanted = list(dict.fromkeys(recipes))
    for name in wanted:
        if not any(r.support == name for e in engines for r, _ in RECIPES[e]):
            known = ", ".join(r.support for e in engines for r, _ in RECIPES[e])
            raise ScenarioError(
                f"unknown recipe '{name}' for {', '.join(engines)} (known: {known})", key="--recipe"
            )
    for e in engines:
        chosen += [r for r, _ in RECIPES[e] if r.support in wanted]
    return chosen


def _check_values(
    n_values: Sequence[int] | None, dt_values: Sequence[float], samples: Sequence[float]
) -> None:
    if n_values is not None:
        for n in n_values:
            if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
                raise ScenarioError(f"support points must be whole numbers >= 1, got {n!r}", key="n_values")
    for dt in dt_values:
        if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
            raise ScenarioError(f"time steps must be positive numbers, got {dt!r}", key="dt_values")
    if not samples:
        raise ScenarioError("no samples to push", key="samples")


def _strip_swept(sc: Scenario) -> Scenario:
    tables = {name: {k: v for k, v in tbl.items() if k not in _SWEPT} for name, tbl in sc.backends.items()}
    return dataclasses.replace(sc, backends=tables, sweep=None)


def _configs(
    recipe: Recipe, n_values: Sequence[int] | None, dt_values: Sequence[float]
) -> list[tuple[str, int, float]]:
    """(sweep, N, dt) of one recipe: the N sweep at base dt, then the dt sweep at base N."""
    from pushpose.registry import get_backend

    defaults = {**get_backend(recipe.engine).setting_defaults(), **dict(recipe.base)}
    n0, dt0 = int(defaults["support_points"]), float(defaults["dt"])
    ns = recipe.n_values if n_values is None or not recipe.n_values else tuple(n_values)
    out = [("N", int(n), dt0) for n in sorted(set(ns))]
    out += [("dt", n0, float(dt)) for dt in sorted(set(dt_values), reverse=True)]
    return out


_WARM: set[tuple[str, str]] = set()


def _warm_up(engine: str, support: str, scenario: Scenario) -> None:
    """Once per process and recipe: one very short push, so compiling and cache loading stay
    out of the measured wall times."""
    import pushpose

    if (engine, support) in _WARM:
        return
    _WARM.add((engine, support))
    dur = 2 * scenario.output_dt
    sc = dataclasses.replace(scenario, motion=(MotionSegment(dur, scenario.motion[0].acceleration),))
    with contextlib.suppress(BackendError):
        pushpose.make_backend(engine, support=support, support_points=16).run(sc)


def push(backend: str, settings: dict[str, Any], sc: Scenario) -> tuple[pd.DataFrame | None, dict[str, Any]]:
    """Job: one push of ``sc`` on ``backend`` with constructor ``settings`` -> (trajectory
    table or None, fields of its row: status, failure, realised support points and dt,
    wall time and penetration)."""
    import pushpose

    if backend != "analytic":
        _warm_up(backend, str(settings.get("support", "")), sc)
    row: dict[str, Any] = {
        "status": "ok",
        "failure": "",
        "support_points": math.nan,
        "dt_effective_s": math.nan,
        "wall_time_s": math.nan,
        "penetration_max_m": math.nan,
    }
    sim = pushpose.make_backend(backend, **settings)
    reason = sim.unsupported(sc)
    if reason:  # settings the backend refuses to build (e.g. feet outweighing the object)
        key, why = reason if isinstance(reason, tuple) else (f"backends.{backend}", reason)
        row.update(status="unsupported", failure=f"not built: {key}: {why}")
        return None, row
    try:
        traj = sim.run(sc)
    except BackendError as exc:
        where = f" at t = {exc.t:.4g} s" if exc.t is not None else ""
        row.update(status="failed", failure=f"{exc.kind}{where}: {exc}")
        return None, row
    meta = traj.meta
    if backend != "analytic":
        n = settings.get("support_points", math.nan)
        row.update(
            support_points=int(meta.get("support_points", n)),
            dt_effective_s=float(meta.get("dt_effective_s", meta.get("dt_min_s", settings.get("dt")))),
            wall_time_s=float(meta["wall_time_s"]),
            penetration_max_m=float(meta.get("penetration_max_m", math.nan)),
        )
    return traj.to_dataframe(), row


def _job(backend: str, settings: dict[str, Any], sc: Scenario, out: Path) -> Job:
    from pushpose.registry import make_backend

    effective = make_backend(backend, **settings).settings_for(sc)
    key = fingerprint(
        "convergence-push",
        engine=engine_identity(backend),
        settings=effective,
        scenario=scenario_identity(sc),
    )
    label = f"{backend} " + " ".join(f"{k}={v}" for k, v in settings.items()) + f" s0={sc.start.s0:g}"
    cost = float(settings.get("support_points", 0)) / max(float(settings.get("dt", 1.0)), 1e-6)
    return Job(key, push, (backend, settings, sc), out / "pushes" / backend / f"{key}.parquet", cost, label)


def run_study(
    out_dir: str | Path,
    *,
    engines: Sequence[str] = ("pymunk", "mujoco"),
    recipes: Sequence[str] | None = None,
    samples: Sequence[float] = DEFAULT_SAMPLES,
    n_values: Sequence[int] | None = None,
    dt_values: Sequence[float] = DEFAULT_DT_VALUES,
    scenario: Scenario | None = None,
    progress: bool = True,
    workers: int | None = None,
    scheduler: str | None = None,
) -> pd.DataFrame:
    """Run the convergence study and write ``convergence.csv``, ``.md`` and ``.png`` to ``out_dir``.

    ``recipes`` names support recipes (default: each engine's default and naive ones);
    ``n_values`` replaces every recipe's own N sweep (:data:`RECIPES`); ``scenario``
    replaces the Figure 5 triangle (``start.s0`` is set to each of ``samples``). Returns
    the per-push table (the CSV). Raises :class:`ScenarioError` for bad arguments;
    engine failures are rows, not exceptions. The pushes run through
    :func:`pushpose.jobs.run_jobs` (``workers`` local processes, default 1 so the measured
    wall times do not share cores, or the Dask cluster at ``scheduler``) and are kept in
    ``out_dir/pushes`` for reuse.
    """
    import pushpose

    chosen = _select(engines, recipes)
    _check_values(n_values, dt_values, samples)
    out = output_folder(out_dir)
    base_sc = _strip_swept(scenario if scenario is not None else figure5_scenario())
    plan = [(r, cfg) for r in chosen for cfg in _configs(r, n_values, dt_values)]
    unique = list(dict.fromkeys((r, n, dt) for r, (_, n, dt) in plan))

    started = time.perf_counter()
    scs = {s0: base_sc.replace_value("start.s0", float(s0)) for s0 in samples}
    ref_jobs = {s0: _job("analytic", {}, sc, out) for s0, sc in scs.items()}
    jobs = {
        (r, n, dt, s0): _job(
            r.engine, {**dict(r.base), "support": r.support, "support_points": n, "dt": dt}, sc, out
        )
        for s0, sc in scs.items()
        for r, n, dt in unique
    }
    stats = run_jobs(
        [*ref_jobs.values(), *jobs.values()],
        ParquetFile(),
        workers=1 if workers is None and not scheduler else workers,
        scheduler=scheduler,
        progress=progress,
        desc="convergence",
        unit="push",
    )
    refs = {s0: stats.results[job.key][0] for s0, job in ref_jobs.items()}
    runs: dict[tuple[Recipe, int, float, float], dict[str, Any]] = {}
    for (r, n, dt, s0), job in jobs.items():
        eng, row = stats.results[job.key]
        runs[(r, n, dt, s0)] = _compare(eng, row, refs[s0])
    elapsed = time.perf_counter() - started

    rows, frames = [], []
    for r, (sweep, n, dt) in plan:
        for s0 in samples:
            res = runs[(r, n, dt, s0)]
            rows.append(
                {
                    "engine": r.engine,
                    "recipe": r.support,
                    "default_recipe": r.default,
                    "sweep": sweep,
                    "support_points_requested": n,
                    "dt_s": dt,
                    "s0_m": float(s0),
                    **{k: v for k, v in res.items() if k != "df"},
                }
            )
            frames.append(res["df"])
    df = pd.DataFrame(rows)
    _self_errors(df, frames)
    summary = summarize(df)
    versions = {e: pushpose.get_backend(e).version() for e in dict.fromkeys(r.engine for r in chosen)}
    atomic_write(out / "convergence.csv", lambda p: df.to_csv(p, index=False))
    atomic_write_text(
        out / "convergence.md",
        _markdown(summary, samples, base_sc, elapsed, len(unique) * len(samples), versions),
    )
    atomic_write(out / "convergence.png", lambda p: _plot(summary, p))
    df.attrs["elapsed_s"] = elapsed
    return df


_METRICS = ("u_max_deg", "u_rms_deg", "theta_end_deg", "position_end_m")


def _compare(eng: pd.DataFrame | None, fields: dict[str, Any], ref: pd.DataFrame | None) -> dict[str, Any]:
    """The row of one engine push: its fields, and its errors against the analytic ``ref``."""
    row: dict[str, Any] = {k: fields[k] for k in ("status", "failure", "support_points", "dt_effective_s")}
    row.update({k: math.nan for k in _METRICS})
    row.update(wall_time_s=fields["wall_time_s"], penetration_max_m=fields["penetration_max_m"], df=eng)
    if eng is None:
        return row
    if ref is None:
        row.update(status="failed", failure="analytic reference failed")
    else:
        row.update(agreement(ref, eng))
    return row


def _self_errors(df: pd.DataFrame, frames: Sequence[pd.DataFrame | None]) -> None:
    """Fill u_self_deg / theta_self_deg: each push against its sweep's finest successful push."""
    df["u_self_deg"] = math.nan
    df["theta_self_deg"] = math.nan
    df["self_reference"] = False
    for _, g in df.groupby(["engine", "recipe", "sweep", "s0_m"], sort=False):
        ok = g[[frames[i] is not None for i in g.index]]
        if len(ok) < 2:
            continue
        key = ok["support_points_requested"] if g["sweep"].iloc[0] == "N" else -ok["dt_s"]
        finest = key.idxmax()
        ref = frames[finest]
        df.at[finest, "self_reference"] = True
        for i in ok.index.drop(finest):
            a = agreement(ref, frames[i])
            df.at[i, "u_self_deg"] = a["u_max_deg"]
            df.at[i, "theta_self_deg"] = a["theta_end_deg"]


def summarize(df: pd.DataFrame) -> pd.DataFrame:
    """One row per engine, recipe, sweep and configuration: worst error over the samples,
    mean wall time per push, failures."""
    keys = ["engine", "recipe", "default_recipe", "sweep", "support_points_requested", "dt_s"]
    rows = []
    for k, g in df.groupby(keys, sort=False):
        ok = g[g["status"] == "ok"]
        pts = ok["support_points"].dropna()
        rows.append(
            {
                **dict(zip(keys, k, strict=True)),
                "support_points": int(pts.iloc[0]) if len(pts) else math.nan,
                "samples": len(g),
                "failed": int((g["status"] != "ok").sum()),
                "u_max_deg": ok["u_max_deg"].max() if len(ok) else math.nan,
                "u_max_median_deg": ok["u_max_deg"].median() if len(ok) else math.nan,
                "theta_end_deg": ok["theta_end_deg"].max() if len(ok) else math.nan,
                "u_self_deg": g["u_self_deg"].max(),
                "self_reference": bool(g["self_reference"].any()),
                "wall_time_s": g["wall_time_s"].mean(),
                "failures": "; ".join(sorted(set(g.loc[g["status"] != "ok", "failure"]))),
            }
        )
    return pd.DataFrame(rows)


def _fmt(x: float, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    return f"{x:.{digits}g}" if abs(x) < 1e4 else f"{x:.3e}"


def _markdown(
    summary: pd.DataFrame,
    samples: Sequence[float],
    sc: Scenario,
    elapsed: float,
    pushes: int,
    versions: Mapping[str, str],
) -> str:
    s0s = ", ".join(f"{s:g}" for s in samples)
    head = [
        "# Convergence study",
        "",
        f"Scenario `{sc.name}` ({sc.duration:g} s push), samples s0 = {s0s} m; "
        f"{pushes} engine pushes in {elapsed:.1f} s "
        f"({datetime.now(UTC).strftime('%Y-%m-%d %H:%M UTC')}; "
        + ", ".join(f"{e} {v}" for e, v in versions.items())
        + ").",
        "",
        "Errors are the worst over the samples, against the analytic backend: max |Δu| over the push and "
        "|Δθ| at its end (deg). *self Δu* is the max |Δu| against the finest configuration of the same "
        "sweep (*ref*), the resolution error alone. Wall time is the mean per push. N is the realised "
        "number of support points (requested in brackets).",
        "",
    ]
    lines = []
    for sweep, title in (
        ("N", "Error against the number of support points (base dt)"),
        ("dt", "Error against the time step (base N)"),
    ):
        part = summary[summary["sweep"] == sweep]
        if part.empty:
            continue
        lines += [
            f"## {title}",
            "",
            "| engine | recipe | N | dt (ms) | max \\|Δu\\| (deg) | median max \\|Δu\\| | \\|Δθ_end\\| (deg) "
            "| self Δu (deg) | wall / push (s) | failed |",
            "|---|---|---:|---:|---:|---:|---:|---:|---:|---|",
        ]
        for _, r in part.iterrows():
            recipe = r["recipe"] + ("" if r["default_recipe"] else " (naive)")
            n = f"{_fmt(r['support_points'], 6)} ({r['support_points_requested']})"
            self_u = "ref" if r["self_reference"] else _fmt(r["u_self_deg"])
            failed = f"{r['failed']}/{r['samples']}" + (f": {r['failures']}" if r["failed"] else "")
            lines.append(
                f"| {r['engine']} | {recipe} | {n} | {r['dt_s'] * 1e3:g} | {_fmt(r['u_max_deg'])} "
                f"| {_fmt(r['u_max_median_deg'])} | {_fmt(r['theta_end_deg'])} | {self_u} "
                f"| {_fmt(r['wall_time_s'])} | {failed} |"
            )
        lines.append("")
    return "\n".join(head + lines)


def _spaced(values: np.ndarray, factor: float = 1.6) -> list[float]:
    """The positive finite ``values``, ascending, keeping each at least ``factor`` times the last
    kept (so tick labels on a log axis do not run into each other)."""
    kept: list[float] = []
    for v in sorted({float(x) for x in values if np.isfinite(x) and x > 0}):
        if not kept or v >= factor * kept[-1]:
            kept.append(v)
    return kept


def _plot(summary: pd.DataFrame, path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter

    fig = Figure(figsize=(11, 8), constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 2, sharex="col")
    colors = {
        ("pymunk", True): "tab:blue",
        ("pymunk", False): "tab:cyan",
        ("mujoco", True): "tab:red",
        ("mujoco", False): "tab:orange",
        ("bullet", True): "tab:green",
        ("bullet", False): "tab:olive",
    }
    spare = iter(["tab:purple", "tab:brown", "tab:pink", "tab:gray"])
    for (engine, recipe, default), g in summary.groupby(["engine", "recipe", "default_recipe"], sort=False):
        color = colors.pop((engine, default), None) or next(spare, "black")
        label = f"{engine} {recipe}" + ("" if default else " (naive)")
        marker = "o" if default else "s"
        for col, sweep in ((0, "N"), (1, "dt")):
            part = g[g["sweep"] == sweep]
            if part.empty:
                continue
            x = part["support_points"].to_numpy(float) if sweep == "N" else part["dt_s"].to_numpy(float) * 1e3
            axes[0, col].plot(x, part["u_max_deg"], marker=marker, color=color, label=label)
            if sweep == "dt":
                axes[0, col].plot(
                    x, part["u_self_deg"], marker=marker, color=color, ls="--", mfc="none", lw=1
                )
            axes[1, col].plot(x, part["wall_time_s"], marker=marker, color=color, label=label)
            bad = part[part["failed"] > 0]
            if len(bad):
                xb = (
                    bad["support_points"].to_numpy(float)
                    if sweep == "N"
                    else bad["dt_s"].to_numpy(float) * 1e3
                )
                axes[1, col].plot(xb, bad["wall_time_s"], "x", color="black", ms=9)
    n_part = summary[(summary["sweep"] == "N") & summary["default_recipe"]].dropna(subset=["u_max_deg"])
    if len(n_part):
        n0 = n_part["support_points"].min()
        e0 = n_part.loc[n_part["support_points"] == n0, "u_max_deg"].max()
        xs = np.array([n0, n_part["support_points"].max()], float)
        axes[0, 0].plot(xs, e0 * n0 / xs, color="0.6", ls=":", label="∝ 1/N")
    for ax in axes.flat:
        data = [np.asarray(line.get_xydata(), float) for line in ax.get_lines()]
        ok = [d[np.isfinite(d).all(axis=1) & (d > 0).all(axis=1)] for d in data]
        if not any(len(d) for d in ok):  # nothing to draw (all failed, or a single value)
            ax.text(0.5, 0.5, "no data", ha="center", va="center", transform=ax.transAxes, color="0.5")
            continue
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].set_title("error against support points (base dt)")
    axes[0, 1].set_title(
        "error against time step (base N)\ndashed: against the finest dt (time-step error alone)"
    )
    # ticks at the values studied (thinned so labels keep apart), plain numbers, no minor
    # labels: matplotlib's own minor labels on a short log axis ("2x10^1 3x10^1 4x10^1") overlap
    studied = {
        0: summary.loc[summary["sweep"] == "N", "support_points"],
        1: summary.loc[summary["sweep"] == "dt", "dt_s"] * 1e3,
    }
    plain = FuncFormatter(lambda v, _: f"{v:.4g}")
    for col, values in studied.items():
        ticks = _spaced(values.to_numpy(float))
        if ticks and axes[1, col].get_xscale() == "log":
            axes[1, col].xaxis.set_major_locator(FixedLocator(ticks))
            axes[1, col].xaxis.set_major_formatter(plain)
            axes[1, col].xaxis.set_minor_formatter(NullFormatter())

    def two_and_five(v: float, _pos) -> str:  # minor labels at 2 and 5 x 10^k only
        mantissa = v / 10 ** np.floor(np.log10(v) + 1e-9)
        return f"{v:.3g}" if round(mantissa) in (2, 5) else ""

    for ax in axes.flat:
        if ax.get_yscale() == "log":
            span = ax.get_ylim()[1] / ax.get_ylim()[0]
            ax.yaxis.set_major_formatter(plain)
            minor = plain if span < 10 else FuncFormatter(two_and_five) if span < 1e3 else NullFormatter()
            ax.yaxis.set_minor_formatter(minor)
    axes[0, 0].set_ylabel("max |Δu| against analytic (deg), worst sample")
    axes[1, 0].set_ylabel("wall time per push (s)")
    axes[1, 0].set_xlabel("support points N (realised)")
    axes[1, 1].set_xlabel("time step dt (ms)")
    axes[0, 0].legend(fontsize=8)
    failed = bool((summary["failed"] > 0).any())
    axes[1, 1].legend(fontsize=8, title="x: a sample failed" if failed else None, title_fontsize=8)
    fig.savefig(path, format="png", dpi=110)
