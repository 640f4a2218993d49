"""``pushpose table1``: the paper's Table 1, rerun at scale through Dask.

Each test draws a random object, finger and push (:mod:`pushpose.analytic.generators`),
records u at the initial, an intermediate (T/2) and the final time (T), and senses the
initial pose from them with the analytic model. A test succeeds when sensing returns a
unique pose equal to the true one within 0.5 mm and 0.5 deg (up to the object's
symmetry). Failures are classified: ``ambiguous`` (several poses fit, the true one among
them), ``not_found`` (the true pose is not among the candidates) and ``numerical`` (a
push or the sensing failed).

Results are appended, one JSON line per test, to ``OUT/results/ROW-seedS.jsonl`` as they
finish (flushed and fsynced, :class:`pushpose.jobs.JsonLines`), each with its key
(:func:`record_key`: the package's source hash, row, seed, index and tolerances), so a killed
run resumes where it stopped and a record made by other code is never reused; seeds depend
only on (seed, row, index), so resumed and uninterrupted runs agree.

Each row is a Table 1 type under a :data:`SETTINGS` entry. The paper's setting (row name =
the type) generates the data with the same model, solver tolerance (rtol 1e-8) and no noise
that the sensing inverts, at a 1e-3 deg consistency tolerance. The other settings (row
``TYPE+SETTING``) sense the same draws from data integrated at rtol 1e-12, at the sensing's
default tolerance (0.05 deg, 0.1 mm for a line finger), with and without Gaussian sensor
noise on every sensed contact (u0, u(T/2), u(T)). Every row reports the draws made and why
the unused ones were rejected (:class:`pushpose.analytic.generators.DrawLog`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from pushpose.atomic import atomic_write_text, output_folder
from pushpose.errors import ScenarioError
from pushpose.fingerprint import fingerprint
from pushpose.jobs import Job, JsonLines, run_jobs
from pushpose.provenance import checkout_commit

if TYPE_CHECKING:
    from pushpose.analytic.model import PushModel
    from pushpose.analytic.sensing import SenseResult

__all__ = [
    "SETTINGS",
    "TOLERANCE_DEG",
    "TOLERANCE_LINE_M",
    "Setting",
    "classify",
    "default_counts",
    "parse_row",
    "record_key",
    "run_table1",
    "run_test",
    "run_tests",
]

#: Consistency tolerance for the noise-free simulated contacts, deg (m for a line finger):
#: ten times the analytic model's default accuracy bound of 1e-4 deg, far above its measured
#: 1e-7 deg error, so a true pose is never rejected for numerical noise.
TOLERANCE_DEG = 1e-3
TOLERANCE_LINE_M = 1e-5
RECORD_FORMAT = 1


@dataclass(frozen=True)
class Setting:
    """How a row's data are made and sensed: the data's solver tolerances ``data_rtol``,
    ``data_atol``; the sensing's consistency tolerance ``tolerance_deg`` (deg) or
    ``tolerance_m`` (m, line finger); Gaussian noise ``noise_deg`` (deg, standard deviation)
    added to every sensed contact; ``line`` whether it applies to a line finger (angular
    noise does not: a line finger senses a position); ``tests`` the default counts where
    they are below the paper's."""

    data_rtol: float
    data_atol: float
    tolerance_deg: float | None
    tolerance_m: float | None
    noise_deg: float
    label: str
    line: bool = True
    #: default tests per type when fewer than the paper's (type -> count; others: paper's)
    tests: tuple[tuple[str, int], ...] = ()

    def tolerances(self) -> tuple[float, float]:
        """(deg, m): the sensing's defaults where this setting gives None."""
        from pushpose.analytic.sensing import DEFAULT_TOLERANCE_DEG, DEFAULT_TOLERANCE_M

        deg = DEFAULT_TOLERANCE_DEG if self.tolerance_deg is None else self.tolerance_deg
        return deg, DEFAULT_TOLERANCE_M if self.tolerance_m is None else self.tolerance_m


#: Default counts of the noisy rows: 200 tests of each frictionless type and 50 frictional
#: ones (the frictional noisy tests are the slowest; the paper's counts for all four noisy
#: settings would take longer than every other row together).
_NOISY_TESTS = (("ellipse-ellipse", 200), ("ellipse-polygon", 200), ("polygon-friction", 50))

