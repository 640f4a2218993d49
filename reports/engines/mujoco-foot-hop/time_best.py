"""CPU per push of the old and new MuJoCo best recipes, alternated in one process.

The scorecard's probe (Figure 5 triangle, s0 = 0.05 m) and tripod-triangle sample 3, the
backend's ``_simulate``, the minimum of REPEATS runs of each recipe, taken in turn so both
see the same machine load. Run: .venv/bin/python reports/engines/mujoco-foot-hop/time_best.py 5
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from pushpose.registry import get_backend
from pushpose.scenario import load_scenario
from pushpose.studies.convergence import figure5_scenario

RECIPES = {
    "old best": {"support_points": 1024, "dt": 5e-4},
    "new best": {"support_points": 1024, "dt": 5e-4, "foot_mass_fraction": 0.01},
    "default": {},
    "default + light feet": {"foot_mass_fraction": 0.01},
}


def main() -> None:
    repeats = int(sys.argv[1])
    tripod = [s for _, s in load_scenario(Path("scenarios/tripod-triangle.toml")).samples()][3]
    probes = {"figure5 s0=0.05": figure5_scenario().replace_value("start.s0", 0.05), "tripod[3]": tripod}
    cls = get_backend("mujoco")
    print(f"load average {os.getloadavg()}")
    for pname, probe in probes.items():
        best = dict.fromkeys(RECIPES, float("inf"))
        for _ in range(repeats):
            for name, st in RECIPES.items():
                sim = cls(**st)
                c0 = time.process_time()
                sim._simulate(probe, sim.settings_for(probe))
                best[name] = min(best[name], time.process_time() - c0)
        print(pname + ": " + ", ".join(f"{k} {v:.3f} s" for k, v in best.items()))


if __name__ == "__main__":
    main()
