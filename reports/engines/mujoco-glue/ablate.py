"""Where a push's Python glue goes: the push's CPU time (ms, min of 7) with one part of the
read-out or the checks replaced by a stand-in that skips its Python (timing only: the
stand-ins' trajectories are not valid pushes). Two passes, the minimum of each.

Usage: python ablate.py PROBE RECIPE   (PROBE: figure5-triangle or disc-ellipse)
"""

import sys
import time

import mujoco

from pushpose.engines import contact_rows
from pushpose.engines.mujoco import stepping
from pushpose.registry import get_backend
from pushpose.studies.scorecard import overhead_probe, recipes_for


def main() -> None:
    name, recipe = sys.argv[1], sys.argv[2]
    sc = overhead_probe(name, 0.05)
    cls = get_backend("mujoco")
    rec = {r.name: r for r in recipes_for("mujoco")}[recipe]
    sim = cls(**dict(rec.settings))
    st = sim.settings_for(sc)

    def best(n: int = 7) -> float:
        b = 1e9
        for _ in range(n):
            c = time.process_time()
            sim._simulate(sc, st)
            b = min(b, time.process_time() - c)
        return b * 1e3

    def no_label(self, r, i, *args):
        r["contact"][i] = "none"

    def forward_only(self, i, t):
        mujoco.mj_forward(self.m, self.d)
        self.rows["contact"][i] = "none"

    PushRun = stepping.PushRun
    stand_ins = {
        "no_step_contacts": (PushRun, "step_contacts", lambda self, f: (1, 0.0, 0.0, 0.0)),
        "no_label_row": (PushRun, "label_row", no_label),
        "record_forward_only": (PushRun, "record", forward_only),
        "no_check_health": (stepping, "check_health", lambda *a: None),
    }
    originals = {k: getattr(owner, attr) for k, (owner, attr, _) in stand_ins.items()}
    sim._simulate(sc, st)
    res: dict[str, list[float]] = {}
    for _ in range(2):
        res.setdefault("full", []).append(best())
        for key, (owner, attr, fake) in stand_ins.items():
            setattr(owner, attr, fake)
            try:
                res.setdefault(key, []).append(best())
            finally:
                setattr(owner, attr, originals[key])
    assert contact_rows.ContactRows.label_row is originals["no_label_row"]
    print(name, recipe, {k: round(min(v), 2) for k, v in res.items()})


if __name__ == "__main__":
    main()
