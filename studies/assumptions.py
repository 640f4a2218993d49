"""What the paper's assumptions cost the sensing: data from one world, a model of another.

The paper's sensing assumes a frictionless finger and uniform support pressure; its robot
broke the first (finger-part friction 0.213). Here the analytic model makes the "felt"
contacts u(T/2), u(T) in a world that breaks an assumption, Gaussian noise of sigma is
added, and the pose is sensed twice: by a model that keeps the paper's assumption and by
one that knows the truth. Reported per case, model and sigma: the success ratio (unique and
equal to the true pose, see :func:`pushpose.analytic.sensing.same_pose`) and the mean pose
error of the best candidate (centroid distance, mm; orientation, deg modulo the object's
symmetry) over the samples that returned a candidate.

Cases (each a function scenario -> scenario giving the truth, and the models):

* ``finger-friction``: truth contact.mu = 0.213; models "assumes 0" and "knows 0.213";
* ``pressure``: truth with a linear density gradient that shifts the centre of pressure
  (:data:`SHIFT_GRADIENT`); models "assumes uniform" and "knows".
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from pushpose.atomic import atomic_write, atomic_write_text, output_folder
from pushpose.fingerprint import fingerprint, scenario_identity
from pushpose.jobs import Job, JsonFile, run_jobs
from pushpose.scenario import ContactSpec, Scenario, load_scenario

__all__ = ["CASES", "run_assumption_costs"]

FINGER_FRICTION = 0.213

Transform = Callable[[Scenario], Scenario]


def _with_finger_friction(mu: float) -> Transform:
    return lambda sc: dataclasses.replace(sc, contact=ContactSpec(mu=mu))


#: The shifted centre of pressure: density and pressure proportional to 1 + G.p (body frame,
#: 1/m); on the Figure 5 triangle it moves the centre of mass and pressure by about 5 mm.
SHIFT_GRADIENT = (8.0, 0.0)


def _shifted_pressure(sc: Scenario) -> Scenario:
    from pushpose.scenario import PressureSpec

    return dataclasses.replace(
        sc, plane=dataclasses.replace(sc.plane, pressure=PressureSpec(kind="linear", gradient=SHIFT_GRADIENT))
    )


def _pressure_cases() -> dict[str, Transform]:
    return {"truth": _shifted_pressure, "assumes uniform": lambda sc: sc, "knows": _shifted_pressure}


def cases() -> dict[str, dict[str, Transform]]:
    """case -> {"truth": transform, model name: transform, ...}."""
    out = {
        "finger-friction": {
            "truth": _with_finger_friction(FINGER_FRICTION),
            "assumes 0": _with_finger_friction(0.0),
            f"knows {FINGER_FRICTION}": _with_finger_friction(FINGER_FRICTION),
        }
    }
    out["pressure"] = _pressure_cases()
    return out


CASES = cases


_TABLES: dict[str, object] = {}


def _table(sc: Scenario):
    """The sensing table of model ``sc``, once per process (from the disk cache when built)."""
    from pushpose.analytic.model import build_model
    from pushpose.analytic.table import table_for

    key = repr(scenario_identity(sc))
    if key not in _TABLES:
        _TABLES[key] = table_for(build_model(sc))
    return _TABLES[key]


def sample_costs(
    case: str,
    truth_sc: Scenario,
    models: dict[str, Scenario],
    i: int,
    s0: float,
    sigmas_deg: Sequence[float],
    seed: int,
) -> list[dict]:
    """Job: sample ``i`` (initial contact ``s0``, m) of ``case``: the truth's push felt with
    noise of each sigma, sensed by each model; one record per (sigma, model). No record
    when the truth's push fails or loses contact (nothing to sense)."""
    from pushpose.analytic.model import build_model
    from pushpose.analytic.sensing import Candidate, pose_distance, same_pose
    from pushpose.analytic.solve import solve_push
    from pushpose.analytic.table import sense_with_table
    from pushpose.errors import BackendError, ScenarioError

    try:
        tm = build_model(truth_sc, s0=float(s0))
        T = truth_sc.duration
        sol = solve_push(tm, t_grid=np.array([0.0, T / 2, T]))
    except (BackendError, ScenarioError):
        return []
    if len(sol.t) < 3 or np.any(sol.modes == 3):
        return []  # the push lost contact: nothing to sense
    x, y, th = tm.pose0
    truth = Candidate(float(s0), float(x), float(y), math.degrees(th), (0.0,))
    clean = np.degrees(sol.Y[1:, 6])
    rows = []
    for sigma in sigmas_deg:
        rng = np.random.default_rng([seed, i, round(sigma * 1000)])
        felt = clean + rng.normal(0.0, sigma, 2) if sigma > 0 else clean
        contacts = [(T / 2, float(felt[0])), (T, float(felt[1]))]
        tol = max(0.05, 3 * sigma)
        for name, msc in models.items():
            rec = {"case": case, "model": name, "sigma_deg": sigma, "sample": i, "s0": float(s0)}
            try:
                res = sense_with_table(msc, contacts, tolerance=tol, table=_table(msc))
            except ScenarioError:  # the felt contact is impossible for this model
                res = None
            if res is None or not res.candidates:
                rec.update(outcome="none", pose_error_mm=math.nan, theta_error_deg=math.nan)
            else:
                mm = build_model(msc)
                best = res.candidates[0]
                dist, ang = pose_distance(best, truth, mm.shape.symmetry_order())
                ok = res.status == "unique" and same_pose(best, truth, mm)
                rec.update(
                    outcome="success" if ok else res.status,
                    pose_error_mm=1e3 * dist,
                    theta_error_deg=ang,
                )
            rows.append(rec)
    return json.loads(json.dumps(rows))  # as the stored file gives it back


