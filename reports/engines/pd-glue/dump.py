"""Dump pushes of ENGINE's recipes on every bundled sweep's middle samples:
dump.py ENGINE OUT.pkl RECIPE[,RECIPE] [K]
K evenly spaced samples per sweep (scorecard's _subsample, default 3)."""

import dataclasses
import pickle
import sys

from pushpose.registry import get_backend
from pushpose.scenario import load_scenario
from pushpose.studies.scorecard import _subsample, bundled_sweeps, recipes_for

eng, out, recs = sys.argv[1], sys.argv[2], sys.argv[3].split(",")
K = int(sys.argv[4]) if len(sys.argv) > 4 else 3
cls = get_backend(eng)
res = {}
for path in bundled_sweeps():
    sc0 = _subsample(load_scenario(path), K)
    for r in recipes_for(eng):
        if r.name not in recs:
            continue
        sim = cls(**dict(r.settings))
        for v in sc0.sweep.values:
            sc = dataclasses.replace(sc0, sweep=None).replace_value(sc0.sweep.parameter, v)
            key = (path.stem, r.name, float(v))
            if sim.unsupported(sc):
                res[key] = "unsupported"
                continue
            try:
                tr = sim._simulate(sc, sim.settings_for(sc))
            except Exception as e:
                res[key] = f"error {type(e).__name__}: {e}"
                continue
            res[key] = dict(
                t=tr.t,
                finger=tr.finger,
                pose=tr.pose,
                u=tr.u,
                s=tr.s,
                contact=list(tr.contact),
                normal_force=tr.normal_force,
                events=[(e.t, e.kind, e.detail) for e in tr.events],
                extra={k: list(v) if v.dtype == object else v for k, v in (tr.extra or {}).items()},
                meta={k: v for k, v in tr.meta.items()},
            )
            print(key, "ok", flush=True)
with open(out, "wb") as fh:
    pickle.dump(res, fh)
