"""Dump MuJoCo pushes (3 samples per bundled sweep, the given recipes) to a pickle.

Usage: python dump_pushes.py OUT.pkl default,best,naive
"""

import dataclasses
import pickle
import sys

import numpy as np

from pushpose.registry import get_backend
from pushpose.scenario import load_scenario
from pushpose.studies.scorecard import bundled_sweeps, recipes_for

COLUMNS = ("t", "pose", "u", "s", "finger", "normal_force")


def dump(t) -> dict:
    """The push's columns, labels, events, extra columns and meta."""
    out = {f: np.asarray(getattr(t, f)) for f in COLUMNS}
    out["contact"] = list(t.contact)
    out["events"] = [(e.t, e.kind, e.detail) for e in t.events]
    out["extra"] = {k: np.asarray(v) for k, v in t.extra.items()}
    out["meta"] = dict(t.meta)
    return out


def main() -> None:
    out = {}
    cls = get_backend("mujoco")
    which = sys.argv[2].split(",")
    recipes = [r for r in recipes_for("mujoco") if r.name in which]
    for p in bundled_sweeps():
        sc = load_scenario(p)
        vals = sc.sweep.values
        n = len(vals)
        for idx in sorted({n // 4, n // 2, (3 * n) // 4}):
            one = dataclasses.replace(sc, sweep=None).replace_value(sc.sweep.parameter, vals[idx])
            for r in recipes:
                sim = cls(**dict(r.settings))
                if sim.unsupported(one):
                    continue
                try:
                    out[(p.stem, idx, r.name)] = dump(sim._simulate(one, sim.settings_for(one)))
                except Exception as exc:
                    out[(p.stem, idx, r.name)] = {"error": f"{type(exc).__name__}: {exc}"}
    with open(sys.argv[1], "wb") as f:
        pickle.dump(out, f)
    print(len(out), "pushes")


if __name__ == "__main__":
    main()
