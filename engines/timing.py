"""Raw step time and overhead of a backend by name, for the backends' overhead figure.

The overhead of a backend is its push time divided by (steps x raw step time of the same
model): how much the Python glue, read-out and checks add to the engine's own stepping.
The raw step time is each backend class's own ``raw_step_seconds(scenario, steps=...,
**settings)`` classmethod (``pushpose.engines.NAME.timing`` for MuJoCo, pymunk and Bullet,
the Drake backend's replay of the push's own steps), the one mechanism ``pushpose scorecard`` uses too.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

from pushpose.scenario import Scenario

__all__ = ["CLOCK", "overhead", "raw_step_seconds"]

#: The clock of the timings: this process's CPU time (the backends' timers use it too).
CLOCK = time.process_time


def raw_step_seconds(
    backend: str, scenario: Scenario, *, steps: int = 300, settings: Mapping[str, Any] | None = None
) -> float:
    """Mean process CPU time (s) of one bare engine step of ``backend``'s model of
    ``scenario``: the backend class's ``raw_step_seconds``. Raises ``ValueError`` naming the
    backend when its class has none."""
    from pushpose.registry import get_backend, list_backends

    cls = get_backend(backend)
    if not hasattr(cls, "raw_step_seconds"):
        known = [
            b.name
            for b in list_backends()
            if b.available and hasattr(get_backend(b.name), "raw_step_seconds")
        ]
        raise ValueError(f"no raw step timing for backend '{backend}' ({', '.join(known)})")
    return float(cls.raw_step_seconds(scenario, steps=steps, **dict(settings or {})))


def overhead(
    backend: str, scenario: Scenario, *, settings: Mapping[str, Any] | None = None
) -> dict[str, float]:
    """One push's time (s; wall and :data:`CLOCK`), its steps, the raw step time (s, by
    :data:`CLOCK`) and the overhead: push CPU time / (steps x raw step time). The push runs
    without the after-run check against the analytic model (``reference_check``), which is
    not the backend's stepping."""
    from pushpose.registry import make_backend

    sim = make_backend(backend, **{**dict(settings or {}), "reference_check": False})
    start = CLOCK()
    traj = sim.run(scenario)
    cpu = CLOCK() - start
    n = int(traj.meta["steps"])
    raw = raw_step_seconds(backend, scenario, steps=n, settings=settings)
    return {
        "wall_time_s": float(traj.meta["wall_time_s"]),
        "cpu_time_s": cpu,
        "steps": n,
        "raw_step_s": raw,
        "overhead": cpu / (n * raw),
    }
