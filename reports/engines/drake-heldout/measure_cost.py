"""What the nearest-feature polygon wall costs, on the scorecard's overhead probe (the
Figure 5 triangle at s0 = 0.05 m, ``studies.convergence.figure5_scenario``).

* ``place_s``: CPU time (s) of one ``_Stepper.place_tangent`` on the polygon with the box
  already in place (the nearest-feature search and the pose check, no ``ChangeShape``),
  mean over ``CALLS`` calls at the push's start;
* per recipe (``walls = "tangent"``, the default, and ``"boxes"``, the per-edge boxes it
  replaces): the push's CPU time (s, ``_simulate``), its steps, the raw step CPU time (s) of
  Drake's own ``Simulator`` on the same model (``raw_step_seconds``) and the overhead
  (push CPU / (steps x raw step)), as the scorecard's ``_overhead`` computes it; each the
  minimum of ``REPEATS`` runs, the recipes interleaved (the machine is shared: compare within
  this file only).

Run: .venv/bin/python reports/engines/drake-heldout/measure_cost.py OUT.json
"""

from __future__ import annotations

import json
import os
import sys
import time

import pushpose
from pushpose.engines.drake.backend import DrakeSimulator, _Stepper, model_for, set_pose
from pushpose.geometry import initial_pose, make_finger
from pushpose.studies.convergence import figure5_scenario

CALLS = 2000
REPEATS = 3


def place_seconds(sc: pushpose.Scenario) -> float:
    sim = pushpose.make_backend("drake")
    pm, obj = model_for(sc, sim.settings_for(sc))
    st = _Stepper(pm)
    finger = make_finger(sc.finger)
    x = st.qv()
    set_pose(pm, x, initial_pose(finger, obj, sc.start.s0, float(finger.u_internal(sc.start.u0))))
    st.set_qv(x)
    st.place_tangent()
    best = float("inf")
    for _ in range(REPEATS):
        start = time.process_time()
        for _ in range(CALLS):
            st.place_tangent()
        best = min(best, (time.process_time() - start) / CALLS)
    return best


def main(argv: list[str]) -> int:
    sc = figure5_scenario().replace_value("start.s0", 0.05)
    out = {"command": " ".join([".venv/bin/python", sys.argv[0], *argv]), "place_s": place_seconds(sc)}
    runs: dict[str, list] = {"tangent": [], "boxes": []}
    for _ in range(REPEATS):
        for walls in runs:
            sim = DrakeSimulator(walls=walls)
            cpu0 = time.process_time()
            traj = sim._simulate(sc, sim.settings_for(sc))
            cpu = time.process_time() - cpu0
            raw = DrakeSimulator.raw_step_seconds(sc, walls=walls)
            runs[walls].append((cpu, int(traj.meta["steps"]), raw))
    for walls, rs in runs.items():
        cpu = min(r[0] for r in rs)
        raw = min(r[2] for r in rs)
        steps = rs[0][1]
        out[walls] = {"cpu_s": cpu, "steps": steps, "raw_step_s": raw, "overhead": cpu / (steps * raw)}
    print(json.dumps(out, indent=1))
    tmp = argv[0] + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(out, fh, indent=1)
    os.replace(tmp, argv[0])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
