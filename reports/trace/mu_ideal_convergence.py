"""Resolution check of the joint ideal observer behind ``trace_study --part mu`` (run after
it, on its ``reports/trace/mu.csv``): a subset of the study's traces (every trace where the
trace sensing's outcome differs from the ideal observer's, and every fourth row of mu.csv;
the whole study would cost about 10 minutes of CPU more) is observed again by the
ideal observer at half its s0 spacing (0.1 mm instead of 0.2 mm; mu every 0.01 both, each
grid optimum refined by the continuous maximisation of the exact likelihood), and the
answers are compared with the study's: status, outcome (success / wrong / ambiguous and
whether the truth is among the candidates), best log-likelihood, best mu and s0. Run from
the repository root:

    .venv/bin/python reports/trace/mu_ideal_convergence.py > reports/trace/mu_ideal_convergence.txt
"""

from __future__ import annotations

import math
import subprocess
import time
from dataclasses import replace

import numpy as np
import pandas as pd

from pushpose.analytic.model import build_model
from pushpose.studies.trace_study import (
    IdealObserverJoint,
    _load,
    _outcome,
    analytic_trace,
    noisy,
    output_times,
)

SPACING = 1e-4

commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
t0 = time.perf_counter()
tri = _load("figure5-triangle")
base = replace(tri, sweep=None)
times = output_times(base)
d = pd.read_csv("reports/trace/mu.csv")
differ = d["trace_outcome"] != d["ideal_outcome"]
d = d[differ | (np.arange(len(d)) % 4 == 0)]
ideal = IdealObserverJoint(
    base, "plane.mu", np.round(np.arange(0.2, 0.4 + 1e-9, 0.01), 10), times, spacing=SPACING
)
rows = []
for r in d.itertuples():
    m = build_model(base.replace_value("plane.mu", r.mu))
    (tr,) = analytic_trace(m, [r.s0], times)
    u = noisy(tr.u, r.sigma_deg, 0, "mu", f"{r.s0:.9f}", f"{r.mu:.9f}", r.rep)
    x, y, th = build_model(base.replace_value("plane.mu", r.mu), s0=r.s0).pose0
    obs = ideal.observe(u, r.sigma_deg)
    outcome, found = _outcome(obs["status"], obs["candidates"], (float(x), float(y), math.degrees(th)), 1)
    rows.append(
        {
            "sigma_deg": r.sigma_deg,
            "outcome_02": r.ideal_outcome,
            "outcome_01": outcome,
            "found_02": r.ideal_true_found,
            "found_01": found,
            "dll": obs.get("ll_best", math.nan) - r.ideal_ll,
            "dmu": (obs["p"][0] if obs["p"] else math.nan) - r.ideal_mu,
            "ds0": (obs["s0"][0] if obs["s0"] else math.nan) - r.ideal_s0,
            "gain_01": obs["gain"],
        }
    )
c = pd.DataFrame(rows)
print(f"commit {commit}; ideal observer s0 every 0.2 mm (reports/trace/mu.csv) against 0.1 mm, refined both")
print(
    f"{len(d)} traces: {int(differ.sum())} where trace and ideal outcomes differ, "
    "or a row number divisible by 4"
)
for sigma, g in c.groupby("sigma_deg"):
    same = (g.outcome_02 == g.outcome_01) & ((g.outcome_02 != "ambiguous") | (g.found_02 == g.found_01))
    n02, n01 = int((g.outcome_02 == "success").sum()), int((g.outcome_01 == "success").sum())
    print(
        f"sigma {sigma:g} deg: {len(g)} traces, same outcome on {int(same.sum())}; "
        f"unique-and-right {n02} (0.2 mm) / {n01} (0.1 mm); "
        f"max |d log L_best| {np.nanmax(np.abs(g.dll)):.4f}, max |d mu| {np.nanmax(np.abs(g.dmu)):.4f}, "
        f"max |d s0| {1e3 * np.nanmax(np.abs(g.ds0)):.4f} mm; "
        f"largest refinement gain at 0.1 mm {g.gain_01.max():.2f}"
    )
    for q in g[~same].itertuples():
        print(
            f"    differs: {q.outcome_02} (found {q.found_02}) -> {q.outcome_01} (found {q.found_01}), "
            f"d log L {q.dll:.4f}"
        )
print(f"wall {time.perf_counter() - t0:.0f} s")
