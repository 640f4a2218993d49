"""Every Bullet step of one push in a time window: the finger-wall manifold's points.

Per step and point: t (s); the point's normal (on the object, world): its in-plane
direction (deg) and z component; the true shape's normal direction at the finger (deg,
from the engine's pose); the normal force f_n (N); the two friction forces (N) with their
directions (x, y, z); the point's distance and the true gap (m).

Run: .venv/bin/python reports/engines/bullet-heldout/probe_steps.py SCENARIO.toml SAMPLE T0 T1
     [--wall-half H] [key=value ...]
"""

from __future__ import annotations

import ast
import math
import sys

import pushpose.engines.bullet.model as model
import pushpose.engines.bullet.stepping as stepping
from pushpose.engines.bullet._pybullet import pb
from pushpose.engines.bullet.readout import finger_position, nearest_contact, object_state
from pushpose.registry import make_backend
from pushpose.scenario import load_scenario


def main(argv: list[str]) -> None:
    if "--wall-half" in argv:  # the walls' half height, m (5e-3 before the fix)
        k = argv.index("--wall-half")
        model.WALL_HALF = float(argv[k + 1])
        argv = argv[:k] + argv[k + 2 :]
    path, idx, t0, t1, *kv = argv
    settings = {k: ast.literal_eval(v) for k, v in (a.split("=", 1) for a in kv)}
    _, sc = list(load_scenario(path).samples())[int(idx)]
    sim = make_backend("bullet", **settings)
    dt = float(sim.settings_for(sc)["dt"])
    step = [0]
    original = stepping.contact_forces
    from pushpose.geometry import make_object

    obj = make_object(sc.object)

    def recorded(bm):
        step[0] += 1
        t = step[0] * dt
        if float(t0) <= t <= float(t1):
            cps = pb.getContactPoints(bm.finger, bm.body, 1, bm.obj_link, physicsClientId=bm.cid)
            q, _ = object_state(bm)
            fp = finger_position(bm)
            u, _, gap, _ = nearest_contact(obj, sc.finger.radius, fp, q)
            for c in cps:
                ang = math.degrees(math.atan2(-c[7][1], -c[7][0]))
                d1 = ",".join(f"{x:+.4f}" for x in c[11])
                d2 = ",".join(f"{x:+.4f}" for x in c[13])
                print(
                    f"{t:.3f} n {ang:8.3f} nz {-c[7][2]:+.5f} true {u:8.3f} fn {c[9]:7.4f} "
                    f"f1 {c[10]:+8.4f} ({d1}) "
                    f"f2 {c[12]:+8.4f} ({d2}) d {c[8]:+.2e} gap {gap:+.2e}"
                )
            if not cps:
                print(f"{t:.3f} no points, true {u:8.3f} gap {gap:+.2e}")
        return original(bm)

    stepping.contact_forces = recorded
    sim.run(sc)


if __name__ == "__main__":
    main(sys.argv[1:])
