"""max |du| (and |dtheta_end|, CPU s) of single sweep samples against the analytic model.

Run: .venv/bin/python reports/engines/measure_single_samples.py ENGINE CASES RECIPES
  CASES: JSON list of [sweep name, sample index]; RECIPES: JSON object label -> settings.
"""

import json
import sys
import time

from pushpose.registry import make_backend
from pushpose.scenario import load_scenario
from pushpose.studies.compare import agreement

engine = sys.argv[1]
cases = json.loads(sys.argv[2])
recipes = json.loads(sys.argv[3])
for name, idx in cases:
    sc = load_scenario(f"scenarios/{name}.toml")
    one = [x for _, x in sc.samples()][idx]
    ref = make_backend("analytic").run(one).to_dataframe()
    for lab, kw in recipes.items():
        t0 = time.process_time()
        try:
            tr = make_backend(engine, **kw).run(one)
            a = agreement(ref, tr.to_dataframe())
            print(
                f"{name}[{idx}] {lab}: u_max {a['u_max_deg']:.4f} theta_end {a['theta_end_deg']:.4f} "
                f"cpu {time.process_time() - t0:.2f}s N={tr.meta.get('support_points')} "
                f"steps={tr.meta.get('steps')}",
                flush=True,
            )
        except Exception as e:
            print(f"{name}[{idx}] {lab}: FAILED {type(e).__name__}: {e}", flush=True)
