"""Raw step time of the Bullet push model, the overhead's denominator: the push's own steps
replayed with nothing but the pybullet calls the stepping needs.

What counts as the engine's stepping (timed here) and what as the backend's work (the
overhead's numerator only):

* engine: every ``stepSimulation`` the push makes, the settling's (``settle_time``, the
  object held still, :meth:`PushRun._settle`) and the push's, each with the pybullet calls
  the step needs before it: the finger's drive (its joints reset to the prescribed position
  and velocity and a velocity motor, the only way pybullet takes a prescribed motion) and
  the feet's loads (joint forces Bullet clears after every step), during settling the object
  held at its start pose, and a changed ``fixedTimeStep`` where an output interval is not a
  whole number of steps. These are the push's own calls (the same :class:`PushRun` methods),
  in the push's order, so the replay steps the same model through the same states: the push
  is deterministic and its read-out changes no state, so the replay ends on the push's last
  state bit for bit (``tests/test_bullet_timing.py``);
* backend: building and closing the world, the read-out after each step (contact points,
  joint states), the contact bookkeeping, the checks and the Python of the loop.

The push's ``meta["steps"]`` counts every ``stepSimulation`` it makes, the settling's too
(``meta["settle_steps"]``), so steps x this raw step time is the CPU time of the replay.
The timer before this one stepped the push's first 300 steps only: Bullet's solver stops
iterating at ``residual_threshold``, so a step's cost follows the state, and the first steps
(the contact being made) cost more than the push's mean step, which put the overhead below 1
(``reports/engines/bullet-overhead``).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from pushpose.geometry import initial_pose, make_finger, make_object
from pushpose.scenario import Scenario
from pushpose.trajectory import output_grid

from ._pybullet import pb
from .model import build_world
from .readout import object_state
from .stepping import PushRun

__all__ = ["Replay", "raw_step_seconds", "replay"]


@dataclass(frozen=True)
class Replay:
    """One timed replay of a push's steps: ``cpu_s`` the process CPU time (s) of ``steps``
    ``stepSimulation`` calls with their drive (``settle_steps`` of them the settling's);
    ``bodies`` the world's bodies and ``pose`` the object's (x m, y m, theta rad) after the
    last step timed."""

    cpu_s: float
    steps: int
    settle_steps: int
    bodies: int
    pose: tuple[float, float, float]


def replay(sc: Scenario, st: Mapping[str, Any], steps: int | None = None) -> Replay:
    """Build the world a push of ``sc`` with the full settings ``st`` builds and time its
    first ``steps`` steps (default all, the settling's first) as the push makes them (see
    the module docstring), with no read-out."""
    obj, finger = make_object(sc.object, file=sc.source), make_finger(sc.finger)
    run = PushRun(sc, obj, finger, st)
    bm = build_world(
        obj,
        st,
        mass=float(sc.object.mass),
        plane_mu=float(sc.plane.mu),
        g=float(sc.plane.g),
        finger=finger,
        contact_mu=run.mu_c,
        pressure=None if run.pressure.kind == "uniform" else run.pressure,
    )
    try:
        dt = float(st["dt"])
        pose0 = initial_pose(finger, obj, sc.start.s0, float(finger.u_internal(sc.start.u0)))
        n_settle = run.settle_steps(dt) if steps is None else min(steps, run.settle_steps(dt))
        t_out = output_grid(sc.duration, sc.output_dt)
        plan = []  # (h if it changes else None, finger position (2,), velocity (2,)) per step
        budget = None if steps is None else steps - n_settle
        h_set = dt
        for i in range(len(t_out) - 1 if budget != 0 else 0):
            h, _, targets = run.interval(float(t_out[i]), float(t_out[i + 1]), dt)
            for k in range(len(targets) - 1):
                plan.append((h if h != h_set else None, targets[k], (targets[k + 1] - targets[k]) / h))
                h_set = h
            if budget is not None and len(plan) >= budget:
                del plan[budget:]
                break
        cid = bm.cid
        start = time.process_time()
        run._settle(bm, pose0, dt, n_settle)
        for h, p, v in plan:
            if h is not None:
                pb.setPhysicsEngineParameter(fixedTimeStep=h, physicsClientId=cid)
            run._drive(bm, p, v)
            pb.stepSimulation(physicsClientId=cid)
        cpu = time.process_time() - start
        q, _ = object_state(bm)
        return Replay(cpu, n_settle + len(plan), n_settle, pb.getNumBodies(physicsClientId=cid), q)
    finally:
        bm.close()


def raw_step_seconds(sc: Scenario, st: Mapping[str, Any], steps: int | None = None) -> float:
    """Mean process CPU time (s) of one engine step of a push of ``sc`` with the full
    settings ``st``: :func:`replay` of its first ``steps`` steps (default all, as the
    push's ``meta["steps"]`` counts them) over their number."""
    r = replay(sc, st, steps)
    return r.cpu_s / r.steps
