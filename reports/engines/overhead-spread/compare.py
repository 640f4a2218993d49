"""The old and the new overhead figure of the same recipes, side by side, in one process.

For each ENGINE@RECIPE on both probes (Figure 5 triangle, disc-ellipse; s0 = 0.05 m) this
runs ``_overhead_old`` (a copy of the scorecard's method before the pairs: each side the
minimum of at least 2 runs and until 3 s of CPU, at most 10; the ratio of the two minima)
and then the scorecard's current ``_overhead`` (median of interleaved pair ratios), and
prints one JSON line per figure with the 1-min load before and after. Run it in two or more
separate processes and compare the figures between them:

    .venv/bin/python reports/engines/overhead-spread/compare.py TAG ENGINE@RECIPE... > F.jsonl
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Callable
from typing import Any

from pushpose.registry import get_backend
from pushpose.scenario import Scenario
from pushpose.studies.scorecard import ScoreRecipe, _overhead, overhead_probe, recipes_for


def _repeated_min_old(run: Callable[[], float]) -> tuple[float, int]:
    """The scorecard's ``_repeated_min`` at 48e3669: at least 2 runs, then until 3 s, at most 10."""
    times: list[float] = []
    while len(times) < 10 and (len(times) < 2 or sum(times) < 3.0):
        times.append(run())
    return min(times), len(times)


def _overhead_old(recipe: ScoreRecipe, scenario: Scenario) -> dict[str, Any]:
    """The scorecard's ``_overhead`` before the pairs: minimum push CPU / (steps x minimum raw step)."""
    cls = get_backend(recipe.engine)
    settings = dict(recipe.settings)
    sim = cls(**settings)
    pushed = {}

    def push() -> float:
        cpu0 = time.process_time()
        pushed["traj"] = sim._simulate(scenario, sim.settings_for(scenario))
        return time.process_time() - cpu0

    cpu, push_runs = _repeated_min_old(push)
    steps = int(pushed["traj"].meta["steps"])
    raw, raw_runs = _repeated_min_old(lambda: float(cls.raw_step_seconds(scenario, **settings)))
    return {
        "overhead": cpu / (steps * raw),
        "cpu_s": cpu,
        "raw_step_s": raw,
        "steps": steps,
        "runs": [push_runs, raw_runs],
    }


def main(argv: list[str]) -> int:
    tag, specs = argv[0], argv[1:]
    for spec in specs:
        engine, name = spec.split("@")
        recipe = next(r for r in recipes_for(engine) if r.name == name)
        for probe in ("figure5-triangle", "disc-ellipse"):
            sc = overhead_probe(probe, 0.05)
            for method, fn in (("old", _overhead_old), ("new", _overhead)):
                load0 = os.getloadavg()[0]
                c0 = time.process_time()
                o = fn(recipe, sc)
                row = {"tag": tag, "recipe": spec, "probe": probe, "method": method}
                row |= {"load_before": load0, "load_after": os.getloadavg()[0]}
                row["probe_cpu_s"] = time.process_time() - c0
                keep = (
                    "overhead",
                    "overhead_min",
                    "overhead_max",
                    "overhead_q1",
                    "overhead_q3",
                    "overhead_of_minima",
                )
                row |= {k: o[k] for k in (*keep, "pairs", "cpu_s", "raw_step_s", "steps", "runs") if k in o}
                row["first_cpu_s"] = o.get("first_cpu_s", math.nan)
                print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
