"""Does MuJoCo's raw step timer step the same states as the push? (measured, not changed)

For ENGINE=mujoco RECIPE on PROBE this counts, over every step, the contacts (``d.ncon``)
and the constraint solver's iterations (``d.solver_niter[0]``) of the push (the backend's
``PushRun``, counted after each step where it reads the step's contacts) and of a copy of
the raw timer's loop (``pushpose.engines.mujoco.timing.raw_step_seconds``: the same model
built, settled, the finger's velocity set open loop along its path), and prints the sums,
the finger's largest distance between the two at the same step, and each side's step
count. Equal sums mean both sides solve the same contact problems.

    .venv/bin/python reports/engines/overhead-spread/mujoco_states.py RECIPE PROBE
"""

from __future__ import annotations

import json
import sys

import mujoco
import numpy as np

from pushpose.engines.mujoco import stepping
from pushpose.engines.mujoco.model import build_model, settle
from pushpose.engines.mujoco.timing import push_step_sizes
from pushpose.geometry import initial_pose, make_finger, make_object
from pushpose.motion import FingerMotion
from pushpose.pressure import scenario_pressure
from pushpose.registry import get_backend
from pushpose.studies.scorecard import overhead_probe, recipes_for


def main(argv: list[str]) -> int:
    name, probe = argv
    recipe = next(r for r in recipes_for("mujoco") if r.name == name)
    sc = overhead_probe(probe, 0.05)
    sim = get_backend("mujoco")(**dict(recipe.settings))
    st = sim.settings_for(sc)

    push_rows: list[tuple[int, int, float, float]] = []
    orig = stepping.PushRun.step_contacts

    def counted(self, *a, **k):  # after each push step: its contacts, iterations, finger
        d = self.d
        fq = self.pm.finger_qpos
        push_rows.append((int(d.ncon), int(d.solver_niter[0]), float(d.qpos[fq]), float(d.qpos[fq + 1])))
        return orig(self, *a, **k)

    stepping.PushRun.step_contacts = counted
    try:
        sim._simulate(sc, st)
    finally:
        stepping.PushRun.step_contacts = orig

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
    hs = np.concatenate([np.full(n, h) for h, n in push_step_sizes(sc, float(st["dt"]))])
    t = np.concatenate([[0.0], np.cumsum(hs)])
    v = np.diff(FingerMotion.from_segments(sc.motion).position(t), axis=0) / hs[:, None]
    fd, fq = pm.finger_dof, pm.finger_qpos
    raw_rows = []
    for k, h in enumerate(hs):
        m.opt.timestep = h
        d.qvel[fd : fd + 2] = v[k]
        mujoco.mj_step(m, d)
        raw_rows.append((int(d.ncon), int(d.solver_niter[0]), float(d.qpos[fq]), float(d.qpos[fq + 1])))
    pr, rr = np.array(push_rows), np.array(raw_rows)
    n = min(len(pr), len(rr))
    out = {
        "recipe": f"mujoco@{name}",
        "probe": probe,
        "push_steps": len(pr),
        "raw_steps": len(rr),
        "ncon_sum": [int(pr[:, 0].sum()), int(rr[:, 0].sum())],
        "solver_iter_sum": [int(pr[:, 1].sum()), int(rr[:, 1].sum())],
        "finger_max_apart_m": float(np.hypot(*(pr[:n, 2:] - rr[:n, 2:]).T).max()),
        "switch_friction": bool(sc.contact.mu > 0 and st.get("contact_slide_friction_solref")),
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
