"""Paired push/raw timing in one process: ovh.py ENGINE RECIPE PROBE [REPS]
Prints one JSON line: push cpu (each run), raw step (each run), steps, overhead of minima and medians."""

import json
import os
import statistics
import sys
import time

from pushpose.registry import get_backend
from pushpose.studies.scorecard import overhead_probe, recipes_for

eng, rec, probe = sys.argv[1:4]
reps = int(sys.argv[4]) if len(sys.argv) > 4 else 5
sc = overhead_probe(probe, 0.05)
r = next(x for x in recipes_for(eng) if x.name == rec)
cls = get_backend(eng)
settings = dict(r.settings)
sim = cls(**settings)
st = sim.settings_for(sc)
sim._simulate(sc, st)
pushes, raws = [], []
for _ in range(reps):
    c0 = time.process_time()
    tr = sim._simulate(sc, st)
    pushes.append(time.process_time() - c0)
    raws.append(float(cls.raw_step_seconds(sc, **settings)))
steps = tr.meta["steps"]
out = dict(
    engine=eng,
    recipe=rec,
    probe=probe,
    steps=steps,
    push=pushes,
    raw=raws,
    ovh_min=min(pushes) / (steps * min(raws)),
    ovh_med=statistics.median(pushes) / (steps * statistics.median(raws)),
    load=os.getloadavg()[0],
    exe=sys.executable,
)
print(json.dumps(out))
