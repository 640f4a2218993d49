"""Overhead of each scorecard recipe of some engines, as ``pushpose scorecard`` defines it.

The probe is the scorecard's (Figure 5 triangle, s0 = 0.05 m). The push is the backend's
``_simulate`` (CPU seconds, the minimum of REPEATS runs in one process, so the first push's
one-off costs (imports, numba, the model build that later pushes of a sweep reuse) drop out;
the first push is reported too); the raw step is the class's ``raw_step_seconds`` over the
push's own steps (minimum of REPEATS), and, for comparison, over its first 300 steps only
(the timer's previous default, whose early steps solve slower than the push's mean).

Run: .venv/bin/python reports/engines/measure_overhead_recipes.py ENGINE[,ENGINE] REPEATS OUT.json
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

from pushpose.registry import get_backend
from pushpose.studies.convergence import figure5_scenario


def main() -> None:
    engines, repeats, out = sys.argv[1].split(","), int(sys.argv[2]), Path(sys.argv[3])
    probe = figure5_scenario().replace_value("start.s0", 0.05)
    doc = {"command": " ".join(["python", *sys.argv]), "load_average": os.getloadavg(), "rows": []}
    for engine in engines:
        cls = get_backend(engine)
        for name, _role, settings, _doc in cls.scorecard_recipes:
            sim = cls(**settings)
            cpus = []
            for _ in range(repeats):
                cpu0 = time.process_time()
                traj = sim._simulate(probe, sim.settings_for(probe))
                cpus.append(time.process_time() - cpu0)
            steps = int(traj.meta["steps"])
            raw = min(cls.raw_step_seconds(probe, **settings) for _ in range(repeats))
            raw300 = min(cls.raw_step_seconds(probe, steps=300, **settings) for _ in range(repeats))
            row = {
                "engine": engine,
                "recipe": name,
                "settings": settings,
                "steps": steps,
                "cpu_push_s": min(cpus),
                "cpu_first_push_s": cpus[0],
                "raw_step_s": raw,
                "raw_step_first300_s": raw300,
                "overhead": min(cpus) / (steps * raw),
                "overhead_first_push": cpus[0] / (steps * raw),
                "overhead_vs_first300": min(cpus) / (steps * raw300),
            }
            doc["rows"].append(row)
            print(json.dumps(row), flush=True)
    doc["load_average_end"] = os.getloadavg()
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps(doc, indent=1))
    tmp.replace(out)


if __name__ == "__main__":
    main()
