"""Building the Bullet world of one push in a fresh ``p.DIRECT`` client.

* The floor is a static plane (friction 1; Bullet multiplies the two coefficients, so a
  foot's own friction is ``plane.mu``).
* ``"feet"`` / ``"feet_z"``: the object is a fixed-base multibody whose first three links
  are the planar joints (x slide, y slide, z hinge), the third carrying the walls (a convex
  prism of the outline) and the object's remaining mass and inertia. Each support point is
  a sphere on its own chain below it: with ``"feet"`` a local x slide, a local y slide (both
  held at 0 by stiff position motors) and a z slide, the sphere of mass ``foot_mass``
  pressing with the rest of its load ``m w_i g`` as a constant applied force; with
  ``"feet_z"`` only the z slide, the sphere of mass ``m w_i`` (MuJoCo's construction).
  One multibody holds at most :func:`feet_per_body` feet (``createMultiBody`` builds at
  most 128 links and pybullet's joint-state calls fail above 128 degrees of freedom);
  further feet go on further fixed-base multibodies of the same three planar joints, whose
  joints follow the object's by three gear constraints (ratio -1: equal velocities), and
  every body's hinge link carries the object's remaining mass and inertia in proportion
  to its feet (a light hinge between the feet and the gear leaves the solver a chain of
  light links, and the friction far off Coulomb's).
  The walls' hull is by default nearly flat, 2 um high about the finger centre's plane
  (``walls``, :func:`walls_kind`): Bullet's GJK between the finger's sphere and a tall
  prism of many vertices misplaces the normal by degrees, and tilts it out of the plane
  so the finger's friction rows leave the plane.
* ``"box"``: one free rigid body, the prism of the outline standing on the floor, Bullet's
  default pyramid friction (the naive recipe).
* The finger is a fixed-base multibody of two heavy links on x and y slides, the second a
  sphere of the finger's radius centred at the walls' mid-height.

Pitfalls met (see ``/work/shared/notes/engines.md``): a convex hull's default 1 mm margin
rounds it, and ``changeDynamics(collisionMargin=...)`` on a multibody link acts on the base,
so the walls' shape is shared with the (collision-free) base and its margin set there;
``changeDynamics`` ignores ``lateralFriction`` when passed together with
``activationState``, so each property is set in its own call; the default joint motors
are switched off.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pushpose.engines.support import engine_outline
from pushpose.errors import BackendError
from pushpose.geometry import DiscFinger, ObjectShape
from pushpose.pressure import SupportPressure

from ._pybullet import pb
from .layout import LayoutError, feet_layout, feet_per_body
from .settings import BODY_Z, FLAT_HALF, SUPPORT_RADIUS, TINY_MASS, WALL_HALF

__all__ = ["BulletModel", "FeetBody", "build_world", "feet_per_body", "walls_kind"]

Array = NDArray[np.float64]
_Q = [0.0, 0.0, 0.0, 1.0]
# collision groups: walls 1, finger 2, feet 4, floor 8
_WALLS, _FINGER, _FEET, _FLOOR = 1, 2, 4, 8


@dataclass
class FeetBody:
    """One multibody of feet: its id, its foot links (K,), motor-held slide joints and the
    constant downward forces on its feet (K,), N. Its links 0, 1, 2 are planar joints."""

    body: int
    feet: list[int]
    holds: list[int]
    loads: Array


@dataclass
class BulletModel:
    """A built push world: the client id and where its parts are.

    ``body`` is the object multibody; with feet its links 0, 1, 2 are the planar joints
    (x, y, theta), ``obj_link`` (2) carries the walls; with ``"box"`` the object is the
    base (``obj_link`` -1). ``bodies`` are the multibodies carrying the feet, the first the
    object's own; the others' planar joints follow the object's by the ``gears``
    constraints (a multibody holds at most :func:`feet_per_body` feet).
    ``points`` (N, 2) body frame (m) and ``weights`` (N,) are the support points.
    """

    cid: int
    support: str
    body: int
    obj_link: int
    finger: int
    floor: int
    points: Array
    weights: Array
    bodies: list[FeetBody] = field(default_factory=list)
    gears: list[int] = field(default_factory=list)

    @property
    def n_support(self) -> int:
        return len(self.weights)

    def close(self) -> None:
        if pb.isConnected(self.cid):
            pb.disconnect(self.cid)


def _dyn(cid: int, body: int, link: int, **kw: Any) -> None:
    """One ``changeDynamics`` call per property (some combinations are silently dropped)."""
    for key, value in kw.items():
        pb.changeDynamics(body, link, physicsClientId=cid, **{key: value})


def _multibody(
    cid: int, masses, cols, pos, parents, types, axes, base_col: int = -1, base_pos=(0, 0, 0), inertial=None
):
    n = len(masses)
    inertial = inertial or {}
    return pb.createMultiBody(
        0.0,
        base_col,
        -1,
        list(base_pos),
        _Q,
        linkMasses=list(masses),
        linkCollisionShapeIndices=list(cols),
        linkVisualShapeIndices=[-1] * n,
        linkPositions=[list(map(float, p)) for p in pos],
        linkOrientations=[_Q] * n,
        linkInertialFramePositions=[list(map(float, inertial.get(j, (0.0, 0.0, 0.0)))) for j in range(n)],
        linkInertialFrameOrientations=[_Q] * n,
        linkParentIndices=list(parents),
        linkJointTypes=list(types),
        linkJointAxis=list(axes),
        physicsClientId=cid,
    )


def walls_kind(settings: Mapping[str, Any]) -> str:
    """The walls the feet recipes build, ``"flat"`` or ``"prism"`` (the ``walls`` setting,
    ``"auto"`` resolved: flat for every shape)."""
    kind = str(settings["walls"])
    return "flat" if kind == "auto" else kind


def _walls_shape(cid: int, shape: ObjectShape, half: float, sides: int) -> int:
    """The convex hull of the outline's prism of half-height ``half`` (m) about the frame."""
    outline = engine_outline(shape, sides)
    verts = [[float(p[0]), float(p[1]), z] for z in (-half, half) for p in outline]
    return pb.createCollisionShape(pb.GEOM_MESH, vertices=verts, physicsClientId=cid)


