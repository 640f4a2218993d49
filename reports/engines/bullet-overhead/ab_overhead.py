"""The overhead after the fix with the push and the raw timer alternated in one process
(push, replay, push, replay, ...), so that load changes on the shared machine fall on both
sides alike: per recipe and probe the push's CPU time, the replay's (``replay``: every
``stepSimulation`` of the push with its drive, the settling's first, no read-out) and the
ratio of their minima and of their medians (the scorecard's overhead is the ratio of minima
of 2 runs each, the pushes first).

Run: nice -n 10 .venv/bin/python reports/engines/bullet-overhead/ab_overhead.py OUT.json REPEATS [RECIPE...]
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from pushpose.engines.bullet import BulletSimulator
from pushpose.engines.bullet.timing import replay
from pushpose.studies.scorecard import OVERHEAD_PROBES, overhead_probe


def main(argv: list[str]) -> int:
    out, repeats, names = Path(argv[0]), int(argv[1]), argv[2:]
    doc: dict[str, Any] = {"command": " ".join(["ab_overhead.py", *argv]), "rows": []}
    for name, _, settings, _ in BulletSimulator.scorecard_recipes:
        if names and name not in names:
            continue
        sim = BulletSimulator(**settings)
        for key, probe, s0 in OVERHEAD_PROBES:
            sc = overhead_probe(probe, s0)
            st = sim.settings_for(sc)
            push, raw = [], []
            for _ in range(repeats):
                t0 = time.process_time()
                tr = sim._simulate(sc, st)
                push.append(time.process_time() - t0)
                r = replay(sc, st)
                raw.append(r.cpu_s)
            assert r.steps == tr.meta["steps"]
            row = {
                "recipe": name,
                "probe": key,
                "steps": r.steps,
                "push_cpu_s": push,
                "replay_cpu_s": raw,
                "overhead_min": min(push) / min(raw),
                "overhead_median": statistics.median(push) / statistics.median(raw),
            }
            doc["rows"].append(row)
            print(name, key, {k: row[k] for k in ("overhead_min", "overhead_median")}, flush=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1) + "\n")
    tmp.replace(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
