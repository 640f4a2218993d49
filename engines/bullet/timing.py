"""Raw step time of the Bullet push model: ``stepSimulation`` alone, the overhead's denominator."""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from pushpose.geometry import initial_pose, make_finger, make_object
from pushpose.pressure import scenario_pressure
from pushpose.scenario import Scenario

from ._pybullet import pb
from .model import build_world
from .stepping import PushRun

__all__ = ["raw_step_seconds"]


def raw_step_seconds(sc: Scenario, st: Mapping[str, Any], steps: int) -> float:
    """Mean process CPU time (s) of one ``stepSimulation`` on the world a push of ``sc`` with
    the full settings ``st`` builds, settled, over the push's first ``steps`` steps with
    nothing else but the finger's drive (its joint reset and motor, and the feet's loads)."""
    obj, finger = make_object(sc.object, file=sc.source), make_finger(sc.finger)
    run = PushRun(sc, obj, finger, st)
    pressure = scenario_pressure(sc, obj)
    bm = build_world(
        obj,
        st,
        mass=float(sc.object.mass),
        plane_mu=float(sc.plane.mu),
        g=float(sc.plane.g),
        finger=finger,
        contact_mu=float(sc.contact.mu),
        pressure=None if pressure.kind == "uniform" else pressure,
    )
    try:
        run._settle(
            bm, initial_pose(finger, obj, sc.start.s0, float(finger.u_internal(sc.start.u0))), st["dt"]
        )
        h = float(st["dt"])
        p = run.motion.position(h * np.arange(steps + 1))
        v = np.diff(p, axis=0) / h
        start = time.process_time()
        for k in range(steps):
            run._drive(bm, p[k], v[k])
            pb.stepSimulation(physicsClientId=bm.cid)
        return (time.process_time() - start) / steps
    finally:
        bm.close()
