"""``pushpose table1``: the paper's Table 1, rerun at scale through Dask.

Each test draws a random object, finger and push (:mod:`pushpose.analytic.generators`),
records u at the initial, an intermediate (T/2) and the final time (T), and senses the
initial pose from them with the analytic model. A test succeeds when sensing returns a
unique pose equal to the true one within 0.5 mm and 0.5 deg (up to the object's
symmetry). Failures are classified: ``ambiguous`` (several poses fit, the true one among
them), ``not_found`` (the true pose is not among the candidates) and ``numerical`` (a
push or the sensing failed).

Results are appended, one JSON line per test, to ``OUT/results/ROW.jsonl`` as they finish
(flushed and fsynced), so a killed run resumes where it stopped; seeds depend only on
(seed, row, index), so resumed and uninterrupted runs agree.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from pushpose.atomic import atomic_write_text, output_folder
from pushpose.errors import ScenarioError

__all__ = ["TOLERANCE_DEG", "TOLERANCE_LINE_M", "run_table1", "run_tests"]

#: Consistency tolerance for the noise-free simulated contacts, deg (m for a line finger):
#: ten times the analytic model's default accuracy bound of 1e-4 deg, far above its measured
#: 1e-7 deg error, so a true pose is never rejected for numerical noise.
TOLERANCE_DEG = 1e-3
TOLERANCE_LINE_M = 1e-5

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
]


def run_tests(row: str, seed: int, indices: Sequence[int]) -> list[dict[str, Any]]:
    """Run tests ``indices`` of ``row`` (in a worker); one result dict per test."""
    import numpy as np

    from pushpose.analytic.generators import draw_scenario, rng_for
    from pushpose.analytic.model import build_model
    from pushpose.analytic.sensing import Candidate, same_pose, sense_model
    from pushpose.analytic.solve import solve_push
    from pushpose.errors import BackendError

    out = []
    for i in indices:
        t0 = time.perf_counter()
        rec: dict[str, Any] = {"row": row, "index": int(i)}
        try:
            sc = draw_scenario(row, rng_for(seed, row, int(i)))
            model = build_model(sc)
            T = sc.duration
            sol = solve_push(model, t_grid=np.array([0.0, T / 2, T]))
            contacts = [(T / 2, float(sol.Y[1, 6])), (T, float(sol.Y[2, 6]))]
            t_sense = time.perf_counter()
            tol = TOLERANCE_LINE_M if model.finger.kind == "line" else math.radians(TOLERANCE_DEG)
            res = sense_model(model, contacts, tolerance=tol)
            rec["sense_time_s"] = time.perf_counter() - t_sense
            x, y, th = model.pose0
            truth = Candidate(sc.start.s0, float(x), float(y), math.degrees(th), (0.0,))
            found = any(same_pose(c, truth, model) for c in res.candidates)
            if res.status == "unique" and found:
                outcome = "success"
            elif found:
                outcome = "ambiguous"
            else:
                outcome = "not_found"
            rec.update(
                outcome=outcome,
                status=res.status,
                candidates=len(res.candidates),
                roots=len(res.roots),
                pushes=res.pushes,
                s0=sc.start.s0,
                perimeter=model.shape.perimeter,
            )
        except (BackendError, ValueError, RuntimeError, ScenarioError) as exc:
            rec.update(outcome="numerical", error=f"{type(exc).__name__}: {exc}")
        rec["time_s"] = time.perf_counter() - t0
        out.append(rec)
    return out


def _read_done(path: Path) -> dict[int, dict[str, Any]]:
    done: dict[int, dict[str, Any]] = {}
    if not path.exists():
        return done
    for line in path.read_text().splitlines():
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            continue  # a line cut by a kill: that test is run again
        done[int(rec["index"])] = rec
    return done


def _append(path: Path, records: list[dict[str, Any]]) -> None:
    """Append one JSON line per record, flushed and fsynced; a line cut by an earlier kill
    is first ended, so it stays alone (and unread) instead of corrupting the next record."""
    cut = False
    if path.exists() and path.stat().st_size > 0:
        with path.open("rb") as fh:
            fh.seek(-1, os.SEEK_END)
            cut = fh.read(1) != b"\n"
    with path.open("a", encoding="utf-8") as fh:
        if cut:
            fh.write("\n")
        for rec in records:
            fh.write(json.dumps(rec) + "\n")
        fh.flush()
        os.fsync(fh.fileno())


def summarise(results: dict[str, dict[int, dict[str, Any]]], counts: dict[str, int]) -> pd.DataFrame:
    """The table1.csv rows: ours beside the paper's."""
    from pushpose.analytic.generators import ROWS

    rows = []
    for row, n in counts.items():
        recs = [results[row][i] for i in range(n) if i in results[row]]
        outcomes = pd.Series([r["outcome"] for r in recs], dtype=object)
        _, _, _, p_tests, p_succ, p_min = ROWS[row]
        ok = int((outcomes == "success").sum())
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
                "paper_tests": p_tests,
                "paper_successes": p_succ,
                "paper_success_ratio": p_succ / p_tests,
                "paper_time_per_test_s": p_min * 60 if p_min is not None else math.nan,
            }
        )
    return pd.DataFrame(rows, columns=CSV_COLUMNS)


