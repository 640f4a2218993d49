"""Why the scorecard's overhead figure moves: every single timing of both sides, in order.

For each ENGINE@RECIPE on one probe (Figure 5 triangle or disc-ellipse, s0 = 0.05 m) this
runs, in one process: a first push and a first raw-step timing (the first-call effect),
then N pairs, alternately push-then-raw and raw-then-push (the order effect), each timed
section by process CPU time, with the number of garbage collections and their CPU time
inside it (``gc.callbacks``). With ``--gc off`` each timed section runs after
``gc.collect()`` with the collector disabled. With ``--pre K`` the process first runs K
pushes of every other engine's default recipe on the triangle (what ran before in the
process). One JSON line per timing: side (push/raw), index, order, cpu_s (push: the whole
push; raw: one step, the backend's mean), gc collections and their time, the 1-min load.

    .venv/bin/python reports/engines/overhead-spread/causes.py N PROBE [--gc on|off] \\
        [--pre K] ENGINE@RECIPE...
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import sys
import time
from collections.abc import Callable
from typing import Any

from pushpose.registry import get_backend
from pushpose.studies.scorecard import overhead_probe, recipes_for

_gc = {"n": 0, "t": 0.0, "t0": 0.0}


def _gc_cb(phase: str, info: dict) -> None:
    if phase == "start":
        _gc["t0"] = time.process_time()
    else:
        _gc["n"] += 1
        _gc["t"] += time.process_time() - _gc["t0"]


def _timed(fn: Callable[[], float], gc_off: bool) -> tuple[float, int, float]:
    """(fn's own CPU figure, gc collections inside, their CPU s)."""
    if gc_off:
        gc.collect()
        gc.disable()
    _gc["n"], _gc["t"] = 0, 0.0
    try:
        value = fn()
    finally:
        if gc_off:
            gc.enable()
    return value, _gc["n"], _gc["t"]


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("n", type=int)
    ap.add_argument("probe")
    ap.add_argument("specs", nargs="+")
    ap.add_argument("--gc", choices=["on", "off"], default="on")
    ap.add_argument("--pre", type=int, default=0)
    a = ap.parse_args(argv)
    gc.callbacks.append(_gc_cb)
    sc = overhead_probe(a.probe, 0.05)
    if a.pre:
        tri = overhead_probe("figure5-triangle", 0.05)
        mine = {s.split("@")[0] for s in a.specs}
        for e in ("mujoco", "pymunk", "drake"):
            if e in mine:
                continue
            sim = get_backend(e)()
            for _ in range(a.pre):
                sim._simulate(tri, sim.settings_for(tri))
    for spec in a.specs:
        engine, name = spec.split("@")
        recipe = next(r for r in recipes_for(engine) if r.name == name)
        cls = get_backend(engine)
        settings = dict(recipe.settings)
        sim = cls(**settings)

        def push(sim: Any = sim) -> float:
            c0 = time.process_time()
            traj = sim._simulate(sc, sim.settings_for(sc))
            push.steps = traj.meta["steps"]  # type: ignore[attr-defined]
            return time.process_time() - c0

        def raw(cls: Any = cls, settings: dict = settings) -> float:
            return float(cls.raw_step_seconds(sc, **settings))

        plan = [("push", 0, "first"), ("raw", 0, "first")]
        for i in range(1, a.n + 1):
            first, second = ("push", "raw") if i % 2 else ("raw", "push")
            plan += [(first, i, f"{first}-first"), (second, i, f"{first}-first")]
        for side, i, order in plan:
            value, n_gc, t_gc = _timed(push if side == "push" else raw, a.gc == "off")
            row = {
                "recipe": spec,
                "probe": a.probe,
                "gc": a.gc,
                "pre": a.pre,
                "side": side,
                "i": i,
                "order": order,
                "cpu_s": value,
                "steps": getattr(push, "steps", None),
                "gc_n": n_gc,
                "gc_s": t_gc,
                "load": os.getloadavg()[0],
            }
            print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
