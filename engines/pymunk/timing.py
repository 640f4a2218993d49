"""Raw step time of the pymunk push model: ``Space.step`` alone, the overhead's denominator."""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

from pushpose.scenario import Scenario

from .stepping import PushRun

__all__ = ["raw_step_seconds"]


def raw_step_seconds(sc: Scenario, st: Mapping[str, Any], steps: int | None = None) -> float:
    """Mean process CPU time (s) of one ``Space.step`` on the push model of ``sc`` with the
    full settings ``st``, over the push's first ``steps`` steps (all of the push's by
    default, and at most those: the overhead's two sides then time the same steps), the
    finger's body velocity set to reach its path as in a push. The object's velocity
    callback, which solves the support friction, is part of that model's step, and so is
    re-adding the finger's shape where the push does (an ellipse polygon beyond Chipmunk's
    cached vertices, :data:`.model.CACHED_VERTEX_LIMIT`): its cold collision is engine work."""
    run = PushRun(sc, st)
    dt = run.dt
    steps = run.n_steps if steps is None else min(steps, run.n_steps)
    step_space = run.step_space
    path = run.path  # Python floats, as the push sets the velocity (same values)
    # the finger's drive through Chipmunk's own getter and setter, as the push drives it
    cp = run.pymunk.cp
    f_ptr = run.fbody._body
    get_pos, set_vel = cp.cpBodyGetPosition, cp.cpBodySetVelocity
    start = time.process_time()
    for k in range(1, steps + 1):
        run.k = k
        p = get_pos(f_ptr)
        px, py = path[k]
        set_vel(f_ptr, ((px - p.x) / dt, (py - p.y) / dt))
        step_space(dt)
    return (time.process_time() - start) / steps
