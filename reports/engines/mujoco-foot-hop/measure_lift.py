"""Why MuJoCo's sliding feet leave the floor: a foot's vertical speed against mu |v_t|.

MuJoCo's contact solve is a convex relaxation of Coulomb friction (Todorov 2014, like
Anitescu's): where a contact slides, the solution has the foot's normal velocity follow
mu |v_t| instead of 0, so the foot is launched upward and falls back under its own weight.
This probe tests that reading on every step of one push: for each foot in contact with the
floor at the step's start and sliding (|v_t| > 1 mm/s), the ratio of the foot's vertical
speed after the step to mu |v_t| (v_t: the foot point's horizontal velocity after the step).
Printed: the ratio's quantiles, the share of steps with a foot in the air, the largest
height (m, 0 = resting on the floor without penetration) and the predicted ballistic height
(mu |v_t|)^2 / (2 a), a = the foot's downward load per foot mass, g / foot_mass_fraction
(g with the default feet; the tripod's feet may carry less mass still, see the model).

Run: .venv/bin/python reports/engines/mujoco-foot-hop/measure_lift.py SWEEP SAMPLE SETTINGS_JSON
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from pushpose.engines.mujoco import stepping
from pushpose.engines.mujoco.settings import SUPPORT_RADIUS
from pushpose.registry import make_backend
from pushpose.scenario import load_scenario


def main() -> None:
    name, idx, settings = sys.argv[1], int(sys.argv[2]), json.loads(sys.argv[3])
    sc = load_scenario(Path("scenarios") / f"{name}.toml")
    sample = [s for _, s in sc.samples()][idx]
    mu = float(sample.plane.mu)
    ratios: list[float] = []
    airborne: list[float] = []
    heights: list[float] = []
    vts: list[float] = []
    state: dict = {}
    orig = stepping.PushRun.step_contacts

    def hooked(self, switch):
        out = orig(self, switch)
        d, pm = self.d, self.pm
        geoms = d.contact.geom[: d.ncon]
        touching = {int(g[0] if g[1] == pm.floor_geom else g[1]) for g in geoms if pm.floor_geom in g}
        oq, od = pm.obj_qpos, pm.obj_dof
        w = d.qvel[od + 2]
        feet = pm.foot_geoms
        r = d.geom_xpos[feet, :2] - d.qpos[oq : oq + 2]
        vt = d.qvel[od : od + 2] + w * np.stack([-r[:, 1], r[:, 0]], axis=1)
        speed = np.hypot(vt[:, 0], vt[:, 1])
        vz = d.qvel[pm.foot_qpos]
        z = d.geom_xpos[feet, 2] - SUPPORT_RADIUS
        prev = state.get("touch")
        if prev is not None:
            for j, g in enumerate(feet):
                if int(g) in prev and state["speed"][j] > 1e-3:
                    ratios.append(vz[j] / (mu * speed[j]))
                    vts.append(speed[j])
        airborne.append(float(np.mean([int(g) not in touching for g in feet])))
        heights.append(float(z.max()))
        state["touch"], state["speed"] = touching, speed
        return out

    stepping.PushRun.step_contacts = hooked
    tr = make_backend("mujoco", reference_check=False, **settings).run(sample)
    q = np.quantile(ratios, [0.05, 0.25, 0.5, 0.75, 0.95]) if ratios else []
    print(
        f"{name}[{idx}] s0 = {sample.start.s0:.4f} m, N = {tr.meta['support_points']}, mu = {mu}, {settings}"
    )
    print(f"steps {len(airborne)}; contact-and-sliding foot steps {len(ratios)}")
    print("vz / (mu |v_t|) quantiles 5/25/50/75/95 %: " + " ".join(f"{x:.3f}" for x in q))
    print(f"share of foot-steps in the air: {np.mean(airborne):.3f}; highest foot {max(heights):.3g} m")
    if vts:
        v = float(np.max(vts))
        a = 9.81 / min(1.0, float(settings.get("foot_mass_fraction", 1.0)))
        print(f"largest sliding |v_t| {v:.3f} m/s: ballistic (mu v)^2 / 2a = {(mu * v) ** 2 / (2 * a):.3g} m")


if __name__ == "__main__":
    main()
