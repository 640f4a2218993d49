"""Building the pymunk space of one push: the object, the kinematic finger, the support recipe.

The naive joint recipes (``pivots``, ``pivot_gear``) are built here too; :func:`torque_bound`
is the friction torque bound of the ``pivot_gear`` recipe's GearJoint.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pushpose.engines.common import substeps
from pushpose.engines.support import engine_outline, pressure_support
from pushpose.errors import BackendError
from pushpose.geometry import (
    DiscFinger,
    EllipseShape,
    ObjectShape,
    PolygonShape,
    initial_pose,
    make_finger,
    make_object,
)
from pushpose.motion import FingerMotion
from pushpose.pressure import scenario_pressure
from pushpose.scenario import Scenario

from .friction import ImplicitSupportFriction

__all__ = ["CACHED_VERTEX_LIMIT", "PushSpace", "torque_bound"]

Array = NDArray[np.float64]

#: Chipmunk's GJK warm-starts each shape pair from the previous step's closest features,
#: cached as vertex indices of 8 bits each (``cpCollision.c``, ``GJK``: ``(*id>>24)&0xFF``
#: ...). A polygon with more vertices than this is warm-started from a wrong vertex (its
#: index modulo 256) and GJK can end on a degenerate answer (normal (0, 0), distance 0), a
#: contact that pushes nothing; measured: reports/engines/pymunk-ellipse/README.md. Above it
#: the finger's shape is removed and re-added before every step, so its pair starts cold.
CACHED_VERTEX_LIMIT = 256


def torque_bound(shape: ObjectShape) -> float:
    """(1/A) * integral over the footprint of |p| dA, m: the friction torque about the
    centroid of uniform pressure per unit mu m g (closed form for polygons)."""
    if isinstance(shape, PolygonShape):
        v = shape.vertices
        w = np.roll(v, -1, axis=0)
        total = 0.0
        for p, q in zip(v, w, strict=True):
            e = q - p
            # fan triangle (0, p, q): h/6 [tau sqrt(h^2+tau^2) + h^2 asinh(tau/h)] between ends
            length = float(np.hypot(*e))
            t = e / length
            h = abs(float(p[0] * q[1] - p[1] * q[0])) / length
            ta, tb = float(p @ t), float(q @ t)

            def prim(tau: float, h: float = h) -> float:
                return tau * math.hypot(h, tau) + h * h * math.asinh(tau / h)

            total += h / 6.0 * (prim(tb) - prim(ta))
        return total / shape.area
    if isinstance(shape, EllipseShape):
        # (1/3) closed integral |p| (p x dp) = (ab/3) int |p(t)| dt, periodic trapezoid
        t = np.linspace(0.0, 2 * math.pi, 4096, endpoint=False)
        r = np.hypot(shape.a * np.cos(t), shape.b * np.sin(t))
        return float(shape.a * shape.b / 3.0 * r.mean() * 2 * math.pi / shape.area)
    raise TypeError(f"unsupported shape {type(shape).__name__}")


class PushSpace:
    """The pymunk space of one push (built in the constructor) and its fixed data."""

    def __init__(self, scenario: Scenario, settings: Mapping[str, Any]) -> None:
        import pymunk

        self.pymunk = pymunk
        self.scenario = sc = scenario
        self.settings = dict(settings)
        self.obj = make_object(sc.object, file=sc.source)
        finger = make_finger(sc.finger)
        if not isinstance(finger, DiscFinger):
            raise BackendError("the pymunk backend models disc fingers only")
        self.finger = finger
        self.motion = FingerMotion.from_segments(sc.motion)

        # time grid: a whole number of steps per output interval
        self.n_out = max(1, int(np.round(sc.duration / sc.output_dt)))
        self.dt, self.per_out = substeps(sc.output_dt, float(settings["dt"]))
        self.n_steps = self.n_out * self.per_out
        self.t_steps = np.arange(self.n_steps + 2) * self.dt
        self.P = self.motion.position(self.t_steps)  # prescribed finger path at step times
        self.path = self.P.tolist()  # the same as Python floats, (n_steps + 2) x 2

        m = float(sc.object.mass)
        self.mass = m
        self.pressure = scenario_pressure(sc, self.obj)
        # centre of mass (body frame) and the moment about it, of the true shape
        self.com = np.array(self.pressure.com, dtype=float)
        self.shifted = self.pressure.shifted
        self.moment = m * self.pressure.gyration_sq
        self.mu = float(sc.plane.mu)
        self.g = float(sc.plane.g)
        self.margin = float(settings["contact_margin"])

        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.damping = 1.0
        space.iterations = int(settings["iterations"])
        space.collision_slop = float(settings["collision_slop"])
        space.collision_bias = float(settings["collision_bias"])
        space.sleep_time_threshold = float("inf")
        self.space = space

        x0, y0, th0 = initial_pose(finger, self.obj, sc.start.s0, float(finger.u_internal(sc.start.u0)))
        body = pymunk.Body(m, self.moment)
        if self.shifted:
            body.center_of_gravity = (float(self.com[0]), float(self.com[1]))
        # angle first: pymunk turns the body about its centre of gravity, keeping that fixed
        body.angle = th0
        body.position = (x0, y0)
        outline = engine_outline(self.obj, int(settings["ellipse_sides"]))
        poly = pymunk.Poly(body, [(float(p[0]), float(p[1])) for p in outline], radius=0.0)
        # the engine outline of an ellipse lies inside it: close the initial gap (< 2e-6 m)
        # so the finger touches the outline at t = 0, as it touches the true shape
        poly.update(pymunk.Transform.translation(x0, y0).rotated(th0))
        q = poly.point_query((0.0, 0.0))
        gap = q.distance - float(finger.radius)
        if gap > 0.0:
            nx, ny = q.point.x / q.distance, q.point.y / q.distance
            x0, y0 = x0 - gap * nx, y0 - gap * ny
            body.position = (x0, y0)
        self.pose0 = (x0, y0, th0)
        poly.friction = 1.0  # arbiter friction = product: contact.mu
        poly.elasticity = 0.0
        fbody = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        fbody.position = (0.0, 0.0)
        circle = pymunk.Circle(fbody, float(finger.radius) + self.margin)
        circle.friction = float(sc.contact.mu)
        circle.elasticity = 0.0
        space.add(body, poly, fbody, circle)
        self.body, self.poly, self.fbody, self.circle = body, poly, fbody, circle
        #: whether the finger's pair with the object is rebuilt before every step (a cold
        #: GJK start; see CACHED_VERTEX_LIMIT)
        self.fresh_pair = len(outline) > CACHED_VERTEX_LIMIT

        pts, wts = pressure_support(self.obj, self.pressure, int(settings["support_points"]))
        self.n_support = len(pts)
        self.recipe = settings["support"]
        self.coupled = settings["coupling"] == "contact"
        self.friction: ImplicitSupportFriction | None = None
        if self.recipe == "implicit":
            # the solver's points are about the centre of mass
            self.friction = ImplicitSupportFriction(
                pts - self.com if self.shifted else pts, wts, mass=m, moment=self.moment, mu=self.mu, g=self.g
            )
        elif self.mu > 0.0:
            self._add_joints(pts, wts)

        self.k = 0  # the step being taken
        self.geometry: tuple | None = None  # this step's contact, read in the callback
        self.arbiter = None  # the finger's arbiter the callback found (its impulse read after the step)
        body.velocity_func = self._velocity_callback

    def step_space(self, dt: float) -> None:
        """One engine step of ``dt`` seconds, the finger's shape re-added first when the pair
        needs a cold GJK start (:attr:`fresh_pair`): what a push and the raw step timer both
        take as the engine's step."""
        if self.fresh_pair:
            self.space.remove(self.circle)
            self.space.add(self.circle)
        self.space.step(dt)

    def _add_joints(self, pts: Array, wts: Array) -> None:
        pymunk = self.pymunk
        static = self.space.static_body
        mg = self.mu * self.mass * self.g
        if self.recipe == "pivots":
            for p, w in zip(pts, wts, strict=True):
                local = (float(p[0]), float(p[1]))
                joint = pymunk.PivotJoint(static, self.body, self.body.local_to_world(local), local)
                joint.max_bias = 0.0
                joint.max_force = float(w * mg)
                self.space.add(joint)
        else:
            cog = (float(self.com[0]), float(self.com[1]))
            pivot = pymunk.PivotJoint(static, self.body, tuple(self.body.local_to_world(cog)), cog)
            pivot.max_bias = 0.0
            pivot.max_force = mg
            gear = pymunk.GearJoint(static, self.body, self.body.angle, 1.0)
            gear.max_bias = 0.0
            gear.max_force = mg * torque_bound(self.obj)
            self.space.add(pivot, gear)
