"""One Bullet push of a held-out sample against the analytic model, with the finger-wall
manifold recorded every step.

Prints max |du|, |dtheta_end| (deg), then every ``--every``-th output row: t, u (engine,
analytic), theta (engine, analytic), and the manifold of the last step of that row: number
of points and the spread of their normals (deg); the normal force (N) and the ratio
f_t / f_n of engine and model, and the model's finger contact mode.

Run: .venv/bin/python reports/engines/bullet-heldout/probe_push.py SCENARIO.toml SAMPLE
     [--every K] [--wall-half H] [key=value ...]
"""

from __future__ import annotations

import ast
import math
import sys

import numpy as np

import pushpose.engines.bullet.model as model
import pushpose.engines.bullet.stepping as stepping
from pushpose.engines.bullet._pybullet import pb
from pushpose.registry import make_backend
from pushpose.scenario import load_scenario
from pushpose.studies.compare import agreement


def main(argv: list[str]) -> None:
    every = 5
    if "--every" in argv:
        k = argv.index("--every")
        every = int(argv[k + 1])
        argv = argv[:k] + argv[k + 2 :]
    if "--wall-half" in argv:  # the walls' half height, m (5e-3 before the fix)
        k = argv.index("--wall-half")
        model.WALL_HALF = float(argv[k + 1])
        argv = argv[:k] + argv[k + 2 :]
    path, idx, *kv = argv
    settings = {k: ast.literal_eval(v) for k, v in (a.split("=", 1) for a in kv)}
    log: list[tuple[int, float, float, float]] = []
    original = stepping.contact_forces

    def recorded(bm):
        cps = pb.getContactPoints(bm.finger, bm.body, 1, bm.obj_link, physicsClientId=bm.cid)
        angles = [math.degrees(math.atan2(-c[7][1], -c[7][0])) for c in cps]
        spread = (max(angles) - min(angles)) if cps else 0.0
        fn = sum(c[9] for c in cps)
        # total force on the object from the finger (world x, y)
        fx = sum(-c[7][0] * c[9] + c[10] * c[11][0] + c[12] * c[13][0] for c in cps)
        fy = sum(-c[7][1] * c[9] + c[10] * c[11][1] + c[12] * c[13][1] for c in cps)
        log.append((len(cps), spread, fn, math.degrees(math.atan2(fy, fx)) if cps else math.nan))
        return original(bm)

    stepping.contact_forces = recorded
    _, sc = list(load_scenario(path).samples())[int(idx)]
    ref = make_backend("analytic").run(sc).to_dataframe()
    tr = make_backend("bullet", **settings).run(sc)
    df = tr.to_dataframe()
    a = agreement(ref, df)
    print(
        f"{path}[{idx}] {settings}: u_max {a['u_max_deg']:.4f} theta_end {a['theta_end_deg']:.4f} "
        f"pos_end {a['position_end_m']:.3g} N={tr.meta.get('support_points')}"
    )
    n_sub = len(log) // (len(df) - 1)
    counts = np.array([c[0] for c in log])
    print("steps by manifold size:", {int(k): int((counts == k).sum()) for k in np.unique(counts)})
    print(
        "   t   u_eng   u_ref   du   th_eng  th_ref  dth  npts spread  "
        "fn_eng fn_ref ft/fn_eng ft/fn_ref ref_mode"
    )
    ft = df["tangential_force"] if "tangential_force" in df else 0.0 * df["normal_force"]
    for i in range(0, len(df), every):
        j = min(len(log) - 1, max(0, i * n_sub - 1))
        npts, spread = log[j][:2]
        u_e, u_r = df["u"].iloc[i], ref["u"].iloc[i]
        th_e, th_r = df["theta"].iloc[i], ref["theta"].iloc[i]
        print(
            f"{df['t'].iloc[i]:5.2f} {u_e:7.2f} {u_r:7.2f} {u_e - u_r:5.2f} {th_e:7.2f} {th_r:7.2f} "
            f"{th_e - th_r:5.2f} {npts:3d} {spread:6.2f} {df['normal_force'].iloc[i]:6.3f} "
            f"{ref['normal_force'].iloc[i]:6.3f} {ft.iloc[i] / max(df['normal_force'].iloc[i], 1e-12):7.3f} "
            f"{ref['tangential_force'].iloc[i] / max(ref['normal_force'].iloc[i], 1e-12):7.3f} "
            f"{ref['finger_contact'].iloc[i] if 'finger_contact' in ref else ''}"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
