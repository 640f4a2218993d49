"""CPU time (ms, min of 5) of the settling a push does before it starts, beside the whole push and
the raw step time (the scorecard's denominator), on one probe and recipe.

Usage: python settle_share.py PROBE RECIPE   (PROBE: figure5-triangle or disc-ellipse)
"""

import sys
import time

import mujoco

from pushpose.engines.mujoco import model as mm
from pushpose.geometry import initial_pose, make_finger, make_object
from pushpose.pressure import scenario_pressure
from pushpose.registry import get_backend
from pushpose.studies.scorecard import overhead_probe, recipes_for


def main() -> None:
    name, recipe = sys.argv[1], sys.argv[2]
    sc = overhead_probe(name, 0.05)
    cls = get_backend("mujoco")
    rec = {r.name: r for r in recipes_for("mujoco")}[recipe]
    sim = cls(**dict(rec.settings))
    st = sim.settings_for(sc)
    obj, finger = make_object(sc.object, file=sc.source), make_finger(sc.finger)
    pm = mm.cached_model(
        obj,
        st,
        mass=sc.object.mass,
        plane_mu=sc.plane.mu,
        g=sc.plane.g,
        finger=finger,
        contact_mu=sc.contact.mu,
        pressure=scenario_pressure(sc, obj),
    )
    pose = initial_pose(finger, obj, sc.start.s0, float(finger.u_internal(sc.start.u0)))
    steps = sim._simulate(sc, st).meta["steps"]
    best = {"settle": 1e9, "push": 1e9, "raw_step": 1e9}
    for _ in range(5):
        d = mujoco.MjData(pm.model)
        d.qpos[pm.obj_qpos : pm.obj_qpos + 3] = pose
        c = time.process_time()
        mm.settle(pm, d, float(st["settle_time"]))
        best["settle"] = min(best["settle"], time.process_time() - c)
        c = time.process_time()
        sim._simulate(sc, st)
        best["push"] = min(best["push"], time.process_time() - c)
        best["raw_step"] = min(best["raw_step"], cls.raw_step_seconds(sc, **dict(rec.settings)))
    share = best["settle"] / (steps * best["raw_step"])
    ms = {k: round(v * 1e3, 3) for k, v in best.items()}
    print(name, recipe, ms, "steps", steps, f"settle / (steps x raw step) = {share:.3f}")


if __name__ == "__main__":
    main()
