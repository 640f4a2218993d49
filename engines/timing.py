"""Raw step time and overhead of a backend by name, for the backends' overhead figure.

The overhead of a backend is its push time divided by (steps x raw step time of the same
model): how much the Python glue, read-out and checks add to the engine's own stepping.
The raw step time is each backend class's own ``raw_step_seconds(scenario, steps=...,
**settings)`` classmethod (``pushpose.engines.NAME.timing`` for MuJoCo, pymunk and Bullet,
the Drake backend's replay of the push's own steps), the one mechanism ``pushpose scorecard`` uses too.

The two sides are timed in interleaved pairs (:func:`paired_timings`) and the figure is the
median pair's ratio with the spread of all of them (:func:`pair_overhead`): the one method
of :func:`overhead` and of the scorecard (``pushpose.studies.scorecard``, which imports
both from here). Each side's minimum over separate runs moved by up to 0.6 between runs
(``reports/engines/overhead-spread/README.md``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from pushpose.scenario import Scenario

__all__ = [
    "CLOCK",
    "OVERHEAD_BUDGET_S",
    "OVERHEAD_MAX_PAIRS",
    "OVERHEAD_MIN_PAIRS",
    "overhead",
    "pair_overhead",
    "paired_timings",
    "raw_step_seconds",
]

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


#: Fewest (push, raw) pairs the overhead's median is taken over; odd, so the median is one
#: pair's ratio (and ``cpu_s`` / (``steps`` x ``raw_step_s``) is exactly the figure).
OVERHEAD_MIN_PAIRS = 3
#: Pairs are timed until both sides together have spent this much CPU time (s), up to
#: :data:`OVERHEAD_MAX_PAIRS` pairs (odd): a 0.3 s push gets 9-11 pairs, a 20 s one 3.
OVERHEAD_BUDGET_S = 6.0
OVERHEAD_MAX_PAIRS = 11


def paired_timings(
    push: Callable[[], float],
    raw: Callable[[], float],
    *,
    min_pairs: int = OVERHEAD_MIN_PAIRS,
    budget_s: float = OVERHEAD_BUDGET_S,
    max_pairs: int = OVERHEAD_MAX_PAIRS,
) -> list[tuple[float, float]]:
    """Interleaved CPU timings of the overhead's two sides: pairs (``push()`` s, ``raw()`` s,
    the raw CPU time of as many steps as the push takes: the caller scales the per-step
    time), the push first in pairs 0, 2, ... and the raw steps first in pairs 1, 3, ..., so
    that a slow phase of the machine hits both sides of a pair alike (the two sides' timings
    are correlated over seconds, ``reports/engines/overhead-spread/README.md``) and neither
    side is always the one run just after the other. At least ``min_pairs``, then more
    until both sides together spent ``budget_s`` of CPU (s), at most ``max_pairs``, and
    always an odd number."""
    pairs: list[tuple[float, float]] = []
    spent = 0.0
    while len(pairs) < max_pairs and (len(pairs) < min_pairs or spent < budget_s or len(pairs) % 2 == 0):
        if len(pairs) % 2 == 0:
            p = push()
            r = raw()
        else:
            r = raw()
            p = push()
        pairs.append((p, r))
        spent += p + r
    return pairs


def median_pair(ratios: Sequence[float]) -> int:
    """The index of the median of ``ratios`` (an odd count: the middle one; an even one: the
    lower middle), the pair whose timings :func:`pair_overhead` reports."""
    order = sorted(range(len(ratios)), key=ratios.__getitem__)
    return order[(len(ratios) - 1) // 2]


def pair_overhead(pairs: Sequence[tuple[float, float]], steps: int) -> dict[str, Any]:
    """The overhead from interleaved timings ``pairs`` of (push CPU s, raw CPU s of
    ``steps`` steps): each pair's ratio push / raw, the figure the median pair's (an odd
    count: a real pair; an even one: the lower middle), with that pair's ``cpu_s`` and
    ``raw_step_s`` (s per step), and the spread of the ratios: ``overhead_min``,
    ``overhead_max``, ``overhead_q1`` / ``overhead_q3`` (quartiles, linear interpolation),
    ``pairs`` (the count), ``pair_ratios`` (in timing order); and, for comparison, the
    ratio of the two sides' minima over the same pairs (``overhead_of_minima``)."""
    if not pairs:
        raise ValueError("pair_overhead: no timings")
    ratios = [p / r for p, r in pairs]
    mid = median_pair(ratios)
    q1, q3 = np.percentile(ratios, [25, 75])
    return {
        "overhead": ratios[mid],
        "cpu_s": pairs[mid][0],
        "raw_step_s": pairs[mid][1] / steps,
        "overhead_min": min(ratios),
        "overhead_max": max(ratios),
        "overhead_q1": float(q1),
        "overhead_q3": float(q3),
        "pairs": len(ratios),
        "pair_ratios": ratios,
        "overhead_of_minima": min(p for p, _ in pairs) / min(r for _, r in pairs),
    }


def overhead(
    backend: str, scenario: Scenario, *, settings: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """The overhead of ``backend`` on ``scenario`` by the scorecard's paired method. A
    first push gives the step count and takes the process's first-call costs
    (``first_cpu_s``: its :data:`CLOCK` time, s); then (push, raw steps) pairs by
    :func:`paired_timings`, the raw side ``steps`` x :func:`raw_step_seconds`. Returns
    :func:`pair_overhead`'s figures of the median pair: its push's time (``wall_time_s``,
    the backend's ``meta``, and ``cpu_time_s``, :data:`CLOCK`; s), ``steps``, the raw step
    time (``raw_step_s``, s) and ``overhead`` = cpu_time_s / (steps x raw_step_s), with the
    spread (``overhead_min`` / ``_max`` / ``_q1`` / ``_q3``, ``pairs``, ``pair_ratios``,
    ``overhead_of_minima``). The pushes run without the after-run check against the
    analytic model (``reference_check``), which is not the backend's stepping."""
    from pushpose.registry import make_backend

    sim = make_backend(backend, **{**dict(settings or {}), "reference_check": False})
    walls: list[float] = []  # of every push, the first one's too
    counts: list[int] = []

    def push() -> float:
        start = CLOCK()
        traj = sim.run(scenario)
        cpu = CLOCK() - start
        walls.append(float(traj.meta["wall_time_s"]))
        counts.append(int(traj.meta["steps"]))
        return cpu

    first = push()
    n = counts[0]

    def raw() -> float:  # the raw CPU time of the push's n steps
        return n * raw_step_seconds(backend, scenario, steps=n, settings=settings)

    pairs = paired_timings(push, raw)
    o = pair_overhead(pairs, n)
    cpu = o.pop("cpu_s")
    return {
        "wall_time_s": walls[1 + median_pair(o["pair_ratios"])],
        "cpu_time_s": cpu,
        "steps": n,
        **o,
        "first_cpu_s": first,
    }
