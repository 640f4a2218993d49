"""The feet on several multibodies: their friction against Coulomb's law, their weights, the gears.

For the triangle of ``tests/test_bullet_backend.py`` (m = 0.1 kg, mu = 0.3) built with the
given settings: how the feet are split over multibodies; after settling and one step at
rest, the largest relative error of a foot's floor force against its share m w_i g; then
from the body-frame twist (vx, vy, omega) with the finger away, Bullet's mean acceleration
over 5 steps against Coulomb's law of the same points (the oracle of the backend's test),
as the largest error over the wrench's size, and the largest difference between the
object's planar joints and those of the further multibodies (m or rad).

Run: .venv/bin/python reports/engines/measure_bullet_feet_groups.py '{"support_points": 63}' '[0.1, 0, 3]'
"""

from __future__ import annotations

import json
import math
import sys
from itertools import pairwise

import numpy as np

from pushpose.engines.bullet import SETTINGS, build_world
from pushpose.engines.bullet._pybullet import pb
from pushpose.engines.bullet.stepping import PushRun
from pushpose.geometry import DiscFinger, PolygonShape

TRI = PolygonShape.from_listed(np.array([[0.0, 0.0], [0.12, 0.0], [0.04, 0.09]]))
MU, G, M = 0.3, 9.81, 0.1


def coulomb(pts, w, twist, th):
    c, s = math.cos(th), math.sin(th)
    pw = pts @ np.array([[c, s], [-s, c]])
    vel = np.stack([twist[0] - twist[2] * pw[:, 1], twist[1] + twist[2] * pw[:, 0]], axis=1)
    f = -MU * G * M * w[:, None] * vel / np.linalg.norm(vel, axis=1)[:, None]
    torque = float((pw[:, 0] * f[:, 1] - pw[:, 1] * f[:, 0]).sum())
    return np.array([*(f.sum(0) / M), torque / (M * TRI.gyration_sq)])


def main(over: dict, twist: np.ndarray) -> str:
    st = {s.name: s.default for s in SETTINGS}
    st.update(over)
    bm = build_world(
        TRI, st, mass=M, plane_mu=MU, g=G, finger=DiscFinger(radius=0.01), contact_mu=0.0, pressure=None
    )
    try:
        run = PushRun.__new__(PushRun)
        run.settings = st
        run._settle(bm, (0.0, 0.0, 0.0), st["dt"])
        far = np.array([1.0, 0.0])
        run._drive(bm, far, np.zeros(2))
        pb.stepSimulation(physicsClientId=bm.cid)
        press = [
            sum(c[9] for c in pb.getContactPoints(p.body, bm.floor, link, -1, physicsClientId=bm.cid))
            for p in bm.bodies
            for link in p.feet
        ]
        share = float(np.abs(np.array(press) / (M * G * bm.weights) - 1).max())
        run._settle(bm, (0.0, 0.0, 0.0), st["dt"])
        for p in bm.bodies:
            for j in range(3):
                pb.resetJointState(p.body, j, 0.0, float(twist[j]), physicsClientId=bm.cid)
        states = [(twist.astype(float), 0.0)]
        drift = 0.0
        for _ in range(5):
            run._drive(bm, far, np.zeros(2))
            pb.stepSimulation(physicsClientId=bm.cid)
            js = pb.getJointStates(bm.body, [0, 1, 2], physicsClientId=bm.cid)
            states.append((np.array([q[1] for q in js]), js[2][0]))
            q0 = np.array([q[0] for q in js])
            for p in bm.bodies[1:]:
                q = np.array([s[0] for s in pb.getJointStates(p.body, [0, 1, 2], physicsClientId=bm.cid)])
                drift = max(drift, float(np.abs(q - q0).max()))
        a = (states[-1][0] - states[0][0]) / (5 * st["dt"])
        exp = np.mean(
            [
                coulomb(bm.points, bm.weights, 0.5 * (v0 + v1), 0.5 * (t0 + t1))
                for (v0, t0), (v1, t1) in pairwise(states)
            ],
            axis=0,
        )
        err = float(np.abs(a - exp).max() / np.abs(exp).max())
        sizes = [len(p.feet) for p in bm.bodies]
        return (
            f"{over} twist {twist.tolist()}: N {bm.n_support} on {len(bm.bodies)} multibodies {sizes}; "
            f"foot weight share error {share:.1e}; friction vs Coulomb {100 * err:.3f} % of the wrench; "
            f"gear drift {drift:.1e}"
        )
    finally:
        bm.close()


if __name__ == "__main__":
    print(main(json.loads(sys.argv[1]), np.array(json.loads(sys.argv[2]), dtype=float)))
