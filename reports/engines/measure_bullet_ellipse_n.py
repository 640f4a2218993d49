"""Bullet feet on the disc-ellipse push at s0 = 0.0408 m: error against the number of feet.

Run: .venv/bin/python reports/engines/measure_bullet_ellipse_n.py > reports/engines/bullet_ellipse_n.txt
"""

import dataclasses

import numpy as np

from pushpose.registry import make_backend
from pushpose.scenario import load_scenario

sc = load_scenario("scenarios/disc-ellipse.toml")
sc = dataclasses.replace(sc, start=dataclasses.replace(sc.start, s0=0.040767), sweep=None)
ref = make_backend("analytic").run(sc)
for n in (12, 24, 36):
    t = make_backend("bullet", support_points=n).run(sc)
    both = (t.contact != "none") & (ref.contact != "none")
    du = np.abs(t.u[both] - ref.u[both]).max()
    dth = np.abs(t.pose[:, 2] - ref.pose[:, 2]).max()
    print(f"N = {t.meta['support_points']}: max|du| = {du:.3f} deg, max|dtheta| = {dth:.3f} deg")