#: Row settings: "" is the paper's (the row is named by its type alone); the others make
#: rows "TYPE+NAME".
SETTINGS: dict[str, Setting] = {
    "": Setting(1e-8, 1e-10, TOLERANCE_DEG, TOLERANCE_LINE_M, 0.0, "same model and solver, noise-free"),
    "rtol1e-12": Setting(1e-12, 1e-14, None, None, 0.0, "data at rtol 1e-12, default tolerance, noise-free"),
    "rtol1e-12-noise0.5deg": Setting(
        1e-12,
        1e-14,
        None,
        None,
        0.5,
        "data at rtol 1e-12, default tolerance, noise 0.5 deg",
        line=False,
        tests=_NOISY_TESTS,
    ),
    "rtol1e-12-noise1deg": Setting(
        1e-12,
        1e-14,
        None,
        None,
        1.0,
        "data at rtol 1e-12, default tolerance, noise 1 deg",
        line=False,
        tests=_NOISY_TESTS,
    ),
    # the same noise, sensed at a tolerance of 3 sigma (the default one rejects nearly every
    # noisy reading): how often the noisy data still single out the true pose
    "rtol1e-12-noise0.5deg-tol1.5deg": Setting(
        1e-12,
        1e-14,
        1.5,
        None,
        0.5,
        "data at rtol 1e-12, noise 0.5 deg, tolerance 1.5 deg",
        line=False,
        tests=_NOISY_TESTS,
    ),
    "rtol1e-12-noise1deg-tol3deg": Setting(
        1e-12,
        1e-14,
        3.0,
        None,
        1.0,
        "data at rtol 1e-12, noise 1 deg, tolerance 3 deg",
        line=False,
        tests=_NOISY_TESTS,
    ),
}


def parse_row(row: str) -> tuple[str, str]:
    """(Table 1 type, setting name) of a row name ``TYPE`` or ``TYPE+SETTING``
    (ScenarioError naming ``--tests`` for an unknown one)."""
    from pushpose.analytic.generators import ROWS

    kind, _, setting = row.partition("+")
    if kind not in ROWS:
        raise ScenarioError(f"unknown Table 1 row '{row}' (known types: {', '.join(ROWS)})", key="--tests")
    if setting not in SETTINGS:
        known = ", ".join(k for k in SETTINGS if k)
        raise ScenarioError(f"unknown Table 1 setting '{setting}' in '{row}' (known: {known})", key="--tests")
    if ROWS[kind][0] == "line" and not SETTINGS[setting].line:
        raise ScenarioError(f"setting '{setting}' (angular noise) does not apply to '{kind}'", key="--tests")
    return kind, setting


def default_counts() -> dict[str, int]:
    """Every type under every setting that applies to it, at the paper's count (or the
    setting's smaller ``tests``)."""
    from pushpose.analytic.generators import ROWS

    out: dict[str, int] = {}
    for setting, spec in SETTINGS.items():
        for kind, row in ROWS.items():
            if row[0] == "line" and not spec.line:
                continue
            out[kind + (f"+{setting}" if setting else "")] = dict(spec.tests).get(kind, row[3])
    return out


CSV_COLUMNS = [
    "type",
    "tests",
    "successes",
    "success_ratio",
    "time_per_test_s",
    "ambiguous",
    "not_found",
    "numerical",
    "paper_tests",
    "paper_successes",
    "paper_success_ratio",
    "paper_time_per_test_s",
    "setting",
    "data_rtol",
    "tolerance",
    "tolerance_unit",
    "noise_sigma_deg",
    "draws",
    "rejected",
]


def classify(result: SenseResult, model: PushModel) -> str:
    """A test's outcome: ``success`` (a unique pose, the true one: ``model``'s start, up to
    the shape's symmetry), ``ambiguous`` (several poses, the true one among them) or
    ``not_found``."""
    from pushpose.analytic.sensing import Candidate, same_pose

    x, y, th = model.pose0
    truth = Candidate(model.scenario.start.s0, float(x), float(y), math.degrees(th), (0.0,))
    found = any(same_pose(c, truth, model) for c in result.candidates)
    if result.status == "unique" and found:
        return "success"
    return "ambiguous" if found else "not_found"