def run_assumption_costs(
    out: str | Path,
    *,
    scenario: str | Path = "scenarios/figure5-triangle.toml",
    sigmas_deg: Sequence[float] = (0.0, 0.5),
    samples: int = 30,
    seed: int = 0,
    progress: bool = True,
    workers: int | None = None,
    scheduler: str | None = None,
) -> pd.DataFrame:
    """Run every case; write assumptions.csv (per sample), assumptions_summary.csv/.md and
    assumptions.png into ``out``. Returns the summary.

    One job per (case, sample) (:func:`sample_costs`) through :func:`pushpose.jobs.run_jobs`
    (``workers`` local processes, default one per core, or the Dask cluster at
    ``scheduler``), each kept in ``out/jobs`` for reuse. The models' sensing tables are
    built here first (and cached on disk), so local workers only load them."""
    from pushpose.analytic.model import build_model

    out = output_folder(out)
    base = dataclasses.replace(load_scenario(scenario), sweep=None)
    shape_perimeter = build_model(base).shape.perimeter
    s_values = np.linspace(0.0, shape_perimeter, samples, endpoint=False) + 0.37 * shape_perimeter / samples
    sigmas = [float(x) for x in sigmas_deg]
    jobs = []
    for case, transforms in cases().items():
        truth_sc = transforms["truth"](base)
        models = {name: fn(base) for name, fn in transforms.items() if name != "truth"}
        for msc in models.values():
            _table(msc)
        for i, s0 in enumerate(s_values):
            args = (case, truth_sc, models, i, float(s0), sigmas, int(seed))
            key = fingerprint(
                "assumptions-sample",
                case=case,
                truth=scenario_identity(truth_sc),
                models={n: scenario_identity(m) for n, m in models.items()},
                sample=i,
                s0=float(s0),
                sigmas_deg=sigmas,
                seed=int(seed),
            )
            jobs.append(Job(key, sample_costs, args, out / "jobs" / f"{case}-{i:03d}-{key[:16]}.json"))
    stats = run_jobs(
        jobs,
        JsonFile(),
        workers=workers,
        scheduler=scheduler,
        progress=progress,
        desc="assumptions",
        unit="sample",
    )
    rows = [rec for job in jobs for rec in stats.results[job.key]]
    per_sample = pd.DataFrame(rows)
    summary = (
        per_sample.groupby(["case", "model", "sigma_deg"], sort=False)
        .agg(
            samples=("outcome", "size"),
            success_ratio=("outcome", lambda o: float((o == "success").mean())),
            ambiguous_ratio=("outcome", lambda o: float((o == "ambiguous").mean())),
            none_ratio=("outcome", lambda o: float((o == "none").mean())),
            mean_pose_error_mm=("pose_error_mm", "mean"),
            mean_theta_error_deg=("theta_error_deg", "mean"),
        )
        .reset_index()
    )
    atomic_write_text(out / "assumptions.csv", per_sample.to_csv(index=False))
    atomic_write_text(out / "assumptions_summary.csv", summary.to_csv(index=False))
    atomic_write_text(out / "assumptions_summary.md", _markdown(summary, scenario))
    _plot(summary, out / "assumptions.png")
    return summary


def _markdown(summary: pd.DataFrame, scenario) -> str:
    lines = [
        "# What the paper's assumptions cost",
        "",
        f"Scenario `{scenario}`; contacts felt at T/2 and T with Gaussian noise sigma, sensed with "
        "tolerance max(0.05 deg, 3 sigma). Success: unique and the true pose (0.5 mm, 0.5 deg).",
        "",
        "| case | model | sigma (deg) | samples | success | ambiguous | no pose | mean pose error (mm) "
        "| mean theta error (deg) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in summary.iterrows():
        lines.append(
            f"| {r['case']} | {r['model']} | {r['sigma_deg']:g} | {r['samples']} | "
            f"{100 * r['success_ratio']:.1f} % | {100 * r['ambiguous_ratio']:.1f} % | "
            f"{100 * r['none_ratio']:.1f} % | {r['mean_pose_error_mm']:.2f} | "
            f"{r['mean_theta_error_deg']:.2f} |"
        )
    return "\n".join(lines) + "\n"


def _plot(summary: pd.DataFrame, path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 3.6))
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(1, 2)
    for (case, model), grp in summary.groupby(["case", "model"], sort=False):
        label = f"{case}: {model}"
        ax1.plot(grp["sigma_deg"], 100 * grp["success_ratio"], marker="o", label=label)
        ax2.plot(grp["sigma_deg"], grp["mean_pose_error_mm"], marker="o", label=label)
    ax1.set_xlabel("sensor noise sigma (deg)")
    ax1.set_ylabel("success (%)")
    ax1.set_ylim(-5, 105)
    ax2.set_xlabel("sensor noise sigma (deg)")
    ax2.set_ylabel("mean pose error (mm)")
    ax1.legend(fontsize=7)
    fig.tight_layout()
    atomic_write(path, lambda p: fig.savefig(p, format="png", dpi=110))
