"""Bullet support friction against Coulomb friction of the same points, for four twists (vx, vy, omega).

Run: .venv/bin/python reports/engines/measure_bullet_wrench.py > reports/engines/bullet_wrench.txt
"""
import numpy as np, pybullet as pb, math, sys
from pushpose.engines.bullet import build_world, SETTINGS
from pushpose.engines.bullet.stepping import PushRun
from pushpose.geometry import PolygonShape, DiscFinger
tri = PolygonShape.from_listed(np.array([[0, 0], [0.12, 0], [0.04, 0.09]]))
def accel(support, twist, n=36, steps=5):
    st = {s.name: s.default for s in SETTINGS}; st.update(support=support, support_points=n)
    bm = build_world(tri, st, mass=0.1, plane_mu=0.3, g=9.81, finger=DiscFinger(radius=0.01), contact_mu=0.0, pressure=None)

    run = PushRun.__new__(PushRun); run.settings = st
    run._settle(bm, (0.0, 0.0, 0.0), 1e-3)
    pb.resetJointState(bm.finger, 0, 1.0, 0.0, physicsClientId=bm.cid)  # far away
    for j in range(3):
        pb.resetJointState(bm.body, j, 0.0, twist[j], physicsClientId=bm.cid)
    zero = np.array([1.0, 0.0])
    for _ in range(steps):
        run._drive(bm, zero, np.zeros(2))
        pb.stepSimulation(physicsClientId=bm.cid)
    v = [pb.getJointState(bm.body, j, physicsClientId=bm.cid)[1] for j in range(3)]
    th = pb.getJointState(bm.body, 2, physicsClientId=bm.cid)[0]
    pts, w = bm.points, bm.weights
    bm.close()
    a = (np.array(v) - twist) / (steps * 1e-3)
    # expected: Coulomb friction of the same points at the mean twist
    tw = 0.5 * (np.array(v) + twist)
    c, s = math.cos(th/2), math.sin(th/2)
    pw = pts @ np.array([[c, s], [-s, c]])
    vel = np.stack([tw[0] - tw[2] * pw[:, 1], tw[1] + tw[2] * pw[:, 0]], 1)
    f = -0.3 * 9.81 * 0.1 * w[:, None] * vel / np.linalg.norm(vel, axis=1)[:, None]
    F = f.sum(0); T = float((pw[:, 0] * f[:, 1] - pw[:, 1] * f[:, 0]).sum())
    exp = np.array([F[0] / 0.1, F[1] / 0.1, T / (0.1 * tri.gyration_sq)])
    return a, exp
for sup in ("feet", "feet_z"):
    for tw in ((0.1, 0.0, 0.0), (0.0, 0.0, 3.0), (0.1, 0.0, 3.0), (0.05, 0.08, -2.0)):
        a, e = accel(sup, np.array(tw))
        print(sup, tw, "bullet", np.round(a, 3), "coulomb", np.round(e, 3), "angle err deg", round(math.degrees(math.atan2(a[1], a[0]) - math.atan2(e[1], e[0])), 2))