def build_world(
    shape: ObjectShape,
    settings: Mapping[str, Any],
    *,
    mass: float,
    plane_mu: float,
    g: float,
    finger: DiscFinger,
    contact_mu: float,
    pressure: SupportPressure | None,
) -> BulletModel:
    """Connect a fresh DIRECT client and build floor, object and finger in it."""
    support = str(settings["support"])
    dt = float(settings["dt"])
    cid = pb.connect(pb.DIRECT)
    try:
        pb.setGravity(0.0, 0.0, -g, physicsClientId=cid)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=dt,
            numSubSteps=0,
            numSolverIterations=int(settings["iterations"]),
            solverResidualThreshold=float(settings["residual_threshold"]),
            enableConeFriction=int(bool(settings["cone"]) and support != "box"),
            deterministicOverlappingPairs=1,
            contactBreakingThreshold=float(settings["contact_breaking"]),
            physicsClientId=cid,
        )
        floor = pb.createMultiBody(
            0.0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=cid), physicsClientId=cid
        )
        _dyn(cid, floor, -1, lateralFriction=1.0)
        pb.setCollisionFilterGroupMask(floor, -1, _FLOOR, _FEET, physicsClientId=cid)
        if support == "box":
            model = _box(cid, shape, settings, mass, plane_mu, pressure, floor)
        else:
            model = _feet(cid, shape, settings, mass, plane_mu, g, pressure, floor, support)
        model.finger = _finger(cid, finger, float(settings["finger_mass"]), contact_mu, support)
        return model
    except BaseException:
        pb.disconnect(cid)
        raise


