"""How close pymunk's naive recipe's overhead is to 1: push CPU per step and raw step CPU,
4 alternated repeats each, on both probes (each at the probes' s0).

Run: .venv/bin/python reports/engines/overhead-probes/pymunk_naive_noise.py > OUT.txt
"""

import os
import time

from pushpose.registry import get_backend
from pushpose.studies.scorecard import OVERHEAD_PROBES, overhead_probe, recipes_for

cls = get_backend("pymunk")
r = next(x for x in recipes_for("pymunk") if x.name == "naive")
settings = dict(r.settings)
print(f"# pymunk_naive_noise.py; naive = {settings}; load average {os.getloadavg()}")
for _, name, s0 in OVERHEAD_PROBES:
    sc = overhead_probe(name, s0)
    sim = cls(**settings)
    pushes, raws = [], []
    for _ in range(4):
        t0 = time.process_time()
        tr = sim._simulate(sc, sim.settings_for(sc))
        pushes.append(time.process_time() - t0)
        raws.append(cls.raw_step_seconds(sc, **settings))
    n = tr.meta["steps"]
    per = [p / n for p in pushes]
    print(
        f"{name}: push per step {[round(p * 1e6, 1) for p in per]} us, "
        f"raw {[round(x * 1e6, 1) for x in raws]} us"
    )
    print(
        f"  overhead of the minima {min(per) / min(raws):.3f}, "
        f"of the medians {sorted(per)[1] / sorted(raws)[1]:.3f}"
    )
