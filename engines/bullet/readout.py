"""Reading a Bullet push out: poses from the joints, the contact from the true shape.

u and s are read at the engine's poses from the true shape's boundary point nearest the
finger centre (as the pymunk backend does for ellipses): the engine's walls are a convex
hull (an ellipse's an inscribed ``ellipse_sides``-gon) whose facets would quantise the
contact normal. The contact exists while Bullet reports a finger-wall contact point with a positive normal
force in the step just taken, or the true gap is within ``contact_gap``. The normal force
(N) is the sum over Bullet's finger-wall contact points of the last step; the tangential
force (N, on the object along the finger tangent z x n) the sum of their friction forces.
"""

from __future__ import annotations

import math

import numpy as np

from pushpose.geometry import ObjectShape

from ._pybullet import pb
from .model import BulletModel

__all__ = ["contact_forces", "finger_position", "nearest_contact", "object_state"]


def object_state(bm: BulletModel) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """((x, y, theta), (vx, vy, omega)) of the object in m, rad, m/s, rad/s."""
    if bm.obj_link < 0:
        (x, y, _), q = pb.getBasePositionAndOrientation(bm.body, physicsClientId=bm.cid)
        (vx, vy, _), (_, _, w) = pb.getBaseVelocity(bm.body, physicsClientId=bm.cid)
        th = pb.getEulerFromQuaternion(q)[2]
        return (x, y, th), (vx, vy, w)
    js = pb.getJointStates(bm.body, [0, 1, 2], physicsClientId=bm.cid)
    return (js[0][0], js[1][0], js[2][0]), (js[0][1], js[1][1], js[2][1])


def finger_position(bm: BulletModel) -> tuple[float, float]:
    """The finger centre (x, y), m."""
    js = pb.getJointStates(bm.finger, [0, 1], physicsClientId=bm.cid)
    return js[0][0], js[1][0]


def contact_forces(bm: BulletModel) -> tuple[int, float, float, float]:
    """(points, normal force N, tangential force N, least distance m) of the finger-wall
    contact of the last step (distance < 0: penetration; inf without points)."""
    cps = pb.getContactPoints(bm.finger, bm.body, 1, bm.obj_link, physicsClientId=bm.cid)
    normal = tangential = 0.0
    dmin = math.inf
    for c in cps:
        nx, ny = -c[7][0], -c[7][1]  # the finger's outward normal (contactNormalOnB reversed)
        fx = c[10] * c[11][0] + c[12] * c[13][0]
        fy = c[10] * c[11][1] + c[12] * c[13][1]
        normal += c[9]
        tangential += fx * -ny + fy * nx  # friction along z x n
        dmin = min(dmin, c[8])
    return len(cps), normal, tangential, dmin


def nearest_contact(
    obj: ObjectShape, radius: float, finger: tuple[float, float], pose: tuple[float, float, float]
) -> tuple[float, float, float, np.ndarray]:
    """(u deg, s m, gap m, body-frame point (2,)) of the true boundary point nearest the finger
    centre; ``gap`` is that distance minus the finger radius (< 0: penetration)."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    rx, ry = finger[0] - x, finger[1] - y
    local = np.array([c * rx + s * ry, -s * rx + c * ry])
    s_c = float(obj.s_of_point(local))
    p = obj.point(s_c)
    wx, wy = x + c * p[0] - s * p[1], y + s * p[0] + c * p[1]
    dist = math.hypot(wx - finger[0], wy - finger[1])
    u = math.degrees(math.atan2(wy - finger[1], wx - finger[0]))
    return u, s_c, dist - radius, p
