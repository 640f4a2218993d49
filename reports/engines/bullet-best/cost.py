"""CPU cost of Bullet's best recipes (previous, 112 feet, 175 feet) on the scorecard's overhead probe.

The probe is the scorecard's (Figure 5 triangle, s0 = 0.05 m, a 1 s push); each recipe is
timed by :func:`pushpose.engines.timing.overhead` (push CPU time, steps, raw step time and
their ratio), once each, back to back in one process, so both see the same machine load.

Run: .venv/bin/python reports/engines/bullet-best/cost.py [NAME ...]
(NAME: a key of RECIPES with spaces as underscores; none: every recipe)
"""

from __future__ import annotations

import json
import os
import sys

from pushpose.engines.timing import overhead
from pushpose.studies.convergence import figure5_scenario

RECIPES = {
    "previous best": {"support_points": 343, "foot_mass": 1e-4},
    "new best": {"support_points": 112, "foot_mass": 3e-4, "dt": 5e-4},
    "k3 best": {"support_points": 175, "foot_mass": 3e-4, "dt": 2.5e-4},
}
wanted = {a.replace("_", " ") for a in sys.argv[1:]} or set(RECIPES)
if wanted - set(RECIPES):
    print(
        f"cost.py: unknown recipe {sorted(wanted - set(RECIPES))}; one of {sorted(RECIPES)}", file=sys.stderr
    )
    sys.exit(2)

probe = figure5_scenario().replace_value("start.s0", 0.05)
print("load average", os.getloadavg(), flush=True)
for name, settings in RECIPES.items():
    if name not in wanted:
        continue
    print(name, settings, json.dumps(overhead("bullet", probe, settings=settings)), flush=True)
print("load average", os.getloadavg(), flush=True)
