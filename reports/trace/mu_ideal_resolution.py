"""Exploratory check beside ``trace_study --part mu`` (not part of the study): the traces of
``reports/trace/mu.csv`` where the ideal observer (s0 every 0.2 mm) is unique-and-right and
the trace sensing is ambiguous, sensed again (their candidates: s0, mu, 2 delta log L
against the best) and re-observed by the ideal observer at s0 every 0.2 mm and every
0.05 mm (mu every 0.01 both). Run from the repository root:

    .venv/bin/python reports/trace/mu_ideal_resolution.py > reports/trace/mu_ideal_resolution.txt
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import pandas as pd

from pushpose.analytic.model import build_model
from pushpose.analytic.trace import param_tables, sense_trace_joint
from pushpose.studies.trace_study import IdealObserverJoint, _load, analytic_trace, noisy, output_times

tri = _load("figure5-triangle")
base = replace(tri, sweep=None)
times = output_times(base)
tables = param_tables(base, "plane.mu", 0.2, 0.4)
d = pd.read_csv("reports/trace/mu.csv")
cases = d[(d["ideal_outcome"] == "success") & (d["trace_outcome"] == "ambiguous")]
traces = []
for r in cases.itertuples():
    m = build_model(base.replace_value("plane.mu", r.mu))
    (tr,) = analytic_trace(m, [r.s0], times)
    u = noisy(tr.u, r.sigma_deg, 0, "mu", f"{r.s0:.9f}", f"{r.mu:.9f}", r.rep)
    traces.append((r, tr, u))
    res = sense_trace_joint(base, tr.t, u, sigma=r.sigma_deg, estimate=["mu=0.2:0.4"], tables=tables)
    best = res.candidates[0].log_likelihood
    print(f"sigma={r.sigma_deg:g} s0={r.s0:.6f} mu={r.mu:.3f} rep={r.rep}: trace {res.status}")
    for c in res.candidates:
        print(
            f"    s0={c.s0:.5f} mu={c.extra['mu']:.3f} +- {c.extra['mu_std']:.3f} "
            f"s0_std={1e3 * c.s0_std:.3f} mm 2dlogL={2 * (best - c.log_likelihood):.2f}"
        )
t0 = time.perf_counter()
for spacing in (2e-4, 5e-5):
    ideal = IdealObserverJoint(
        base, "plane.mu", np.round(np.arange(0.2, 0.4 + 1e-9, 0.01), 10), times, spacing=spacing
    )
    for r, _tr, u in traces:
        obs = ideal.observe(u, r.sigma_deg)
        print(
            f"ideal s0 every {1e3 * spacing:g} mm: sigma={r.sigma_deg:g} s0={r.s0:.6f} rep={r.rep}: "
            f"{obs['status']}, {len(obs['candidates'])} candidates, mu {obs['p']}"
        )
print(f"wall {time.perf_counter() - t0:.0f} s for the ideal observers")
