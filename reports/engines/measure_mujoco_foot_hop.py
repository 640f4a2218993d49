"""MuJoCo's support feet leave the floor while they slide: feet in contact and their heights.

At every tenth output row of one push (the tripod-triangle sweep's sample 3, three feet, or
any sweep and sample): the number of feet touching the floor, the feet's lowest and highest
slide coordinate (m, 0 = one sphere radius above the floor), their largest vertical speed and
the object's speed (m/s).

Run: .venv/bin/python reports/engines/measure_mujoco_foot_hop.py SWEEP SAMPLE SETTINGS_JSON
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from pushpose.engines.mujoco import stepping
from pushpose.registry import make_backend
from pushpose.scenario import load_scenario


def main() -> None:
    name, idx, settings = sys.argv[1], int(sys.argv[2]), json.loads(sys.argv[3])
    sc = load_scenario(Path("scenarios") / f"{name}.toml")
    sample = [s for _, s in sc.samples()][idx]
    rows = []
    record = stepping.PushRun.record

    def logged(self, i, t):
        record(self, i, t)
        d, pm = self.d, self.pm
        geoms = d.contact.geom[: d.ncon]
        feet = int((geoms == pm.floor_geom).any(axis=1).sum())
        z = d.qpos[pm.foot_qpos]
        vz = np.abs(d.qvel[pm.foot_qpos]).max()
        v = math.hypot(d.qvel[pm.obj_dof], d.qvel[pm.obj_dof + 1])
        rows.append((t, feet, z.min(), z.max(), vz, v))

    stepping.PushRun.record = logged
    traj = make_backend("mujoco", reference_check=False, **settings).run(sample)
    print(f"{name}[{idx}] s0 = {sample.start.s0:.4f} m, N = {traj.meta['support_points']} feet, {settings}")
    print("t_s feet_touching z_min_m z_max_m max_foot_vz_m_s object_speed_m_s")
    for t, feet, z0, z1, vz, v in rows[::10]:
        print(f"{t:.2f} {feet} {z0:.2e} {z1:.2e} {vz:.3e} {v:.3f}")


if __name__ == "__main__":
    main()
