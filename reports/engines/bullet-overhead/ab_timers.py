"""The raw step timer before the fix (bf17f39's ``engines/bullet/timing.py``, copied here:
the push's first 300 steps after the settling, with the finger's drive) against the one
after it (``replay``: every step of the push, the settling's first), alternated in one
process, per scorecard recipe and probe; and what that does to the overhead's denominator:
old steps x old raw step (1000 x the first-300 mean) against the replay's CPU time.

Run: nice -n 10 .venv/bin/python reports/engines/bullet-overhead/ab_timers.py OUT.json [RECIPE...]
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from pushpose.engines.bullet import BulletSimulator
from pushpose.engines.bullet._pybullet import pb
from pushpose.engines.bullet.model import build_world
from pushpose.engines.bullet.stepping import PushRun
from pushpose.engines.bullet.timing import replay
from pushpose.geometry import initial_pose, make_finger, make_object
from pushpose.pressure import scenario_pressure
from pushpose.scenario import Scenario
from pushpose.studies.scorecard import OVERHEAD_PROBES, overhead_probe

REPEATS = 3


def old_raw_step_seconds(sc: Scenario, st: Mapping[str, Any], steps: int = 300) -> float:
    """bf17f39's timer, verbatim but for the import paths."""
    obj, finger = make_object(sc.object, file=sc.source), make_finger(sc.finger)
    run = PushRun(sc, obj, finger, st)
    pressure = scenario_pressure(sc, obj)
    bm = build_world(
        obj,
        st,
        mass=float(sc.object.mass),
        plane_mu=float(sc.plane.mu),
        g=float(sc.plane.g),
        finger=finger,
        contact_mu=float(sc.contact.mu),
        pressure=None if pressure.kind == "uniform" else pressure,
    )
    try:
        run._settle(
            bm, initial_pose(finger, obj, sc.start.s0, float(finger.u_internal(sc.start.u0))), st["dt"]
        )
        h = float(st["dt"])
        p = run.motion.position(h * np.arange(steps + 1))
        v = np.diff(p, axis=0) / h
        start = time.process_time()
        for k in range(steps):
            run._drive(bm, p[k], v[k])
            pb.stepSimulation(physicsClientId=bm.cid)
        return (time.process_time() - start) / steps
    finally:
        bm.close()


def main(argv: list[str]) -> int:
    out, names = Path(argv[0]), argv[1:]
    doc: dict[str, Any] = {"command": " ".join(["ab_timers.py", *argv]), "repeats": REPEATS, "rows": []}
    for name, _, settings, _ in BulletSimulator.scorecard_recipes:
        if names and name not in names:
            continue
        sim = BulletSimulator(**settings)
        for key, probe, s0 in OVERHEAD_PROBES:
            sc = overhead_probe(probe, s0)
            st = sim.settings_for(sc)
            old, new = [], []
            for _ in range(REPEATS):
                old.append(old_raw_step_seconds(sc, st))
                r = replay(sc, st)
                new.append(r.cpu_s)
            push_steps = r.steps - r.settle_steps
            row = {
                "recipe": name,
                "probe": key,
                "old_raw_step_s": old,
                "replay_cpu_s": new,
                "replay_steps": r.steps,
                "push_steps": push_steps,
                # the old denominator over the new one: old overhead / new overhead
                "old_over_new_denominator_min": push_steps * min(old) / min(new),
                "old_over_new_denominator_median": push_steps
                * statistics.median(old)
                / statistics.median(new),
            }
            doc["rows"].append(row)
            print(name, key, {k: v for k, v in row.items() if "denominator" in k}, flush=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1) + "\n")
    tmp.replace(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
