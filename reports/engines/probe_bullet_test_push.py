"""The push of tests/test_bullet_backend.py (Figure 5 triangle, s0 = 0.05 m) against the analytic
model on the feet's own points and loads and on the true support (max |du| and |dtheta|, deg).

Run: .venv/bin/python reports/engines/probe_bullet_test_push.py [key=value ...]
"""

import ast
import dataclasses
import sys

import numpy as np

from pushpose.engines.bullet import SETTINGS, BulletSimulator
from pushpose.engines.bullet.support import bullet_support
from pushpose.geometry import PolygonShape
from pushpose.registry import make_backend
from pushpose.scenario import PressureSpec, load_scenario

TRI = PolygonShape.from_listed(np.array([[0.0, 0.0], [0.12, 0.0], [0.04, 0.09]]))
over = {k: ast.literal_eval(v) for k, v in (a.split("=", 1) for a in sys.argv[1:])}
sc = load_scenario("scenarios/figure5-triangle.toml")
sc = dataclasses.replace(sc, start=dataclasses.replace(sc.start, s0=0.05), sweep=None)
n = over.get("support_points", {s.name: s.default for s in SETTINGS}["support_points"])
pts, w = bullet_support(TRI, None, n)
spec = PressureSpec(kind="points", points=tuple(map(tuple, pts)), weights=tuple(w))
same = dataclasses.replace(sc, plane=dataclasses.replace(sc.plane, pressure=spec))
traj = BulletSimulator(**over).run(sc)
for name, ref in (
    ("same points", make_backend("analytic").run(same)),
    ("true support", make_backend("analytic").run(sc)),
):
    both = (traj.contact != "none") & (ref.contact != "none")
    du = np.abs(traj.u[both] - ref.u[both]).max()
    dth = np.abs(traj.pose[:, 2] - ref.pose[:, 2]).max()
    print(
        f"{over} N={traj.meta['support_points']} on {traj.meta['feet_bodies']} multibodies, "
        f"{name}: max|du| {du:.4f} deg, max|dtheta| {dth:.4f} deg"
    )