def _box(cid, shape, settings, mass, plane_mu, pressure, floor) -> BulletModel:
    # the prism stands on the floor: its frame at the walls' mid-height BODY_Z... but for a
    # box the walls reach the floor, so the prism is 2 BODY_Z high
    walls = _walls_shape(cid, shape, BODY_Z, int(settings["ellipse_sides"]))
    com = np.zeros(2) if pressure is None else np.asarray(pressure.com, dtype=float)
    gyr = shape.gyration_sq if pressure is None else pressure.gyration_sq
    body = pb.createMultiBody(
        float(mass),
        walls,
        -1,
        [0.0, 0.0, BODY_Z],
        _Q,
        baseInertialFramePosition=[float(com[0]), float(com[1]), 0.0],
        physicsClientId=cid,
    )
    izz = mass * gyr
    _dyn(cid, body, -1, collisionMargin=float(settings["collision_margin"]))
    _dyn(cid, body, -1, localInertiaDiagonal=[izz, izz, izz])
    _dyn(cid, body, -1, lateralFriction=float(plane_mu))
    _dyn(cid, body, -1, linearDamping=0.0, angularDamping=0.0)
    _dyn(cid, body, -1, activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING)
    pb.setCollisionFilterGroupMask(body, -1, _WALLS | _FEET, _FINGER | _FLOOR, physicsClientId=cid)
    pts = com[None, :]
    return BulletModel(cid, "box", body, -1, -1, floor, pts, np.ones(1))


def _feet(cid, shape, settings, mass, plane_mu, g, pressure, floor, support) -> BulletModel:
    try:
        lay = feet_layout(shape, pressure, settings, mass)
    except LayoutError as e:  # the backend refuses these settings before it builds
        raise BackendError(e.reason, kind="numerical") from None
    points, weights, groups, mf = lay.points, lay.weights, lay.groups, lay.foot_masses
    m_obj, c_obj, izz, n = lay.m_obj, lay.c_obj, lay.izz, len(lay.weights)
    half = FLAT_HALF if walls_kind(settings) == "flat" else WALL_HALF
    walls = _walls_shape(cid, shape, half, int(settings["ellipse_sides"]))
    sphere = pb.createCollisionShape(pb.GEOM_SPHERE, radius=SUPPORT_RADIUS, physicsClientId=cid)
    # each body's hinge link carries the object's rest in proportion to its feet: a light
    # hinge between feet and gear would leave the solver a chain of light links
    parts = []
    for k, idx in enumerate(groups):
        share = len(idx) / n
        parts.append(
            _feet_body(
                cid,
                settings,
                support,
                points[idx],
                mf[idx],
                plane_mu,
                walls if k == 0 else -1,
                sphere,
                m_obj * share,
                c_obj,
                izz * share,
            )
        )
    body = parts[0][0]
    gears = []
    for other, _, _ in parts[1:]:
        for j in range(3):  # the other bodies' planar joints follow the object's
            c = pb.createConstraint(
                body, j, other, j, pb.JOINT_GEAR, [0, 0, 1], [0, 0, 0], [0, 0, 0], physicsClientId=cid
            )
            pb.changeConstraint(
                c, gearRatio=-1.0, maxForce=1e12, erp=float(settings["gear_erp"]), physicsClientId=cid
            )
            gears.append(c)
    loads = (mass * weights - mf) * g if support == "feet" else np.zeros(n)
    bodies = [
        FeetBody(b, feet, holds, loads[idx]) for (b, feet, holds), idx in zip(parts, groups, strict=True)
    ]
    return BulletModel(cid, support, body, 2, -1, floor, points, weights, bodies=bodies, gears=gears)


