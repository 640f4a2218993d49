"""Worst max |du| per sweep and recipe over the sweep's non-sensitive samples at defaults.

The samples (and their sensitivity) are those of reports/engines/best-recipes/defaults-
metrics.csv; TOP = k takes the k worst there, 0 every one.

Run: .venv/bin/python reports/engines/measure_recipe_variants.py ENGINE SWEEP[,SWEEP] RECIPES [TOP]
  RECIPES: JSON object label -> settings.
"""

import json
import sys
import time

import pandas as pd

from pushpose.registry import make_backend
from pushpose.scenario import load_scenario
from pushpose.studies.compare import agreement

engine, sweeps, recipes = sys.argv[1], sys.argv[2].split(","), json.loads(sys.argv[3])
top = (
    int(sys.argv[4]) if len(sys.argv) > 4 else 0
)  # 0: every non-sensitive sample; k: the k worst at defaults
m = pd.read_csv("reports/engines/best-recipes/defaults-metrics.csv")
m = m[(m.backend == engine) & (m.status == "ok") & (~m.sensitive.astype(bool))]
for name in sweeps:
    g = m[m.scenario == name].sort_values("u_max_deg", ascending=False)
    idx = list(g["sample"])[: top or None]
    sc = load_scenario(f"scenarios/{name}.toml")
    samples = [x for _, x in sc.samples()]
    refs = {i: make_backend("analytic").run(samples[i]).to_dataframe() for i in idx}
    for lab, kw in recipes.items():
        res = []
        t0 = time.process_time()
        fails = []
        for i in idx:
            try:
                tr = make_backend(engine, **kw).run(samples[i])
                res.append((agreement(refs[i], tr.to_dataframe())["u_max_deg"], i))
            except Exception as e:
                fails.append((i, type(e).__name__))
        w = max(res) if res else (float("nan"), -1)
        print(
            f"{name} {lab}: worst {w[0]:.4f} at [{w[1]}] over {len(res)} samples; "
            f"cpu/push {(time.process_time() - t0) / max(1, len(idx)):.2f}s; failed {fails}",
            flush=True,
        )
