"""Where `mu_bullet@best.csv`'s trace sensing and ideal observer differ, and Bullet best
against Bullet default on the same starts, drawn mu and noise draws.

Reads `mu_bullet@best.csv` and `mu_drake_bullet.csv` (the Bullet rows), and the push cache
of the run (argument: the cache directory; the pushes are recomputed if absent). For the
start whose trace sensing says `none` it prints the engine trace against the analytic model
at the true (s0, mu), the joint trace sensing's result fields, and an independent
direct-push scan of the exact chi^2 (s0 within 4 mm of the truth every 0.1 mm, mu every
0.02 in [0.2, 0.4]) against the sensing's chi^2 limit.

Run: .venv/bin/python reports/trace/mu_bullet_best_none.py CACHE > reports/trace/mu_bullet_best_none.txt
"""

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from pushpose.analytic.trace import param_tables, sense_trace_joint
from pushpose.studies.trace_study import _load, build_model, engine_trace, noisy, push_many

HERE = Path(__file__).parent


def main(cache: Path) -> None:
    """Print the comparison (degrees, metres)."""
    pd.set_option("display.width", 200)
    d = pd.read_csv(HERE / "mu_bullet@best.csv")
    b = pd.read_csv(HERE / "mu_drake_bullet.csv")
    b = b[b.backend == "bullet"]
    cols = ["s0", "mu", "sigma_deg", "rep", "trace_outcome", "ideal_outcome", "trace_s0", "ideal_s0"]
    cols += ["ideal_mu", "trace_ll", "ideal_ll"]
    print("Rows where the trace sensing's outcome differs from the ideal observer's:")
    print(d[d.trace_outcome != d.ideal_outcome][cols].to_string(index=False))
    m = d.merge(b, on=["s0", "sigma_deg", "rep"], suffixes=("_best", "_default"))
    print(f"\npaired rows: {len(m)}; largest drawn-mu difference {np.abs(m.mu_best - m.mu_default).max():g}")
    for w in ("trace", "ideal"):
        print(f"\n{w} outcome, Bullet default (rows) against Bullet best (columns):")
        print(pd.crosstab(m[f"{w}_outcome_default"], m[f"{w}_outcome_best"]).to_string())

    tri = _load("figure5-triangle")
    base = replace(tri, sweep=None)
    vals = [v for v, _ in tri.samples()]
    vals = [vals[i] for i in np.round(np.linspace(0, len(vals) - 1, 30)).astype(int)]
    mus = np.random.default_rng(0).uniform(0.2, 0.4, 30)
    tables = param_tables(base, "plane.mu", 0.2, 0.4)
    for s0_row in sorted(set(d[d.trace_outcome == "none"].s0)):
        i = int(np.argmin(np.abs(np.array(vals) - s0_row)))
        s0, mu = vals[i], float(mus[i])
        tr = engine_trace(
            base.replace_value("plane.mu", mu).replace_value("start.s0", float(s0)), "bullet@best", cache
        )
        tt = np.concatenate([[0.0], tr.t])
        ut = np.degrees(
            push_many(build_model(base.replace_value("plane.mu", mu)), np.array([s0]), tt).u[0, 1:]
        )
        fin = np.isfinite(ut)
        print(
            f"\nstart s0 = {s0:.6f} m, true mu = {mu:.4f}: "
            f"Bullet best trace {len(tr.t)} readings to t = {tr.t[-1]:g} s"
        )
        print(
            f"  analytic model at the truth predicts {fin.sum()} of them (contact lost before the rest); "
            f"over those, model - engine RMS {np.sqrt(np.mean((ut[fin] - tr.u[fin]) ** 2)):.3f} deg, "
            f"largest {np.max(np.abs(ut[fin] - tr.u[fin])):.3f} deg"
        )
        ss = np.arange(s0 - 0.004, s0 + 0.004 + 1e-12, 0.0001)
        grid = np.round(np.arange(0.2, 0.4 + 1e-9, 0.02), 10)
        U = {
            mm: np.degrees(push_many(build_model(base.replace_value("plane.mu", float(mm))), ss, tt).u[:, 1:])
            for mm in grid
        }
        for sig in (0.5, 1.0):
            for rep in (0, 1):
                u = noisy(tr.u, sig, 0, "mu", "bullet", f"{s0:.9f}", f"{mu:.9f}", rep)
                res = sense_trace_joint(base, tr.t, u, sigma=sig, estimate=["mu=0.2:0.4"], tables=tables)
                best = (np.inf, np.nan, np.nan)
                for mm, Um in U.items():
                    c = np.sum((Um - u) ** 2, axis=1) / sig**2
                    c[~np.isfinite(c)] = np.inf
                    k = int(np.argmin(c))
                    if c[k] < best[0]:
                        best = (float(c[k]), float(ss[k]), float(mm))
                print(
                    f"  sigma {sig:g} rep {rep}: sense_trace_joint status {res.status}, chi2 {res.chi2}, "
                    f"chi2 limit {res.chi2_limit:.1f}, table optima {res.optima}, exact pushes {res.pushes}; "
                    f"direct-push scan: smallest chi2 {best[0]:.1f} "
                    f"at s0 = {best[1]:.5f} m, mu = {best[2]:.2f}"
                )


if __name__ == "__main__":
    main(Path(sys.argv[1]))
