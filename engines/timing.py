"""Raw step time of each engine on a scenario's model, for the backends' overhead figure.

The overhead of a backend is its wall time per push divided by (steps x raw step time of
the same model): how much the Python glue, read-out and checks add to the engine's own
stepping. :func:`raw_step_seconds` builds the model a push of ``scenario`` would use
(same settings, the object in its initial pose, settled) and times the first ``steps``
steps of the push with nothing but the finger's drive around the engine's step:
``mj_step`` for MuJoCo, ``stepSimulation`` for Bullet (with the finger's joint reset and
motor, and the feet's loads), and for pymunk ``Space.step`` with the object's velocity
callback, which solves the support friction and is part of that model's step.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from pushpose.scenario import Scenario

__all__ = ["CLOCK", "overhead", "raw_step_seconds"]

#: The clock of the timings: this process's CPU time.
CLOCK = time.process_time


def raw_step_seconds(
    backend: str, scenario: Scenario, *, steps: int = 300, settings: Mapping[str, Any] | None = None
) -> float:
    """Mean time (s) of one bare engine step of ``backend``'s model of ``scenario``, by
    :data:`CLOCK` (process CPU time by default: on a shared machine wall time measures the
    other processes too)."""
    from pushpose.registry import make_backend

    sim = make_backend(backend, **dict(settings or {}))
    st = sim.settings_for(scenario)
    if backend == "mujoco":
        return _mujoco(scenario, st, steps)
    if backend == "pymunk":
        return _pymunk(scenario, st, steps)
    if backend == "bullet":
        return _bullet(scenario, st, steps)
    raise ValueError(f"no raw step timing for backend '{backend}' (mujoco, pymunk, bullet)")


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


def _mujoco(sc: Scenario, st: Mapping[str, Any], steps: int) -> float:
    import mujoco

    from pushpose.engines.mujoco import build_model, settle
    from pushpose.geometry import initial_pose, make_finger, make_object
    from pushpose.pressure import scenario_pressure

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
    # the push's own states: the finger driven along its path, as in a push, so the solver
    # meets the contacts it meets there (a model at rest solves faster)
    from pushpose.motion import FingerMotion

    h = float(m.opt.timestep)
    p = FingerMotion.from_segments(sc.motion).position(h * np.arange(steps + 1))
    v = np.diff(p, axis=0) / h
    fd = pm.finger_dof
    start = CLOCK()
    for k in range(steps):
        d.qvel[fd : fd + 2] = v[k]
        mujoco.mj_step(m, d)
    return (CLOCK() - start) / steps


def _pymunk(sc: Scenario, st: Mapping[str, Any], steps: int) -> float:
    from pushpose.engines.pymunk.stepping import PushRun

    run = PushRun(sc, st)
    space, dt = run.space, run.dt
    steps = min(steps, run.n_steps)
    fb = run.fbody
    start = CLOCK()
    for k in range(1, steps + 1):
        run.k = k
        fb.velocity = tuple((run.P[k] - np.asarray(fb.position)) / dt)
        space.step(dt)
    return (CLOCK() - start) / steps


def _bullet(sc: Scenario, st: Mapping[str, Any], steps: int) -> float:
    import pybullet as pb

    from pushpose.engines.bullet.stepping import PushRun
    from pushpose.geometry import initial_pose, make_finger, make_object
    from pushpose.pressure import scenario_pressure

    obj, finger = make_object(sc.object, file=sc.source), make_finger(sc.finger)
    run = PushRun(sc, obj, finger, st)
    pressure = scenario_pressure(sc, obj)
    from pushpose.engines.bullet.model import build_world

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
        start = CLOCK()
        for k in range(steps):
            run._drive(bm, p[k], v[k])
            pb.stepSimulation(physicsClientId=bm.cid)
        return (CLOCK() - start) / steps
    finally:
        bm.close()