def _markdown(table: pd.DataFrame, wall: float, seed: int) -> str:
    lines = [
        "# Table 1, reproduced",
        "",
        f"Seed {seed}; whole run {wall:.1f} s of wall time. Success: a unique pose equal to the true one "
        "(0.5 mm, 0.5 deg, up to the object's symmetry) from u at t = 0, T/2 and T.",
        "",
        "| type | tests | successes | ratio | time/test | ambiguous | not found | numerical "
        "| paper tests | paper successes | paper ratio | paper time/test |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in table.iterrows():
        lines.append(
            f"| {r['type']} | {r['tests']} | {r['successes']} | {100 * r['success_ratio']:.1f} % "
            f"| {r['time_per_test_s']:.3f} s | {r['ambiguous']} | {r['not_found']} | {r['numerical']} "
            f"| {r['paper_tests']} | {r['paper_successes']} | {100 * r['paper_success_ratio']:.1f} % "
            f"| {r['paper_time_per_test_s'] / 60:.2f} min |"
        )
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
    """Run (or resume) every row; write table1.csv and table1.md into ``out``."""
    from dask.distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

    from pushpose.analytic.generators import ROWS

    counts = counts or {row: spec[3] for row, spec in ROWS.items()}
    for row in counts:
        if row not in ROWS:
            raise ScenarioError(f"unknown Table 1 row '{row}' (known: {', '.join(ROWS)})", key="--rows")
    out = output_folder(out, "results")
    paths = {row: out / "results" / f"{row}-seed{seed}.jsonl" for row in counts}
    results = {row: _read_done(paths[row]) for row in counts}
    todo = [(row, i) for row, n in counts.items() for i in range(n) if i not in results[row]]
    t0 = time.perf_counter()
    if todo:
        cluster = None
        if scheduler:
            client = Client(scheduler)
        else:
            n = workers or os.cpu_count() or 1
            # ":0": the scheduler's HTTP server on a free port (None still binds Dask's 8787)
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0")
            client = Client(cluster)
        try:
            futures = []
            for row in counts:
                idx = [i for r, i in todo if r == row]
                for k in range(0, len(idx), chunk):
                    futures.append(client.submit(run_tests, row, seed, idx[k : k + chunk], pure=False))
            bar = tqdm(total=len(todo), desc="table1", unit="test", disable=not progress, file=sys.stderr)
            for fut in as_completed(futures):
                recs = fut.result()
                row = recs[0]["row"]
                _append(paths[row], recs)
                for r in recs:
                    results[row][r["index"]] = r
                bar.update(len(recs))
            bar.close()
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    wall = time.perf_counter() - t0
    table = summarise(results, counts)
    atomic_write_text(out / "table1.csv", table.to_csv(index=False))
    atomic_write_text(out / "table1.md", _markdown(table, wall, seed))
    return table