def run_tests(row: str, seed: int, indices: Sequence[int]) -> list[dict[str, Any]]:
    """Run tests ``indices`` of ``row`` (in a worker); one result dict per test."""
    import numpy as np

    from pushpose.analytic.generators import DrawLog, draw_scenario, rng_for
    from pushpose.analytic.model import build_model
    from pushpose.analytic.sensing import sense_model
    from pushpose.analytic.solve import solve_push
    from pushpose.errors import BackendError

    kind, setting = parse_row(row)
    spec = SETTINGS[setting]
    out = []
    for i in indices:
        t0 = time.perf_counter()
        rec: dict[str, Any] = {"row": row, "index": int(i)}
        log = DrawLog()
        try:
            # the draw depends on the type only: every setting senses the same tests
            sc = draw_scenario(kind, rng_for(seed, kind, int(i)), log=log)
            model = build_model(sc)
            T = sc.duration
            sol = solve_push(
                model, t_grid=np.array([0.0, T / 2, T]), rtol=spec.data_rtol, atol=spec.data_atol
            )
            if len(sol.t) < 3:
                raise BackendError("the data push stopped before its end", kind="lost_contact")
            u0_file = sc.start.u0
            contacts = [(T / 2, float(sol.Y[1, 6])), (T, float(sol.Y[2, 6]))]
            sense_with = model
            if spec.noise_deg > 0:
                noise = rng_for(seed, row, int(i)).normal(0.0, spec.noise_deg, 3)
                u0_file = sc.start.u0 + float(noise[0])
                contacts = [
                    (t, u + math.radians(float(e))) for (t, u), e in zip(contacts, noise[1:], strict=True)
                ]
                sense_with = build_model(
                    dataclasses.replace(sc, start=dataclasses.replace(sc.start, u0=u0_file))
                )
                rec["noise_deg"] = [float(e) for e in noise]
            t_sense = time.perf_counter()
            line = model.finger.kind == "line"
            tol_deg, tol_m = spec.tolerances()
            tol = tol_m if line else math.radians(tol_deg)
            try:
                res = sense_model(sense_with, contacts, tolerance=tol)
            except ScenarioError as exc:
                # a (noisy) reading that no initial pose reaches: sensing answers "none"
                rec["sense_time_s"] = time.perf_counter() - t_sense
                rec.update(outcome="not_found", status="impossible", candidates=0, error=str(exc))
            else:
                rec["sense_time_s"] = time.perf_counter() - t_sense
                rec.update(
                    outcome=classify(res, model),
                    status=res.status,
                    candidates=len(res.candidates),
                    roots=len(res.roots),
                    pushes=res.pushes,
                )
            rec.update(s0=sc.start.s0, perimeter=model.shape.perimeter)
        except (BackendError, ValueError, RuntimeError, ScenarioError) as exc:
            rec.update(outcome="numerical", error=f"{type(exc).__name__}: {exc}")
        rec.update(log.as_dict())
        rec["time_s"] = time.perf_counter() - t0
        out.append(rec)
    return out


def run_test(row: str, seed: int, index: int) -> dict[str, Any]:
    """Job: test ``index`` of ``row`` (:func:`run_tests`)."""
    return run_tests(row, seed, [index])[0]


def record_key(row: str, seed: int, index: int) -> str:
    """The fingerprint of one test's result (source hash, row, seed, index, tolerances)."""
    return fingerprint(
        "table1-test",
        format=RECORD_FORMAT,
        row=row,
        seed=seed,
        index=index,
        tolerance_deg=TOLERANCE_DEG,
        tolerance_line_m=TOLERANCE_LINE_M,
    )


