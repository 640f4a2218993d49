"""Where a Bullet push's CPU time goes, per scorecard recipe and overhead probe: every
pybullet call the push makes is timed (process CPU time) by phase (``settle`` before the
push, ``push`` the stepped interval) and name, each push step's ``stepSimulation`` on its
own; beside it the raw timer (``BulletSimulator.raw_step_seconds``, the code checked out)
and the per-step time of ``stepSimulation`` over the push's first 300 steps (the steps
the timer before the fix replayed) and over all of them.

Run: nice -n 10 .venv/bin/python reports/engines/bullet-overhead/breakdown.py OUT.json [--once] [RECIPE...]
(``--once``: no warm-up push and one raw timing, for the 70 s pushes of ``best``)
"""

from __future__ import annotations

import json
import sys
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from pushpose.engines.bullet import BulletSimulator, stepping
from pushpose.engines.bullet import model as model_mod
from pushpose.engines.bullet import readout as readout_mod
from pushpose.studies.scorecard import OVERHEAD_PROBES, overhead_probe

CLOCK = time.process_time


class Timed:
    """``pybullet`` with every call's CPU time summed under (phase, name)."""

    def __init__(self, pb: Any):
        self._pb = pb
        self.phase = "build"
        self.cpu: dict[tuple[str, str], float] = defaultdict(float)
        self.calls: dict[tuple[str, str], int] = defaultdict(int)
        self.step_cpu: list[float] = []  # each push step's stepSimulation

    def __getattr__(self, name: str) -> Any:
        f = getattr(self._pb, name)
        if not callable(f):
            return f

        def call(*a: Any, **k: Any) -> Any:
            t0 = CLOCK()
            r = f(*a, **k)
            dt = CLOCK() - t0
            self.cpu[self.phase, name] += dt
            self.calls[self.phase, name] += 1
            if name == "stepSimulation" and self.phase == "push":
                self.step_cpu.append(dt)
            return r

        return call


def one(settings: dict[str, Any], scenario: Any, once: bool = False) -> dict[str, Any]:
    """The breakdown of one push (after a warm-up push unless ``once``) and the raw timer
    (the minimum of 2 runs unless ``once``)."""
    sim = BulletSimulator(**settings)
    st = sim.settings_for(scenario)
    timed = Timed(stepping.pb)
    saved = stepping.pb, readout_mod.pb, model_mod.pb, stepping.PushRun._settle
    settle = stepping.PushRun._settle

    def _settle(self: Any, *a: Any, **k: Any) -> Any:
        timed.phase = "settle"
        n = settle(self, *a, **k)
        timed.phase = "push"
        return n

    stepping.pb = readout_mod.pb = model_mod.pb = timed
    stepping.PushRun._settle = _settle
    try:
        if not once:
            sim._simulate(scenario, st)  # warm (first build of the process)
        timed.cpu.clear(), timed.calls.clear(), timed.step_cpu.clear()
        timed.phase = "build"
        t0 = CLOCK()
        tr = sim._simulate(scenario, st)
        total = CLOCK() - t0
    finally:
        stepping.pb, readout_mod.pb, model_mod.pb, stepping.PushRun._settle = saved
    steps = np.asarray(timed.step_cpu)
    raw = min(BulletSimulator.raw_step_seconds(scenario, **settings) for _ in range(1 if once else 2))
    by = {f"{p}/{n}": {"cpu_s": c, "calls": timed.calls[p, n]} for (p, n), c in sorted(timed.cpu.items())}
    pb_total = sum(timed.cpu.values())
    return {
        "push_cpu_s": total,
        "meta_steps": int(tr.meta["steps"]),
        "push_stepSimulation_calls": len(steps),
        "settle_stepSimulation_calls": timed.calls["settle", "stepSimulation"],
        "step_mean_first300_s": float(steps[:300].mean()),
        "step_mean_all_s": float(steps.mean()),
        "step_mean_last700_s": float(steps[300:].mean()),
        "raw_step_s": raw,
        "build_cpu_s": sum(c for (p, _), c in timed.cpu.items() if p == "build"),
        "pybullet_calls_cpu_s": pb_total,
        "python_glue_cpu_s": total - pb_total,
        "by_call": by,
    }


def main(argv: list[str]) -> int:
    once = "--once" in argv
    argv = [a for a in argv if a != "--once"]
    out, names = Path(argv[0]), argv[1:]
    doc: dict[str, Any] = {"command": " ".join(["breakdown.py", *argv]), "rows": []}
    for name, _, settings, _ in BulletSimulator.scorecard_recipes:
        if names and name not in names:
            continue
        for key, probe, s0 in OVERHEAD_PROBES:
            r = one(dict(settings), overhead_probe(probe, s0), once)
            doc["rows"].append({"recipe": name, "probe": key, **r})
            print(name, key, {k: v for k, v in r.items() if k != "by_call"}, flush=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1) + "\n")
    tmp.replace(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
