"""Fill the push cache of `trace_study --part mu --backend bullet@best --samples 30` in
reverse sample order, calling the study's own engine_trace with the same samples (the
lines of run_mu_study that build them, copied), so the cache keys are the study's.

Run beside the study (niced; at most one such second process):
`nice -n 10 .venv/bin/python reports/trace/mu_fill_cache.py CACHE` with the study's `--cache CACHE`.
"""

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from pushpose.studies.trace_study import FRICTION_STUDIES, _load, engine_trace

samples, backend, cache = 30, "bullet@best", Path(sys.argv[1])
scen, key, (lo, hi), _, _, _, _ = FRICTION_STUDIES["mu"]
tri = _load(scen)
base = replace(tri, sweep=None)
values = [v for v, _ in tri.samples()]
values = [values[i] for i in np.round(np.linspace(0, len(values) - 1, samples)).astype(int)]
mus = np.random.default_rng(0).uniform(lo, hi, len(values))
for i in reversed(range(len(values))):
    s0, mu = values[i], mus[i]
    sc = base.replace_value(key, float(mu)).replace_value("start.s0", float(s0))
    tr = engine_trace(sc, backend, cache)
    print(i, f"{s0:.6f}", f"{mu:.4f}", tr.status, len(tr.t), flush=True)