def summarise(results: dict[str, dict[int, dict[str, Any]]], counts: dict[str, int]) -> pd.DataFrame:
    """The table1.csv rows: ours beside the paper's (the paper's figures only on rows of
    the paper's setting), with each row's setting, draws and rejected draws."""
    from pushpose.analytic.generators import ROWS

    rows = []
    for row, n in counts.items():
        kind, setting = parse_row(row)
        spec = SETTINGS[setting]
        recs = [results[row][i] for i in range(n) if i in results[row]]
        outcomes = pd.Series([r["outcome"] for r in recs], dtype=object)
        _, _, _, p_tests, p_succ, p_min = ROWS[kind]
        paper = setting == ""
        line = ROWS[kind][0] == "line"
        tol_deg, tol_m = spec.tolerances()
        ok = int((outcomes == "success").sum())
        draws = sum(int(r.get("draws", 0)) for r in recs)
        rows.append(
            {
                "type": row,
                "tests": len(recs),
                "successes": ok,
                "success_ratio": ok / len(recs) if recs else math.nan,
                "time_per_test_s": float(pd.Series([r["time_s"] for r in recs]).mean()) if recs else math.nan,
                "ambiguous": int((outcomes == "ambiguous").sum()),
                "not_found": int((outcomes == "not_found").sum()),
                "numerical": int((outcomes == "numerical").sum()),
                "paper_tests": p_tests if paper else math.nan,
                "paper_successes": p_succ if paper else math.nan,
                "paper_success_ratio": p_succ / p_tests if paper else math.nan,
                "paper_time_per_test_s": p_min * 60 if paper and p_min is not None else math.nan,
                "setting": setting or "paper",
                "data_rtol": spec.data_rtol,
                "tolerance": tol_m if line else tol_deg,
                "tolerance_unit": "m" if line else "deg",
                "noise_sigma_deg": spec.noise_deg,
                "draws": draws,
                "rejected": sum(sum(r.get("rejected", {}).values()) for r in recs),
            }
        )
    return pd.DataFrame(rows, columns=CSV_COLUMNS)


def rejection_reasons(
    results: dict[str, dict[int, dict[str, Any]]], counts: dict[str, int]
) -> dict[str, Counter]:
    """Row -> reason -> count of the draws the row did not use."""
    out: dict[str, Counter] = {}
    for row, n in counts.items():
        c: Counter = Counter()
        for i in range(n):
            if i in results[row]:
                c.update(results[row][i].get("rejected", {}))
        out[row] = c
    return out


def _command(out: Path, seed: int, counts: dict[str, int]) -> str:
    """The ``pushpose table1`` command that reruns these rows (workers do not change
    results)."""
    parts = ["pushpose", "table1", "--out", str(out), "--seed", str(seed)]
    if counts != default_counts():
        parts += [f"--tests {row}={n}" for row, n in counts.items()]
    return " ".join(parts)


def _fmt(value: float, spec: str, unit: str = "") -> str:
    return (
        "–" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:{spec}}{unit}"
    )