def _feet_body(cid, settings, support, points, mf, plane_mu, walls, sphere, m_hinge, c_hinge, izz):
    """One fixed-base multibody: x, y slides and a z hinge (link 2: mass ``m_hinge`` kg at
    ``c_hinge`` (2,) m, inertia ``izz`` kg m^2, the walls' shape ``walls`` or none), then the
    feet at ``points`` (K, 2) m of masses ``mf`` (K,) kg. Returns (body, foot links, held
    slide joints)."""
    masses = [TINY_MASS, TINY_MASS, float(m_hinge)]
    cols = [-1, -1, walls]
    pos = [(0, 0, 0), (0, 0, 0), (0, 0, BODY_Z)]
    parents = [0, 1, 2]
    types = [pb.JOINT_PRISMATIC, pb.JOINT_PRISMATIC, pb.JOINT_REVOLUTE]
    axes = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    feet, holds = [], []
    z_foot = -BODY_Z + SUPPORT_RADIUS
    for i, p in enumerate(points):
        first = len(masses)
        if support == "feet":
            masses += [TINY_MASS, TINY_MASS, float(mf[i])]
            cols += [-1, -1, sphere]
            pos += [(p[0], p[1], z_foot), (0, 0, 0), (0, 0, 0)]
            parents += [3, first + 1, first + 2]
            types += [pb.JOINT_PRISMATIC] * 3
            axes += [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
            holds += [first, first + 1]
            feet.append(first + 2)
        else:
            masses.append(float(mf[i]))
            cols.append(sphere)
            pos.append((p[0], p[1], z_foot))
            parents.append(3)
            types.append(pb.JOINT_PRISMATIC)
            axes.append([0, 0, 1])
            feet.append(first)
    # the object's base shares the walls' shape (so its margin can be set) and collides with nothing
    inertial = {2: (c_hinge[0], c_hinge[1], 0.0)}
    body = _multibody(cid, masses, cols, pos, parents, types, axes, base_col=walls, inertial=inertial)
    if pb.getNumJoints(body, physicsClientId=cid) != len(masses):
        raise BackendError("Bullet built fewer joints than the model has links", kind="numerical")
    pb.setCollisionFilterGroupMask(body, -1, 0, 0, physicsClientId=cid)
    if walls >= 0:
        _dyn(cid, body, -1, collisionMargin=float(settings["collision_margin"]))
    for j in range(len(masses)):
        _dyn(cid, body, j, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0)
        _dyn(cid, body, j, activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING)
        pb.setJointMotorControl2(body, j, pb.VELOCITY_CONTROL, force=0.0, physicsClientId=cid)
        pb.setCollisionFilterGroupMask(body, j, 0, 0, physicsClientId=cid)
    _dyn(cid, body, 2, localInertiaDiagonal=[0.5 * izz, 0.5 * izz, izz])
    if walls >= 0:
        _dyn(cid, body, 2, lateralFriction=1.0)
        pb.setCollisionFilterGroupMask(body, 2, _WALLS, _FINGER, physicsClientId=cid)
    for link in feet:
        _dyn(cid, body, link, lateralFriction=float(plane_mu))
        _dyn(cid, body, link, localInertiaDiagonal=[1e-12] * 3)
        pb.setCollisionFilterGroupMask(body, link, _FEET, _FLOOR, physicsClientId=cid)
    if holds:
        pb.setJointMotorControlArray(
            body,
            holds,
            pb.POSITION_CONTROL,
            targetPositions=[0.0] * len(holds),
            forces=[float(settings["foot_max_force"])] * len(holds),
            positionGains=[float(settings["foot_gain"])] * len(holds),
            velocityGains=[1.0] * len(holds),
            physicsClientId=cid,
        )
    return body, feet, holds


def _finger(cid: int, finger: DiscFinger, fm: float, contact_mu: float, support: str) -> int:
    sphere = pb.createCollisionShape(pb.GEOM_SPHERE, radius=float(finger.radius), physicsClientId=cid)
    body = _multibody(
        cid,
        [fm, fm],
        [-1, sphere],
        [(0, 0, 0), (0, 0, 0)],
        [0, 1],
        [pb.JOINT_PRISMATIC, pb.JOINT_PRISMATIC],
        [[1, 0, 0], [0, 1, 0]],
        base_pos=(0.0, 0.0, BODY_Z),
    )
    for j in range(2):
        _dyn(cid, body, j, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0)
        _dyn(cid, body, j, activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING)
        _dyn(cid, body, j, lateralFriction=float(contact_mu))
        pb.setCollisionFilterGroupMask(body, j, 0, 0, physicsClientId=cid)
    pb.setCollisionFilterGroupMask(body, 1, _FINGER, _WALLS, physicsClientId=cid)
    return body
