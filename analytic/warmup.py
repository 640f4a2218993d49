"""Compile (or load from numba's on-disk cache) every kernel of the analytic model once.

The first run on a machine compiles the model (tens of seconds on 2 cores); numba caches
the machine code on disk, so later processes start in well under a second. ``make venv``
runs this right after installing, and ``pushpose warmup`` does it by hand.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

__all__ = ["warmup"]


def warmup(report: Callable[[str], None] | None = None) -> float:
    """Run tiny pushes of every kind through every kernel; returns the seconds it took.

    ``report``, if given, is called with a one-line description before each kind is compiled
    (or loaded), so a caller can show what is compiling during the first, long run.
    """
    from pushpose.analytic.backend import AnalyticSimulator
    from pushpose.analytic.batch import push_many
    from pushpose.analytic.model import build_model
    from pushpose.scenario import (
        ContactSpec,
        FingerSpec,
        MotionSegment,
        ObjectSpec,
        PlaneSpec,
        Scenario,
        StartSpec,
    )

    t0 = time.perf_counter()
    motion = (MotionSegment(duration=0.05, acceleration=(0.0, 0.2)),)
    cases = [
        (
            ObjectSpec("polygon", vertices=((0.0, 0.0), (0.1, 0.0), (0.03, 0.08))),
            FingerSpec("disc", radius=0.01),
            0.05,
            90.0,
        ),
        (
            ObjectSpec("ellipse", semi_axes=(0.05, 0.03)),
            FingerSpec("ellipse", semi_axes=(0.02, 0.01)),
            0.2,
            80.0,
        ),
        (ObjectSpec("ellipse", semi_axes=(0.05, 0.03)), FingerSpec("line", length=0.2), 0.19, 0.01),
    ]
    sim = AnalyticSimulator()
    kinds = [(c, mu_c) for c in cases for mu_c in (0.0, 0.3)]
    for k, ((obj, finger, s0, u0), mu_c) in enumerate(kinds):
        if report is not None:
            friction = "frictionless finger" if mu_c == 0.0 else "finger friction"
            report(f"[{k + 1}/{len(kinds)}] {obj.shape} object, {finger.shape} finger, {friction}")
        sc = Scenario(
            name="warmup",
            object=obj,
            finger=finger,
            plane=PlaneSpec(mu=0.3),
            contact=ContactSpec(mu=mu_c),
            start=StartSpec(s0=s0, u0=u0),
            motion=motion,
            output_dt=0.01,
        )
        sim.run(sc)
        push_many(build_model(sc), np.array([s0, s0 * 1.01]), np.array([0.0, 0.05]), threads=1)
    return time.perf_counter() - t0
