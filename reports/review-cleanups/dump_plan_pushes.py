"""Dump an engine's pushes whose step plan is not the plain one, to a pickle for compare_pushes.py.

The cases the step plan (``PushRun.plan_steps``) treats differently: an output interval that
is not a whole number of steps (dt 1.5 ms on the 10 ms grid: 7 steps of 1.43 ms), an output
dt that does not divide the duration (30 ms: a last interval of 10 ms), an output grid of
one interval, and the bundled Figure 5 triangle, ellipse and finger-friction pushes at
s0 = 0.05 m with the backend's defaults.

Usage: python reports/review-cleanups/dump_plan_pushes.py OUT.pkl [ENGINE]   (default mujoco)
"""

import dataclasses
import pickle
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "engines" / "mujoco-glue"))
from dump_pushes import dump

from pushpose.registry import get_backend
from pushpose.scenario import load_scenario
from pushpose.scenarios import bundled_path

#: (label, bundled scenario, s0 m, output dt s or None for the file's, settings)
CASES = (
    ("triangle", "figure5-triangle", 0.05, None, {}),
    ("ellipse", "disc-ellipse", 0.05, None, {}),
    ("finger-friction", "figure5-triangle-finger-friction", 0.05, None, {}),
    ("triangle-dt1.5ms", "figure5-triangle", 0.05, None, {"dt": 0.0015}),
    ("friction-dt1.5ms", "figure5-triangle-finger-friction", 0.02, None, {"dt": 0.0015}),
    ("ellipse-out30ms-dt1.5ms", "disc-ellipse", 0.05, 0.03, {"dt": 0.0015}),
    ("triangle-out70ms", "figure5-triangle", 0.03, 0.07, {}),
    ("triangle-one-interval", "figure5-triangle", 0.05, 1.0, {"dt": 0.004}),
)


def main() -> None:
    out = {}
    cls = get_backend(sys.argv[2] if len(sys.argv) > 2 else "mujoco")
    for label, name, s0, out_dt, settings in CASES:
        sc = load_scenario(bundled_path(f"{name}.toml"))
        sc = dataclasses.replace(sc, sweep=None).replace_value("start.s0", s0)
        if out_dt is not None:
            sc = sc.replace_value("output.dt", out_dt)
        sim = cls(**settings)
        try:
            out[(label, 0, "plan")] = dump(sim._simulate(sc, sim.settings_for(sc)))
        except Exception as exc:
            out[(label, 0, "plan")] = {"error": f"{type(exc).__name__}: {exc}"}
    with open(sys.argv[1], "wb") as f:
        pickle.dump(out, f)
    print(len(out), "pushes")


if __name__ == "__main__":
    main()
