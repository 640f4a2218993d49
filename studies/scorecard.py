"""``pushpose scorecard``: one table per engine and recipe, from one run.

For every available engine backend (everything registered except ``analytic``, the
reference) and each of its scorecard recipes (:func:`recipes_for`), the command measures:

* **accuracy**: on every bundled sweep (``scenarios/*.toml`` with a ``[sweep]``), the worst
  and median over the non-sensitive samples of max |Δu|, |Δθ_end| and the end centroid
  distance against the analytic backend (the ``pushpose run`` metrics). The ``default``
  recipe runs every sample; the others (``best``, ``naive``, alternatives) a subset of
  ``recipe_samples`` evenly spaced samples per sweep, to bound the cost;
* **convergence order** in support points N and time step dt of the default recipe, from
  :func:`pushpose.studies.convergence.run_study` on a few Figure 5 samples: the slope of
  log(worst max |Δu| against the analytic model) over log N, and of log(worst max |Δu|
  against the finest dt) over log dt (the analytic error is the support quadrature's);
* **wall time per 1 s push**: the median over the recipe's pushes of wall time / duration
  (on a shared machine this includes waiting for a core), and the CPU time of one Figure 5
  push (the backend's ``_simulate``, per second pushed);
* **overhead**: that push's CPU time ÷ (its steps × the raw step CPU time of the same
  model), the raw step from the backend's ``raw_step_seconds(scenario, **settings)``. CPU
  (process) time, not wall time, so other processes on the machine do not enter the ratio.
  Measured on each of :data:`OVERHEAD_PROBES`: the Figure 5 triangle (``row["overhead"]``)
  and a disc finger on the ellipse (``row["overhead_ellipse"]``), whose backends take other
  paths (Drake's re-posed tangent wall, pymunk's many-sided polygon); a recipe that cannot
  run a probe gives its reason in that probe's ``note``. The target,
  :data:`OVERHEAD_TARGET`, is judged on both (``row["overhead_target_met"]``).

Extending it to a new backend. A backend class may define

* ``scorecard_recipes``: a tuple of ``(name, role, settings, doc)`` with role one of
  ``"default"``, ``"best"``, ``"naive"``, ``"alternative"`` (without it the backend is scored
  at its defaults only);
* ``raw_step_seconds(scenario, **settings) -> float`` (classmethod): CPU time of one step
  of the engine's own stepping on the push model of ``scenario``, without the backend's
  per-step Python (without it the overhead column says why it is missing);
* an entry in :data:`pushpose.studies.convergence.RECIPES` for the convergence columns.

Every engine backend here (pymunk, MuJoCo, Bullet, Drake) defines both on its class: the
scorecard never reaches into a backend's modules.

The overhead is a correct measurement only when both sides time the same steps of the same
model: the push runs ``steps`` engine steps and more (read-out, checks), so its CPU time is
at least ``steps`` raw steps and the ratio is at least 1 up to timing noise. After a first
push (which gives the step count and takes the process's first-call costs), the two sides
are timed in interleaved pairs, push then raw steps and raw steps then push in turn, at
least :data:`OVERHEAD_MIN_PAIRS` and until :data:`OVERHEAD_BUDGET_S` of CPU time was spent
(at most :data:`OVERHEAD_MAX_PAIRS`, an odd number); the figure is the median of the pair
ratios and its spread (lowest, highest, quartiles, count) is kept beside it and printed in
the table. Each side's minimum over separate runs, the earlier method, moved by up to 0.6
between runs (``reports/engines/overhead-spread/README.md`` has the measured comparison).

Output in ``out`` (atomic): ``scorecard.json`` (every figure, with the command), and
``scorecard.md``; with ``docs``, the table replaces the block between
``<!-- scorecard:begin -->`` and ``<!-- scorecard:end -->`` in that Markdown file. Pushes are
cached under ``cache`` (default ``out/runs``) by the runner's keys, so a rerun is cheap.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pushpose.atomic import atomic_write_text, output_folder
from pushpose.engines.timing import (
    OVERHEAD_BUDGET_S,
    OVERHEAD_MAX_PAIRS,
    OVERHEAD_MIN_PAIRS,
    pair_overhead,
    paired_timings,
)
from pushpose.errors import ScenarioError
from pushpose.progress import progress as delayed_progress
from pushpose.provenance import checkout_commit
from pushpose.scenario import Scenario, Sweep, load_scenario
from pushpose.scenarios import bundled_path, bundled_paths

__all__ = [
    "OVERHEAD_MAX_PAIRS",
    "OVERHEAD_MIN_PAIRS",
    "OVERHEAD_PROBES",
    "OVERHEAD_TARGET",
    "QUICK",
    "ScoreRecipe",
    "bundled_sweeps",
    "pair_overhead",
    "recipes_for",
    "run_scorecard",
]

MARK_BEGIN = "<!-- scorecard:begin -->"
MARK_END = "<!-- scorecard:end -->"
ROLES = ("default", "best", "naive", "alternative")


@dataclass(frozen=True)
class ScoreRecipe:
    """One way to run an engine: ``settings`` over its defaults; ``role`` (see ``ROLES``)."""

    engine: str
    name: str
    role: str
    settings: tuple[tuple[str, Any], ...]
    doc: str = ""

    @property
    def label(self) -> str:
        return f"{self.engine} {self.name}"


def recipes_for(engine: str) -> list[ScoreRecipe]:
    """The scorecard recipes of ``engine``: its class's ``scorecard_recipes``, else its
    defaults alone. The first is the ``default`` one."""
    from pushpose.registry import get_backend

    cls = get_backend(engine)
    table = getattr(cls, "scorecard_recipes", None)
    if not table:
        return [ScoreRecipe(engine, "default", "default", (), "the backend's defaults")]
    out = []
    for name, role, settings, doc in table:
        if role not in ROLES:
            raise ScenarioError(f"scorecard recipe '{name}' of '{engine}' has unknown role '{role}'")
        cls.resolve_settings(settings, where=f"scorecard_recipes.{name}", file=None)
        out.append(ScoreRecipe(engine, name, role, tuple(sorted(settings.items())), doc))
    if out[0].role != "default" or out[0].settings:
        raise ScenarioError(f"the first scorecard recipe of '{engine}' must be its defaults")
    return out


def bundled_sweeps() -> list[Path]:
    """The bundled scenario files that have a ``[sweep]``, sorted by name."""
    return [p for p in bundled_paths() if load_scenario(p).sweep is not None]


def _subsample(sc: Scenario, k: int | None) -> Scenario:
    """``sc`` with ``k`` evenly spaced values of its sweep (every value if ``k`` is None), as
    an explicit tuple (a key part the fingerprint reads value by value)."""
    if sc.sweep is None:
        return sc
    if k is None or k >= len(sc.sweep.values):
        return dataclasses.replace(sc, sweep=Sweep(sc.sweep.parameter, tuple(sc.sweep.values)))
    # evenly spaced, without the sweep's two ends (often a vertex, hence sensitive)
    idx = np.unique(np.round(np.linspace(0, len(sc.sweep.values) - 1, k + 2)).astype(int)[1:-1])
    return dataclasses.replace(sc, sweep=Sweep(sc.sweep.parameter, tuple(sc.sweep.values[i] for i in idx)))


def _with_settings(sc: Scenario, engine: str, settings: Mapping[str, Any]) -> Scenario:
    tables = {k: dict(v) for k, v in sc.backends.items()}
    tables[engine] = {**tables.get(engine, {}), **dict(settings)}
    return dataclasses.replace(sc, backends=tables)


def _run(
    scenarios: Sequence[Scenario], backends: Sequence[str], out: Path, workers: int | None, progress: bool
):
    """Run scenario objects like ``pushpose run`` (same jobs, cache layout and keys, through
    :func:`pushpose.jobs.run_jobs`); the metrics table and the skipped pairs."""
    from pushpose.jobs import ParquetFile, run_jobs
    from pushpose.studies import runner

    chosen = list(dict.fromkeys([runner.REFERENCE, *backends]))
    output_folder(out, "data/cache")
    pushes, skipped = runner.plan_jobs(scenarios, chosen, out)
    stats = run_jobs(
        [p.job for p in pushes],
        ParquetFile(),
        workers=workers,
        progress=progress,
        desc=f"scorecard {out.name}",
        unit="push",
    )
    results = {
        (p.scenario_name, p.index, p.backend): runner._result(stats.results[p.job.key]) for p in pushes
    }
    _samples, metrics, _tidy = runner._tabulate(scenarios, pushes, results)
    return metrics, skipped


def _stat(values: pd.Series, how: str) -> float:
    v = values.dropna()
    if not len(v):
        return math.nan
    return float(v.max() if how == "max" else v.median())


def _accuracy(metrics: pd.DataFrame, durations: Mapping[str, float]) -> dict[str, Any]:
    """Per sweep and overall: worst / median over non-sensitive samples, failures, wall time."""
    per: dict[str, Any] = {}
    for name, g in metrics.groupby("scenario", sort=True):
        ok = g[(g["status"] == "ok") & ~g["sensitive"].astype(bool)]
        per[str(name)] = {
            "samples": len(g),
            "non_sensitive": int((~g["sensitive"].astype(bool)).sum()),
            "failed": int((g["status"] != "ok").sum()),
            "failed_non_sensitive": int(((g["status"] != "ok") & ~g["sensitive"].astype(bool)).sum()),
            "u_max_worst_deg": _stat(ok["u_max_deg"], "max"),
            "u_max_median_deg": _stat(ok["u_max_deg"], "median"),
            "theta_end_worst_deg": _stat(ok["theta_end_deg"], "max"),
            "theta_end_median_deg": _stat(ok["theta_end_deg"], "median"),
            "position_end_worst_m": _stat(ok["position_end_m"], "max"),
            "position_end_median_m": _stat(ok["position_end_m"], "median"),
            "errors": sorted(set(g.loc[g["status"] != "ok", "error"].astype(str)))[:3],
        }
    done = metrics[metrics["status"] == "ok"]
    wall = (done["wall_time_s"] / done["scenario"].map(durations)).dropna()
    ok = metrics[(metrics["status"] == "ok") & ~metrics["sensitive"].astype(bool)]
    return {
        "sweeps": per,
        "u_max_worst_deg": _stat(ok["u_max_deg"], "max"),
        "u_max_median_deg": _stat(ok["u_max_deg"], "median"),
        "theta_end_worst_deg": _stat(ok["theta_end_deg"], "max"),
        "position_end_worst_m": _stat(ok["position_end_m"], "max"),
        "failed": int((metrics["status"] != "ok").sum()),
        "failed_non_sensitive": int(((metrics["status"] != "ok") & ~metrics["sensitive"].astype(bool)).sum()),
        "pushes": len(metrics),
        "wall_per_push_s": float(wall.median()) if len(wall) else math.nan,
    }


def _paired_timings(push: Callable[[], float], raw: Callable[[], float]) -> list[tuple[float, float]]:
    """The overhead's interleaved (push s, raw s) CPU timings:
    :func:`pushpose.engines.timing.paired_timings` with this module's
    :data:`OVERHEAD_MIN_PAIRS`, :data:`OVERHEAD_BUDGET_S` and :data:`OVERHEAD_MAX_PAIRS`
    (read at each call, the values the scorecard file records)."""
    return paired_timings(
        push, raw, min_pairs=OVERHEAD_MIN_PAIRS, budget_s=OVERHEAD_BUDGET_S, max_pairs=OVERHEAD_MAX_PAIRS
    )


#: The overhead probes: (row key, bundled scenario, s0 m). The triangle is the Figure 5 push;
#: the ellipse (a disc finger, 1 s, the contact kept throughout, turning the ellipse by
#: 224 deg) is where Drake re-poses its tangent wall and pymunk steps a 1024-gon every step.
#: s0 = 0.05 m on both, a non-sensitive start away from a sweep's ends.
OVERHEAD_PROBES: tuple[tuple[str, str, float], ...] = (
    ("overhead", "figure5-triangle", 0.05),
    ("overhead_ellipse", "disc-ellipse", 0.05),
)
#: The issue's target: overhead at most this on every probe, for every engine.
OVERHEAD_TARGET = 1.5


def overhead_probe(name: str, s0: float) -> Scenario:
    """The bundled scenario ``name`` without its sweep, started at ``s0`` (m)."""
    sc = load_scenario(bundled_path(f"{name}.toml"))
    return dataclasses.replace(sc, sweep=None).replace_value("start.s0", s0)


def overhead_target_met(row: Mapping[str, Any]) -> bool | None:
    """Whether every probe's overhead of ``row`` is at most :data:`OVERHEAD_TARGET`; None
    when a probe has no figure (its ``note`` says why), unless another already misses."""
    values = [row.get(key, {}).get("overhead", math.nan) for key, _, _ in OVERHEAD_PROBES]
    if any(math.isfinite(v) and v > OVERHEAD_TARGET for v in values):
        return False
    if not all(math.isfinite(v) for v in values):
        return None
    return True


def _overhead(recipe: ScoreRecipe, scenario: Scenario) -> dict[str, Any]:
    """One push's CPU time (s), its steps, the raw step CPU time (s) of the same model from
    the backend's ``raw_step_seconds`` and their ratio, from interleaved pairs of timings
    (:func:`_paired_timings`, :func:`pair_overhead`): the figure ``overhead`` is the median
    pair's ratio, with the spread of all pairs' ratios (``overhead_min`` / ``_max`` /
    ``_q1`` / ``_q3``, ``pairs``). A first push, not timed into a pair, gives the step
    count and takes the process's first-call costs (``first_cpu_s``: its CPU time).
    ``runs``: [pushes, raw timings] in the pairs."""
    from pushpose.registry import get_backend

    cls = get_backend(recipe.engine)
    settings = dict(recipe.settings)
    out: dict[str, Any] = {"overhead": math.nan, "raw_step_s": math.nan, "steps": math.nan, "cpu_s": math.nan}
    if not hasattr(cls, "raw_step_seconds"):
        out["note"] = "the backend has no raw_step_seconds"
        return out
    sim = cls(**settings)
    reason = sim.unsupported(scenario)
    if reason:  # the recipe cannot model this probe: say why, as ``pushpose run`` would
        out["note"] = "not modelled: " + (reason[1] if isinstance(reason, tuple) else reason)
        return out
    pushed = {}

    def push() -> float:  # the backend's own push (``_simulate``, the PushSimulator contract)
        cpu0 = time.process_time()
        pushed["traj"] = sim._simulate(scenario, sim.settings_for(scenario))
        return time.process_time() - cpu0

    try:
        first = push()
    except Exception as exc:  # a failed push is a figure we cannot give, not a crash
        out["note"] = f"push failed: {type(exc).__name__}: {exc}"
        return out
    steps = pushed["traj"].meta.get("steps")
    out.update(cpu_s=first, steps=steps, cpu_per_push_s=first / scenario.duration, first_cpu_s=first)
    if not steps:
        out["note"] = "the backend reports no step count (meta['steps'])"
        return out
    n = int(steps)

    failed = {"side": "push failed"}

    def raw() -> float:  # the raw CPU time of the push's ``steps`` steps
        failed["side"] = "raw step timing failed"
        value = n * float(cls.raw_step_seconds(scenario, **settings))
        failed["side"] = "push failed"
        return value

    try:  # a failed push or timer is a figure we cannot give, said in the table
        pairs = _paired_timings(push, raw)
    except Exception as exc:
        out["note"] = f"{failed['side']}: {type(exc).__name__}: {exc}"
        return out
    out.update(pair_overhead(pairs, n))
    out["cpu_per_push_s"] = out["cpu_s"] / scenario.duration
    out["runs"] = [len(pairs), len(pairs)]
    return out


def _order(x: Sequence[float], y: Sequence[float]) -> float:
    """Least-squares slope of log y over log x (finite, positive points only)."""
    pts = [
        (math.log(a), math.log(b)) for a, b in zip(x, y, strict=True) if a > 0 and b > 0 and math.isfinite(b)
    ]
    if len(pts) < 2:
        return math.nan
    lx, ly = np.array(pts).T
    return float(np.polyfit(lx, ly, 1)[0])


def _convergence(
    engine: str, recipe: ScoreRecipe, cache: Path, quick: bool, progress: bool
) -> dict[str, Any]:
    from pushpose.studies import convergence

    known = [r for r, _ in convergence.RECIPES.get(engine, ())]
    if not known:
        return {"note": f"no convergence recipes for '{engine}' in pushpose.studies.convergence.RECIPES"}
    base = known[0]
    kw = QUICK["convergence"] if quick else FULL["convergence"]
    n_values = base.n_values[: kw["n_count"]] if kw["n_count"] else base.n_values
    df = convergence.run_study(
        cache / f"convergence-{engine}",
        engines=(engine,),
        recipes=(base.support,),
        samples=kw["samples"],
        n_values=n_values or None,
        dt_values=kw["dt_values"],
        progress=progress,
    )
    ok = df[df["status"] == "ok"]
    n_curve = ok[ok["sweep"] == "N"].groupby("support_points")["u_max_deg"].max()
    dt_curve = ok[ok["sweep"] == "dt"].groupby("dt_s")["u_self_deg"].max()
    dt_curve = dt_curve[dt_curve.index > dt_curve.index.min()] if len(dt_curve) > 1 else dt_curve
    return {
        "recipe": base.support,
        "n_curve": {int(k): float(v) for k, v in n_curve.items()},
        "dt_curve": {float(k): float(v) for k, v in dt_curve.items()},
        "dt_analytic_curve": {
            float(k): float(v) for k, v in ok[ok["sweep"] == "dt"].groupby("dt_s")["u_max_deg"].max().items()
        },
        # error ~ N^-p: the order is minus the slope; error ~ dt^q: the slope
        "order_N": -_order(list(n_curve.index), list(n_curve.values)),
        "order_dt": _order(list(dt_curve.index), list(dt_curve.values)),
        "failed": int((df["status"] != "ok").sum()),
        "samples_s0_m": list(kw["samples"]),
    }


#: ``run_scorecard`` options of ``--quick`` (a CI smoke run) and of the full run.
QUICK: dict[str, Any] = {
    "sweeps": ("figure5-triangle",),
    "default_samples": 3,
    "recipe_samples": 3,
    "convergence": {"samples": (0.05,), "n_count": 2, "dt_values": (2.5e-3, 1e-3)},
}
FULL: dict[str, Any] = {
    "default_samples": None,
    "recipe_samples": 8,
    "convergence": {"samples": (0.05, 0.14), "n_count": 0, "dt_values": (5e-3, 2.5e-3, 1e-3, 5e-4)},
}


def _engine_sample_counts(
    counts: Mapping[str, int] | None, engines: Sequence[str], key: str
) -> dict[str, int]:
    """``counts`` (engine -> samples per sweep) checked against the engines being scored; a
    bad entry is a :class:`ScenarioError` naming ``key``."""
    out = dict(counts or {})
    for e, k in out.items():
        if e not in engines:
            raise ScenarioError(f"'{e}' is not an engine being scored", key=key)
        if int(k) < 1:
            raise ScenarioError(f"'{e}={k}' must be at least 1 sample", key=key)
    return out


def run_scorecard(
    out_dir: str | Path,
    *,
    engines: Sequence[str] | None = None,
    quick: bool = False,
    cache: str | Path | None = None,
    docs: str | Path | None = None,
    recipe_samples: int | None = None,
    default_samples: Mapping[str, int] | None = None,
    recipe_samples_by_engine: Mapping[str, int] | None = None,
    workers: int | None = None,
    progress: bool = True,
    command: str = "",
) -> dict[str, Any]:
    """Measure the scorecard and write ``scorecard.json`` and ``scorecard.md`` (and the docs block).

    ``engines``: backends to score (default: every available one but ``analytic``);
    ``recipe_samples`` replaces the per-sweep sample count of the non-default recipes;
    ``default_samples`` maps an engine to the per-sweep sample count of its default recipe
    (evenly spaced, as the other recipes'; default every sample), for an engine too slow
    for every sample in the time at hand — the table names the engines so cut;
    ``recipe_samples_by_engine`` does the same for an engine's other recipes (default
    ``recipe_samples``), for a recipe too slow for that many.
    Returns the JSON document. Raises :class:`ScenarioError` for an unknown or unavailable
    engine and a docs file without the markers.
    """
    from pushpose.registry import get_backend, list_backends

    out = output_folder(out_dir)
    cache_dir = Path(cache) if cache is not None else out / "runs"
    opts = QUICK if quick else FULL
    k_recipe = recipe_samples if recipe_samples is not None else opts["recipe_samples"]
    if engines is None:
        engines = [b.name for b in list_backends() if b.available and b.name != "analytic"]
    engines = list(dict.fromkeys(engines))
    if not engines:
        raise ScenarioError("no engine to score", key="--engine")
    for e in engines:
        if e == "analytic":
            raise ScenarioError("analytic is the reference, not an engine to score", key="--engine")
        get_backend(e)  # unknown -> ScenarioError, not installed -> BackendUnavailable
    cut = _engine_sample_counts(default_samples, engines, "--default-samples")
    cut_recipes = _engine_sample_counts(recipe_samples_by_engine, engines, "--recipe-samples-for")
    docs_path = Path(docs) if docs is not None else None
    if docs_path is not None:
        text = docs_path.read_text() if docs_path.exists() else ""
        if MARK_BEGIN not in text or MARK_END not in text:
            raise ScenarioError(f"no '{MARK_BEGIN}' ... '{MARK_END}' block to replace", file=str(docs_path))

    started = time.perf_counter()
    commit = checkout_commit()  # the code that runs, before anything can change it
    paths = bundled_sweeps()
    scenarios = [load_scenario(p) for p in paths]
    if quick:
        scenarios = [sc for sc in scenarios if sc.name in QUICK["sweeps"]]
    durations = {sc.name: sc.duration for sc in scenarios}
    recipes = {e: recipes_for(e) for e in engines}

    # accuracy: the defaults on every sample (one run for all engines), the rest on a subset
    base = [_subsample(sc, opts["default_samples"]) for sc in scenarios]
    whole = [e for e in engines if e not in cut]
    metrics, skipped = (
        _run(base, whole, cache_dir / "defaults", workers, progress) if whole else (pd.DataFrame(), [])
    )
    for e, k in cut.items():  # its own folder: the reference's files are indexed per sample
        scs = [_subsample(sc, int(k)) for sc in base]
        m_e, skip_e = _run(scs, [e], cache_dir / f"defaults-{e}-{int(k)}", workers, progress)
        metrics = pd.concat([metrics, m_e[m_e["backend"] == e]], ignore_index=True)
        skipped = [*skipped, *skip_e]
    rows: list[dict[str, Any]] = []
    row_recipes: list[ScoreRecipe] = []  # each row's recipe, beside it
    for e in engines:
        for r in recipes[e]:
            if r.role == "default":
                m, skip_r = metrics[metrics["backend"] == e], []
            else:
                k_e = int(cut_recipes.get(e, k_recipe))
                scs = [_with_settings(_subsample(sc, k_e), e, dict(r.settings)) for sc in scenarios]
                m, skip_r = _run(scs, [e], cache_dir / f"{e}-{r.name}", workers, progress)
                m = m[m["backend"] == e]
            engine_skips = {n for n, b, _ in skipped if b == e}
            rows.append(
                {
                    "engine": e,
                    "recipe": r.name,
                    "role": r.role,
                    "settings": dict(r.settings),
                    "doc": r.doc,
                    "accuracy": _accuracy(m, durations),
                    # sweeps this recipe does not model where the engine's defaults do, and why
                    "not_modelled": [
                        {"scenario": n, "reason": why}
                        for n, b, why in skip_r
                        if b == e and n not in engine_skips
                    ],
                }
            )
            row_recipes.append(r)

    # convergence of each engine's default recipe, and the overhead of every recipe
    probes = {key: overhead_probe(name, s0) for key, name, s0 in OVERHEAD_PROBES}
    conv = {e: _convergence(e, recipes[e][0], cache_dir, quick, progress) for e in engines}
    timings = [(row, r, key) for row, r in zip(rows, row_recipes, strict=True) for key in probes]
    if progress:  # a few s to a minute per recipe and probe, minutes in all: show it
        timings = delayed_progress(
            timings, total=len(timings), desc="scorecard overhead", unit="probe", min_total=1
        )
    for row, r, key in timings:
        row[key] = _overhead(r, probes[key])
    for row, r in zip(rows, row_recipes, strict=True):
        row["overhead_target_met"] = overhead_target_met(row)
        row["convergence"] = conv[row["engine"]] if r.role == "default" else None

    versions = {e: get_backend(e).version() for e in engines}
    doc = {
        "command": command,
        "commit": commit,
        "finished": datetime.now(UTC).isoformat(timespec="seconds"),
        "elapsed_s": time.perf_counter() - started,
        "quick": quick,
        "versions": versions,
        "sweeps": [sc.name for sc in scenarios],
        "default_samples": opts["default_samples"],
        "recipe_samples": k_recipe,
        "default_samples_by_engine": {e: int(k) for e, k in cut.items()},
        "recipe_samples_by_engine": {e: int(k) for e, k in cut_recipes.items()},
        "skipped": [{"scenario": n, "backend": b, "reason": why} for n, b, why in skipped],
        "overhead_probe": {"scenario": OVERHEAD_PROBES[0][1], "s0_m": OVERHEAD_PROBES[0][2]},
        "overhead_probes": [{"key": k, "scenario": n, "s0_m": s0} for k, n, s0 in OVERHEAD_PROBES],
        "overhead_target": OVERHEAD_TARGET,
        "overhead_budget_s": OVERHEAD_BUDGET_S,
        "overhead_min_pairs": OVERHEAD_MIN_PAIRS,
        "overhead_max_pairs": OVERHEAD_MAX_PAIRS,
        "rows": rows,
    }
    md = markdown(doc)
    atomic_write_text(
        out / "scorecard.json", json.dumps(doc, indent=1, default=_json_default, allow_nan=True)
    )
    atomic_write_text(out / "scorecard.md", md)
    if docs_path is not None:
        text = docs_path.read_text()
        head, rest = text.split(MARK_BEGIN, 1)
        _, tail = rest.split(MARK_END, 1)
        atomic_write_text(docs_path, f"{head}{MARK_BEGIN}\n{md}\n{MARK_END}{tail}")
    return doc


def _json_default(x: Any) -> Any:
    if isinstance(x, np.integer | np.floating):
        return x.item()
    return str(x)


def _f(x: Any, digits: int = 2, unit: str = "") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    if isinstance(x, float) and abs(x) < 10 ** -(digits + 1) and x != 0:
        return f"{x:.1e}{unit}"
    return f"{x:.{digits}f}{unit}" if isinstance(x, float) else f"{x}{unit}"


def _overhead_cell(o: Mapping[str, Any]) -> str:
    """One probe's overhead as a table cell: the ratio with the range of the pair ratios
    and their count (older files: the ratio alone), else a dash and the reason."""
    if math.isfinite(o.get("overhead", math.nan)):
        cell = _f(o.get("overhead"), 2, "×")
        if "pairs" in o:
            cell += f" ({_f(o['overhead_min'], 2)}–{_f(o['overhead_max'], 2)}, {o['pairs']} pairs)"
        return cell
    return "— (" + o.get("note", "") + ")"


def overhead_range_crosses(row: Mapping[str, Any], target: float = OVERHEAD_TARGET) -> bool:
    """Whether any probe's range of pair ratios of ``row`` has ratios on both sides of
    ``target``: its verdict (by the median pair) could read the other way in another run."""
    for key, _, _ in OVERHEAD_PROBES:
        o = row.get(key, {})
        if "overhead_min" in o and o["overhead_min"] <= target < o["overhead_max"]:
            return True
    return False


def markdown(doc: Mapping[str, Any]) -> str:
    """The scorecard as Markdown: the summary table, then max |Δu| per sweep."""
    rows = doc["rows"]
    extra = doc.get("overhead_probes", [])[1:]  # the probes beside the first (older files: none)
    target = doc.get("overhead_target", OVERHEAD_TARGET)
    lines = [
        f"Scorecard made by `{doc['command'] or 'pushpose scorecard'}` ({doc['finished']}"
        + (", quick" if doc["quick"] else "")
        + (f"; commit `{doc['commit']}`" if doc.get("commit") else "")
        + f"; {', '.join(f'{k} {v}' for k, v in doc['versions'].items())}).",
        "",
        "Errors against the analytic backend over the non-sensitive samples of the sweeps "
        f"({', '.join(doc['sweeps'])}): the default recipe on "
        + (
            "every sample"
            if doc["default_samples"] is None
            else f"{doc['default_samples']} samples per sweep"
        )
        + "".join(
            f" (but {e}: {k} evenly spaced samples per sweep, to fit the time)"
            for e, k in doc.get("default_samples_by_engine", {}).items()
        )
        + f", the others on {doc['recipe_samples']} evenly spaced samples per sweep"
        + "".join(
            f" (but {e}'s: {k}, to fit the time)" for e, k in doc.get("recipe_samples_by_engine", {}).items()
        )
        + "; "
        "the failed column's denominator is the pushes each row ran. "
        "Order: error ∝ N^-p (vs analytic) and ∝ dt^q (vs the finest dt), default recipe, "
        f"Figure 5 samples. Overhead: CPU time of one push ({doc['overhead_probe']['scenario']}, "
        f"s0 = {doc['overhead_probe']['s0_m']} m"
        + "".join(f"; column 'overhead, {p['scenario']}': {p['scenario']}, s0 = {p['s0_m']} m" for p in extra)
        + ") ÷ (steps × CPU time of a raw engine step, "
        "the backend's `raw_step_seconds` on the same model), "
        + (
            "the median of the ratios of interleaved (push, raw steps) pairs of timings, after a "
            f"first push; at least {doc['overhead_min_pairs']} pairs and until "
            f"{doc['overhead_budget_s']:g} s of CPU (at most {doc['overhead_max_pairs']}); in "
            "brackets the lowest and highest pair ratio and the number of pairs"
            if "overhead_min_pairs" in doc
            else "each the minimum of "
            + (
                f"at least {doc['overhead_repeats']} runs and until {doc['overhead_budget_s']:g} s of CPU "
                f"(at most {doc['overhead_max_repeats']})"
                if "overhead_budget_s" in doc
                else f"{doc.get('overhead_repeats', 1)} runs"
            )
        )
        + (
            f"; the target is ≤ {target}× on every probe (by the median; 'range crosses': "
            "some pair ratios lie on each side of it)"
            if extra and "overhead_min_pairs" in doc
            else (f"; the target is ≤ {target}× on every probe" if extra else "")
        )
        + ".",
        "",
        "| engine | recipe | settings | worst max \\|Δu\\| | median max \\|Δu\\| | worst \\|Δθ_end\\| "
        "| worst centroid | failed | p (N) | q (dt) | wall / 1 s push | CPU / 1 s push | overhead |"
        + "".join(f" overhead, {p['scenario']} |" for p in extra)
        + (f" overhead ≤ {target}× |" if extra else ""),
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|" + "---|" * (len(extra) + bool(extra)),
    ]
    for r in rows:
        a, o, c = r["accuracy"], r["overhead"], r["convergence"] or {}
        settings = ", ".join(f"{k}={v}" for k, v in r["settings"].items()) or "defaults"
        over = _overhead_cell(o) + "".join(f" | {_overhead_cell(r.get(p['key'], {}))}" for p in extra)
        if extra:
            over += " | " + {True: "yes", False: "**no**", None: "—"}[r.get("overhead_target_met")]
            over += " (range crosses)" if overhead_range_crosses(r, target) else ""
        pos = a["position_end_worst_m"]
        pos_mm = pos * 1e3 if math.isfinite(pos) else math.nan
        lines.append(
            f"| {r['engine']} | {r['recipe']} | {settings} | {_f(a['u_max_worst_deg'], 3, '°')} "
            f"| {_f(a['u_max_median_deg'], 3, '°')} | {_f(a['theta_end_worst_deg'], 3, '°')} "
            f"| {_f(pos_mm, 2, ' mm')} "
            f"| {a['failed']}/{a['pushes']} ({a['failed_non_sensitive']} non-sens.) "
            f"| {_f(c.get('order_N'), 2)} | {_f(c.get('order_dt'), 2)} | {_f(a['wall_per_push_s'], 2, ' s')} "
            f"| {_f(o.get('cpu_per_push_s', math.nan), 2, ' s')} | {over} |"
        )
    sweeps = doc["sweeps"]
    lines += [
        "",
        "Worst / median max |Δu| (deg) over the non-sensitive samples, per sweep "
        "(failed pushes in brackets):",
        "",
        "| engine | recipe | " + " | ".join(sweeps) + " |",
        "|---|---|" + "---|" * len(sweeps),
    ]
    for r in rows:
        cells = []
        for s in sweeps:
            v = r["accuracy"]["sweeps"].get(s)
            if v is None:
                cells.append("not modelled")
                continue
            fail = f" [{v['failed']}]" if v["failed"] else ""
            cells.append(f"{_f(v['u_max_worst_deg'], 3)} / {_f(v['u_max_median_deg'], 3)}{fail}")
        lines.append(f"| {r['engine']} | {r['recipe']} | " + " | ".join(cells) + " |")
    notes = [f"{s['backend']} on {s['scenario']} ({s['reason']})" for s in doc["skipped"]]
    notes += [
        f"{r['engine']} {r['recipe']} on {s['scenario']} ({s['reason']})"
        for r in rows
        for s in r.get("not_modelled", [])
    ]
    if notes:
        lines += ["", "Not modelled: " + "; ".join(notes) + "."]
    return "\n".join(lines) + "\n"
