"""Where a Drake push's CPU time goes: per-function CPU timers on the backend's parts.

The push (the backend's ``_simulate``; the minimum of 3) with CPU timers around building the
model, making the context, the tangent frames' placing, the read-out and Drake's discrete
update itself; then the raw step (``raw_step_seconds``, minimum of 3) and the overhead.

Run: .venv/bin/python reports/engines/overhead-probes/profile_drake.py SCENARIO... > OUT.txt
(each scenario at the probes' s0)
"""

from __future__ import annotations

import os
import sys
import time
from collections import defaultdict

from pushpose.engines.drake import backend as drake_backend
from pushpose.registry import get_backend
from pushpose.studies import scorecard as sc_mod

ACC: dict[str, float] = defaultdict(float)


def timed(owner, name: str, label: str) -> None:
    f = getattr(owner, name)

    def g(*a, **k):
        t0 = time.process_time()
        try:
            return f(*a, **k)
        finally:
            ACC[label] += time.process_time() - t0

    setattr(owner, name, g)


def main(names: list[str]) -> int:
    print(f"# {' '.join(['profile_drake.py', *names])}; load average {os.getloadavg()}")
    cls = get_backend("drake")
    st_cls = drake_backend._Stepper
    plant_eval = []

    def evaluate(self, x=None):
        self.place_tangent(x)
        t0 = time.process_time()
        values = self.plant.EvalUniquePeriodicDiscreteUpdate(self.pctx)
        plant_eval.append(time.process_time() - t0)
        return values

    for name in names:
        sc = sc_mod.overhead_probe(name, sc_mod.OVERHEAD_PROBES[0][2])
        sim = cls()
        settings = sim.settings_for(sc)
        sim._simulate(sc, settings)  # warm: imports, the model cache
        raw = min(cls.raw_step_seconds(sc) for _ in range(3))
        saved = {k: getattr(st_cls, k) for k in ("place_tangent", "__init__", "evaluate")}
        saved_run = {k: getattr(drake_backend._PushRun, k) for k in ("record", "finger_contact")}
        saved_model = drake_backend.model_for
        timed(drake_backend, "model_for", "model (cached after the first push)")
        timed(st_cls, "__init__", "context (one per push)")
        timed(st_cls, "place_tangent", "contact frame + frame poses")
        timed(drake_backend._PushRun, "record", "read-out of the rows")
        st_cls.evaluate = evaluate
        best = None
        for _ in range(3):
            ACC.clear()
            plant_eval.clear()
            t0 = time.process_time()
            traj = sim._simulate(sc, settings)
            total = time.process_time() - t0
            if best is None or total < best[0]:
                best = (total, dict(ACC), sum(plant_eval))
        for k, v in saved.items():
            setattr(st_cls, k, v)
        for k, v in saved_run.items():
            setattr(drake_backend._PushRun, k, v)
        drake_backend.model_for = saved_model
        total, parts, ev = best
        steps = int(traj.meta["steps"])
        print(f"{name}: push {total * 1e3:.1f} ms CPU, {steps} steps")
        print(f"  Drake's discrete update      {ev * 1e3:7.1f} ms ({ev / steps * 1e6:.1f} us a step)")
        for k, v in parts.items():
            print(f"  {k:28s} {v * 1e3:7.1f} ms")
        rest = total - ev - sum(parts.values())
        print(f"  the rest (the loop, checks)  {rest * 1e3:7.1f} ms")
        print(f"  raw step {raw * 1e6:.1f} us: overhead {total / (steps * raw):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
