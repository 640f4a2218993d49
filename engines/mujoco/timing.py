"""Raw step time of the MuJoCo push model: ``mj_step`` alone, the overhead's denominator."""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np

from pushpose.geometry import initial_pose, make_finger, make_object
from pushpose.motion import FingerMotion
from pushpose.pressure import scenario_pressure
from pushpose.scenario import Scenario

from .model import build_model, settle

__all__ = ["raw_step_seconds"]


def raw_step_seconds(sc: Scenario, st: Mapping[str, Any], steps: int) -> float:
    """Mean process CPU time (s) of one ``mj_step`` on the model a push of ``sc`` with the
    full settings ``st`` builds, settled, over the push's first ``steps`` steps with the
    finger's velocity set along its path (the push's own contacts: a model at rest solves
    faster)."""
    obj, finger = make_object(sc.object, file=sc.source), make_finger(sc.finger)
    pm = build_model(
        obj,
        st,
        mass=sc.object.mass,
        plane_mu=sc.plane.mu,
        g=sc.plane.g,
        finger=finger,
        contact_mu=sc.contact.mu,
        pressure=scenario_pressure(sc, obj),
    )
    d = mujoco.MjData(pm.model)
    d.qpos[pm.obj_qpos : pm.obj_qpos + 3] = initial_pose(
        finger, obj, sc.start.s0, float(finger.u_internal(sc.start.u0))
    )
    settle(pm, d, float(st["settle_time"]))
    m = pm.model
    h = float(m.opt.timestep)
    p = FingerMotion.from_segments(sc.motion).position(h * np.arange(steps + 1))
    v = np.diff(p, axis=0) / h
    fd = pm.finger_dof
    start = time.process_time()
    for k in range(steps):
        d.qvel[fd : fd + 2] = v[k]
        mujoco.mj_step(m, d)
    return (time.process_time() - start) / steps
