"""MuJoCo knobs the backend has no setting for, on one sweep: noslip iterations and the
support pairs' solimp, beside any settings. Worst max |du| over the non-sensitive samples,
and the share of foot-steps in the air on one sample (as measure_lift.py counts them).

Each variant is applied to the compiled model of every push before it starts (the
``mjOption.noslip_iterations`` and the support pairs' ``pair_solimp`` rows), so one process
runs one variant.

Run: .venv/bin/python reports/engines/mujoco-foot-hop/measure_model_knobs.py SWEEP LABEL \
        '{"noslip": 0, "solimp": null, "settings": {}}' [AIR_SAMPLE]
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from pushpose.engines.mujoco import stepping
from pushpose.registry import make_backend
from pushpose.scenario import load_scenario
from pushpose.studies.compare import agreement, sensitivity


def main() -> None:
    name, label, var = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
    air_sample = int(sys.argv[4]) if len(sys.argv) > 4 else -1
    init = stepping.PushRun.__init__
    air: list[float] = []

    def patched(self, pm, *a, **k):
        init(self, pm, *a, **k)
        m = pm.model
        m.opt.noslip_iterations = int(var.get("noslip", 0))
        if var.get("solimp") is not None:
            for p in range(m.npair):
                if m.pair_geom1[p] == pm.floor_geom or m.pair_geom2[p] == pm.floor_geom:
                    m.pair_solimp[p, : len(var["solimp"])] = var["solimp"]

    stepping.PushRun.__init__ = patched
    orig_sc = stepping.PushRun.step_contacts

    def counted(self, switch):
        out = orig_sc(self, switch)
        if counting:
            geoms = self.d.contact.geom[: self.d.ncon]
            n = int((geoms == self.pm.floor_geom).any(axis=1).sum())
            air.append(1.0 - n / len(self.pm.foot_geoms))
        return out

    stepping.PushRun.step_contacts = counted
    sc = load_scenario(Path("scenarios") / f"{name}.toml")
    worst, cpu, n, failed = (0.0, -1), 0.0, 0, []
    for i, (_, sample) in enumerate(sc.samples()):
        if sensitivity(sample).sensitive:
            continue
        counting = i == air_sample
        ref = make_backend("analytic").run(sample).to_dataframe()
        c0 = time.process_time()
        try:
            tr = make_backend("mujoco", **var.get("settings", {})).run(sample)
            worst = max(worst, (agreement(ref, tr.to_dataframe())["u_max_deg"], i))
        except Exception as exc:  # a failed push is listed, never dropped
            failed.append((i, str(exc)[:80]))
        cpu += time.process_time() - c0
        n += 1
    share = f"; air share on [{air_sample}] {np.mean(air):.3f}" if air else ""
    print(
        f"{name} {label}: worst {worst[0]:.4f} at [{worst[1]}] over {n}; "
        f"cpu/push {cpu / n:.2f}s; failed {failed}{share}"
    )


if __name__ == "__main__":
    main()
