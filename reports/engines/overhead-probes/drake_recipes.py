"""Every Drake scorecard recipe's overhead on the given probes (each at the probes' s0):
push CPU time (minimum of 2, after a warm push) / (steps x raw step, minimum of 2).

Run: .venv/bin/python reports/engines/overhead-probes/drake_recipes.py SCENARIO... > OUT.txt
"""

import os
import sys
import time

from pushpose.registry import get_backend
from pushpose.studies.scorecard import overhead_probe, recipes_for

cls = get_backend("drake")
print(f"# drake_recipes.py {' '.join(sys.argv[1:])}; load average {os.getloadavg()}")
for name in sys.argv[1:]:
    sc = overhead_probe(name, 0.05)
    for r in recipes_for("drake"):
        st = dict(r.settings)
        sim = cls(**st)
        tr = sim._simulate(sc, sim.settings_for(sc))
        c = 1e9
        for _ in range(2):
            t0 = time.process_time()
            tr = sim._simulate(sc, sim.settings_for(sc))
            c = min(c, time.process_time() - t0)
        raw = min(cls.raw_step_seconds(sc, **st) for _ in range(2))
        print(
            name,
            r.name,
            f"push {c:.3f} s, replay raw {raw * 1e6:.1f} us x {tr.meta['steps']}",
            f"-> {c / (raw * tr.meta['steps']):.2f}",
            flush=True,
        )
