"""Save some Bullet pushes (every scorecard recipe but ``best``, on both overhead probes and a
second Figure 5 start) to compare two code versions push by push: every array, the events
and the meta but for ``steps`` (which the fix redefines to count the settling steps too).

Run: nice -n 10 .venv/bin/python reports/engines/bullet-overhead/save_pushes.py OUT.npz
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from pushpose.engines.bullet import BulletSimulator
from pushpose.studies.scorecard import overhead_probe

PUSHES = (("figure5-triangle", 0.05), ("disc-ellipse", 0.05), ("figure5-triangle", 0.02))


def main(argv: list[str]) -> int:
    out = Path(argv[0])
    arrays: dict[str, np.ndarray] = {}
    for name, _, settings, _ in BulletSimulator.scorecard_recipes:
        if name == "best":  # 70 s a push: timed in overhead.py, not saved here
            continue
        sim = BulletSimulator(**settings)
        for probe, s0 in PUSHES:
            sc = overhead_probe(probe, s0)
            key = f"{name}/{probe}/{s0}"
            tr = sim._simulate(sc, sim.settings_for(sc))
            for k in ("t", "finger", "pose", "u", "s", "normal_force"):
                arrays[f"{key}/{k}"] = np.asarray(getattr(tr, k), dtype=float)
            for k, v in tr.extra.items():
                arrays[f"{key}/{k}"] = np.asarray(v, dtype=float)
            arrays[f"{key}/contact"] = np.asarray(tr.contact).astype(str)
            arrays[f"{key}/events"] = np.array(json.dumps([list(map(str, e)) for e in tr.events]))
            meta = {k: v for k, v in tr.meta.items() if k not in ("steps", "settle_steps")}
            arrays[f"{key}/meta"] = np.array(json.dumps(meta, sort_keys=True, default=str))
            print(key, tr.meta.get("steps"), tr.meta.get("settle_steps"), flush=True)
    tmp = out.with_name(out.name + ".tmp.npz")
    np.savez_compressed(tmp, **arrays)
    tmp.replace(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
