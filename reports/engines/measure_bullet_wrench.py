"""Bullet support friction against Coulomb friction of the same points, for four twists (vx, vy, omega).

Prints Bullet's mean acceleration (ax, ay, alpha) over 5 steps from the twist, with the finger
far away, and Coulomb's for the same support points at the mean twist.

Run: .venv/bin/python reports/engines/measure_bullet_wrench.py > reports/engines/bullet_wrench.txt
"""

import math

import numpy as np
import pybullet as pb

from pushpose.engines.bullet import SETTINGS, build_world
from pushpose.engines.bullet.stepping import PushRun
from pushpose.geometry import DiscFinger, PolygonShape

TRI = PolygonShape.from_listed(np.array([[0, 0], [0.12, 0], [0.04, 0.09]]))
MU, G, M = 0.3, 9.81, 0.1


def accel(support: str, twist: np.ndarray, n: int = 36, steps: int = 5):
    st = {s.name: s.default for s in SETTINGS}
    st.update(support=support, support_points=n)
    disc = DiscFinger(radius=0.01)
    bm = build_world(TRI, st, mass=M, plane_mu=MU, g=G, finger=disc, contact_mu=0.0, pressure=None)
    run = PushRun.__new__(PushRun)
    run.settings = st
    run._settle(bm, (0.0, 0.0, 0.0), 1e-3)
    for j in range(3):
        pb.resetJointState(bm.body, j, 0.0, twist[j], physicsClientId=bm.cid)
    far = np.array([1.0, 0.0])
    for _ in range(steps):
        run._drive(bm, far, np.zeros(2))
        pb.stepSimulation(physicsClientId=bm.cid)
    v = np.array([pb.getJointState(bm.body, j, physicsClientId=bm.cid)[1] for j in range(3)])
    th = pb.getJointState(bm.body, 2, physicsClientId=bm.cid)[0]
    pts, w = bm.points, bm.weights
    bm.close()
    a = (v - twist) / (steps * 1e-3)
    tw = 0.5 * (v + twist)
    c, s = math.cos(th / 2), math.sin(th / 2)
    pw = pts @ np.array([[c, s], [-s, c]])
    vel = np.stack([tw[0] - tw[2] * pw[:, 1], tw[1] + tw[2] * pw[:, 0]], 1)
    f = -MU * G * M * w[:, None] * vel / np.linalg.norm(vel, axis=1)[:, None]
    torque = float((pw[:, 0] * f[:, 1] - pw[:, 1] * f[:, 0]).sum())
    return a, np.array([*(f.sum(0) / M), torque / (M * TRI.gyration_sq)])


for sup in ("feet", "feet_z"):
    for tw in ((0.1, 0.0, 0.0), (0.0, 0.0, 3.0), (0.1, 0.0, 3.0), (0.05, 0.08, -2.0)):
        a, e = accel(sup, np.array(tw))
        rel = abs(a[2] - e[2]) / abs(e[2]) if abs(e[2]) > 1e-3 else float("nan")
        print(f"{sup} twist {tw}: bullet {np.round(a, 3)} coulomb {np.round(e, 3)} torque error {rel:.1%}")
