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
from pushpose.trajectory import output_grid

from .model import build_model, settle
from .stepping import interval_steps

__all__ = ["push_step_sizes", "raw_step_seconds"]


def push_step_sizes(sc: Scenario, dt: float) -> list[tuple[float, int]]:
    """The steps a push of ``sc`` takes at the requested ``dt`` (s): one (h s, count) per
    output interval, h the largest step not above ``dt`` dividing the interval: the plan
    :class:`~pushpose.engines.mujoco.stepping.PushRun` steps by (:func:`.stepping.interval_steps`)."""
    return interval_steps(output_grid(sc.duration, sc.output_dt), dt)


def raw_step_seconds(sc: Scenario, st: Mapping[str, Any], steps: int | None = None) -> float:
    """Mean process CPU time (s) of one ``mj_step`` on the model a push of ``sc`` with the
    full settings ``st`` builds, over the push's own steps as its ``meta["steps"]`` counts
    them: the settling (:func:`~.model.settle`, timed whole, at the model's own step) and
    then the push's steps (its first ``steps`` minus the settling's of all of them; all by
    default), each of the push's step size, with the finger's velocity set along its path
    (the push's own contacts: a model at rest solves faster, and the first steps, while the
    object starts, solve slower than the rest)."""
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
    m = pm.model
    hs = np.concatenate([np.full(n, h) for h, n in push_step_sizes(sc, float(st["dt"]))])
    t = np.concatenate([[0.0], np.cumsum(hs)])
    v = np.diff(FingerMotion.from_segments(sc.motion).position(t), axis=0) / hs[:, None]
    fd = pm.finger_dof
    start = time.process_time()
    n_settle = settle(pm, d, float(st["settle_time"]))
    if steps is not None:
        hs = hs[: max(0, steps - n_settle)]
    for k, h in enumerate(hs):
        m.opt.timestep = h
        d.qvel[fd : fd + 2] = v[k]
        mujoco.mj_step(m, d)
    return (time.process_time() - start) / (n_settle + len(hs))
