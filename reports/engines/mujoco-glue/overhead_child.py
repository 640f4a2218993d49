"""One side of the paired benchmark: the scorecard's own _overhead on both probes x 3 recipes; prints JSON."""

import json
import os

from pushpose.studies.scorecard import _overhead, overhead_probe, recipes_for

probes = [("figure5-triangle", 0.05), ("disc-ellipse", 0.05)]
out = {"load": os.getloadavg()[0]}
for r in recipes_for("mujoco"):
    for name, s0 in probes:
        o = _overhead(r, overhead_probe(name, s0))
        out[f"{r.name}/{name}"] = {k: o.get(k) for k in ("cpu_s", "raw_step_s", "steps", "overhead", "runs")}
out["load_end"] = os.getloadavg()[0]
print(json.dumps(out))