def _markdown(
    table: pd.DataFrame, wall: float, seed: int, reasons: dict[str, Counter], commit: str, command: str
) -> str:
    from pushpose.analytic.generators import REASONS

    lines = [
        "# Table 1, reproduced",
        "",
        f"Seed {seed}; whole run {wall:.1f} s of wall time. Commit `{commit}`; command `{command}`.",
        "",
        "Success: a unique pose equal to the true one (0.5 mm, 0.5 deg, up to the object's "
        "symmetry) from u at t = 0, T/2 and T. Outcomes: *ambiguous* (several poses fit, the true "
        "one among them), *not found* (the true pose is not among them, or no pose fits), "
        "*numerical* (a push or the sensing failed).",
        "",
        "How the data were made: rows named by their type alone (setting *paper*) are noise-free "
        "and inverted by the same model and solver (rtol 1e-8) that made them, at a consistency "
        f"tolerance of {TOLERANCE_DEG:g} deg ({TOLERANCE_LINE_M:g} m for the line finger). Rows "
        "`TYPE+rtol1e-12` sense the same draws from data integrated at rtol 1e-12 (atol 1e-14), "
        "at the sensing's default tolerance; rows `+noise` add Gaussian noise of the given standard "
        "deviation to every sensed contact (u0, u(T/2), u(T)), sensed at the default tolerance or, "
        "in rows ending `-tolXdeg`, at 3 sigma; the noisy rows run fewer tests than the paper's "
        "(see *tests*). Angular noise does not apply to the line finger (it senses a position), so "
        "line-ellipse has no noisy rows.",
        "",
        "| type | setting | data rtol | tolerance | noise σ | tests | draws | rejected | successes "
        "| ratio | time/test | ambiguous | not found | numerical "
        "| paper tests | paper successes | paper ratio | paper time/test |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in table.iterrows():
        lines.append(
            f"| {r['type']} | {r['setting']} | {r['data_rtol']:g} | {r['tolerance']:g} {r['tolerance_unit']} "
            f"| {r['noise_sigma_deg']:g} deg | {r['tests']} | {r['draws']} | {r['rejected']} "
            f"| {r['successes']} | {_fmt(100 * r['success_ratio'], '.1f', ' %')} "
            f"| {_fmt(r['time_per_test_s'], '.3f', ' s')} | {r['ambiguous']} | {r['not_found']} "
            f"| {r['numerical']} "
            f"| {_fmt(r['paper_tests'], '.0f')} | {_fmt(r['paper_successes'], '.0f')} "
            f"| {_fmt(100 * r['paper_success_ratio'], '.1f', ' %')} "
            f"| {_fmt(r['paper_time_per_test_s'] / 60, '.2f', ' min')} |"
        )
    lines += [
        "",
        "## How the tests were drawn",
        "",
        "Each test redraws until its push keeps contact to the end (the sensor must feel contact "
        "at every sample time); *draws* counts every draw made, *rejected* the ones not used. "
        "A row under another setting senses the same draws as its type's paper row. The initial "
        "contact u0 on an ellipse finger is drawn where the finger's normal is within 50 deg of the "
        "motion (a restriction of its distribution, not counted as rejections).",
        "",
    ]
    kinds = sorted(reasons, key=lambda row: list(reasons).index(row))
    keys = sorted({k for row in kinds for k in reasons[row]})
    if keys:
        lines += [
            "| row | " + " | ".join(keys) + " |",
            "|---|" + "---|" * len(keys),
        ]
        for row in kinds:
            lines.append(f"| {row} | " + " | ".join(str(reasons[row].get(k, 0)) for k in keys) + " |")
        lines += ["", "Reasons:", ""]
        for k in keys:
            base, _, sub = k.partition(":")
            lines.append(f"- `{k}`: {REASONS.get(base, base)}" + (f" ({sub})" if sub else ""))
    else:
        lines.append("No draw was rejected.")
    lines += [
        "",
        "The paper's times are per test on a Sparcstation 20 (its frictional row: 65 h for 105 tests).",
        "",
    ]
    return "\n".join(lines)


def run_table1(
    out: str | Path,
    *,
    seed: int = 0,
    counts: dict[str, int] | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    chunk: int = 10,
    progress: bool = True,
) -> pd.DataFrame:
    """Run (or resume) every row (default: :func:`default_counts`); write table1.csv,
    table1.json and table1.md into ``out``.

    The tests run through :func:`pushpose.jobs.run_jobs` (``chunk`` tests per task):
    ``workers`` local processes (default one per core) or the Dask cluster at
    ``scheduler``."""
    counts = counts or default_counts()
    for row in counts:
        parse_row(row)
    commit = checkout_commit(Path(__file__).resolve().parent)  # before anything can change it
    out = output_folder(out, "results")
    jobs = {
        (row, i): Job(
            record_key(row, seed, i),
            run_test,
            (row, seed, i),
            out / "results" / f"{row}-seed{seed}.jsonl",
            label=f"{row}[{i}]",
        )
        for row, n in counts.items()
        for i in range(n)
    }
    t0 = time.perf_counter()
    stats = run_jobs(
        jobs.values(),
        JsonLines(),
        workers=workers,
        scheduler=scheduler,
        chunk=chunk,
        progress=progress,
        desc="table1",
        unit="test",
    )
    results: dict[str, dict[int, dict[str, Any]]] = {row: {} for row in counts}
    for (row, i), job in jobs.items():
        results[row][i] = stats.results[job.key]
    wall = time.perf_counter() - t0
    table = summarise(results, counts)
    reasons = rejection_reasons(results, counts)
    command = _command(out, seed, counts)
    summary = {
        "seed": seed,
        "commit": commit,
        "command": command,
        "wall_s": wall,
        "rows": json.loads(table.to_json(orient="records")),
        "rejection_reasons": {row: dict(sorted(c.items())) for row, c in reasons.items()},
    }
    atomic_write_text(out / "table1.csv", table.to_csv(index=False))
    atomic_write_text(out / "table1.json", json.dumps(summary, indent=1) + "\n")
    atomic_write_text(out / "table1.md", _markdown(table, wall, seed, reasons, commit, command))
    return table
