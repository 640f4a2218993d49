"""Push CPU time of the MuJoCo recipes with the engine code of another commit checked out.

Run with the old read-out, stepping and model files checked out over the current ones (the
raw step timer ``pushpose.engines.mujoco.timing`` kept current, so both commits' pushes are
divided by the same raw steps over the push's own steps):
  git show OLD:engines/mujoco/X.py > engines/mujoco/X.py  (backend, checks, model, readout,
  stepping; and engines/contact_rows.py), then
  .venv/bin/python reports/engines/measure_overhead_before.py REPEATS OUT.json
and restore the files with git checkout HEAD -- engines.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

from pushpose.engines.mujoco.timing import raw_step_seconds
from pushpose.registry import get_backend
from pushpose.studies.convergence import figure5_scenario


def main() -> None:
    repeats, out = int(sys.argv[1]), Path(sys.argv[2])
    probe = figure5_scenario().replace_value("start.s0", 0.05)
    diff = subprocess.run(["git", "diff", "--stat", "HEAD", "--", "engines"], capture_output=True, text=True)
    doc = {"command": " ".join(["python", *sys.argv]), "engines_diff_vs_HEAD": diff.stdout, "rows": []}
    doc["load_average"] = os.getloadavg()
    cls = get_backend("mujoco")
    for name, _role, settings, _doc in cls.scorecard_recipes:
        sim = cls(**settings)
        cpus = []
        for _ in range(repeats):
            cpu0 = time.process_time()
            traj = sim._simulate(probe, sim.settings_for(probe))
            cpus.append(time.process_time() - cpu0)
        steps = int(traj.meta["steps"])
        full = sim.settings_for(probe)
        raw = min(raw_step_seconds(probe, full) for _ in range(repeats))
        row = {"recipe": name, "settings": settings, "steps": steps, "cpu_push_s": min(cpus)}
        row.update(cpu_first_push_s=cpus[0], raw_step_s=raw, overhead=min(cpus) / (steps * raw))
        doc["rows"].append(row)
        print(json.dumps(row), flush=True)
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps(doc, indent=1))
    tmp.replace(out)


if __name__ == "__main__":
    main()
