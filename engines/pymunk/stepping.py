"""Stepping one pymunk push: the velocity-driven finger, the support friction callback, read-out rows."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from pushpose.engines.contact_rows import LOOKUP_MAX_VERTICES, EllipseLookup, PolygonLookup
from pushpose.geometry import EllipseShape, PolygonShape
from pushpose.trajectory import Event, Trajectory

from .checks import (
    UNSTABLE_SPEED_FACTOR,
    UNSTABLE_SPEED_FLOOR,
    check_penetration,
    check_state,
    check_tunnelling,
)
from .model import PushSpace
from .readout import (
    CONTACT_GAP_TOL,
    VERTEX_TOL_M,
    EllipsePoint,
    arbiter_geometry,
    arbiter_impulse,
    feature_name,
    smooth_contact,
)

__all__ = ["PushRun"]

#: Fraction of the true contact depth removed per step by the finger's solve velocity.
_DEPTH_GAIN = 0.5


class PushRun(PushSpace):
    """One push: the space of :class:`~.model.PushSpace`, stepped and read out."""

    # -- inside pymunk's step: positions are at t_k, contacts found, not yet solved -------
    def _velocity_callback(self, body, gravity, damping, dt) -> None:
        found: list = []
        body.each_arbiter(arbiter_geometry, self.circle, found)
        geometry, self.arbiter = found[0] if found else (None, None)
        fb = self.fbody
        fx, fy = fb.position
        tx, ty = self.path[self.k + 1]
        # the finger velocity the contact solve sees: the next step's mean velocity, plus
        # a depth correction along the normal that steers the true depth to 0
        vfx, vfy = (tx - fx) / dt, (ty - fy) / dt
        if geometry is not None:
            (nx, ny), _, depth = geometry
            corr = _DEPTH_GAIN * (depth - self.margin) / dt
            vfx += corr * nx
            vfy += corr * ny
        fb.velocity = (vfx, vfy)
        self.geometry = geometry
        if self.friction is None:
            return  # joints (or nothing) do the support friction; no other force acts
        vx, vy = body.velocity
        ang = body.angle
        c, s = math.cos(ang), math.sin(ang)
        vstar = np.array([c * vx + s * vy, -s * vx + c * vy, body.angular_velocity])
        constraint = None
        if self.coupled and geometry is not None:
            (nx, ny), (px, py), _ = geometry
            # the contact point relative to the centre of mass (the body's own velocity point)
            bx, by = body.local_to_world(body.center_of_gravity) if self.shifted else body.position
            rx, ry = px - bx, py - by
            a = np.array([c * nx + s * ny, -s * nx + c * ny, rx * ny - ry * nx])
            constraint = (a, nx * vfx + ny * vfy)
        V = self.friction.step(vstar, dt, constraint)
        body.velocity = (c * V[0] - s * V[1], s * V[0] + c * V[1])
        body.angular_velocity = float(V[2])

    def run(self) -> Trajectory:
        sc = self.scenario
        dt = self.dt
        body, fbody = self.body, self.fbody
        obj, finger = self.obj, self.finger
        is_poly = isinstance(obj, PolygonShape)
        # the read-out's s in Python floats (the same numbers as the shape's numpy methods)
        poly_look = PolygonLookup(obj) if is_poly and len(obj.vertices) <= LOOKUP_MAX_VERTICES else None
        ellipse_look = EllipseLookup(obj) if isinstance(obj, EllipseShape) else None
        ellipse_point = EllipsePoint(obj) if isinstance(obj, EllipseShape) else None
        verts = [(float(v[0]), float(v[1])) for v in obj.vertices] if is_poly else []
        max_pen = float(self.settings["max_penetration"])
        fangle = float(finger.angle)
        n_out, per_out = self.n_out, self.per_out

        # bounds of the failure checks
        tb = np.concatenate([self.motion.breaks, [self.t_steps[-1]]])
        vf_top = float(np.max(np.linalg.norm(self.motion.velocity(tb), axis=1)))
        v_cap = UNSTABLE_SPEED_FACTOR * vf_top + UNSTABLE_SPEED_FLOOR
        radius = obj.radius()

        t_out = np.arange(n_out + 1) * sc.output_dt
        fing = np.zeros((n_out + 1, 2))
        pose = np.zeros((n_out + 1, 3))
        u_out = np.full(n_out + 1, np.nan)
        s_out = np.full(n_out + 1, np.nan)
        mode_out = np.empty(n_out + 1, dtype=object)
        force_out = np.zeros(n_out + 1)

        x0, y0, th0 = self.pose0
        u0 = float(sc.start.u0)
        pose[0] = (x0, y0, math.degrees(th0))
        u_out[0] = u0
        s_out[0] = float(np.mod(sc.start.s0, obj.perimeter))
        mode_out[0] = obj.mode_at(sc.start.s0)
        n_seg = len(self.motion.acc)
        events = [
            Event(float(t), "segment", f"finger motion segment {i + 2} of {n_seg} starts")
            for i, t in enumerate(self.motion.breaks[1:-1])
        ]

        u_last = u0  # continuous u (deg) of the last contact
        mode_last: str | None = mode_out[0]
        feature_last = feature_name(obj, sc.start.s0)
        in_contact = True
        pen_max = 0.0
        track_max = 0.0
        moving = False
        lx = ly = 0.0
        mode = mode_last

        step_space = self.step_space
        path = self.path  # the prescribed finger path as Python floats, (n_steps + 2) x 2
        # the bodies' state through Chipmunk's own getters (pymunk.cp, the same numbers as
        # the Body properties, without their Vec2d per read)
        cp = self.pymunk.cp
        b_ptr, f_ptr = body._body, fbody._body
        get_pos, get_vel = cp.cpBodyGetPosition, cp.cpBodyGetVelocity
        get_angle, get_omega, set_vel = cp.cpBodyGetAngle, cp.cpBodyGetAngularVelocity, cp.cpBodySetVelocity
        isfinite, hypot = math.isfinite, math.hypot
        margin = self.margin
        fx, fy = fbody.position
        for k in range(1, self.n_steps + 1):
            self.k = k
            # the mean velocity over the step: the position update lands on P(t_k); (fx, fy)
            # is the finger's position, read after the last step
            px_, py_ = path[k]
            set_vel(f_ptr, ((px_ - fx) / dt, (py_ - fy) / dt))
            self.geometry = None
            step_space(dt)  # re-adds the finger's shape first beyond Chipmunk's cached indices
            t = k * dt

            # -- state checks -----------------------------------------------------
            p = get_pos(b_ptr)
            bx, by = p.x, p.y
            p = get_vel(b_ptr)
            vx, vy = p.x, p.y
            w = get_omega(b_ptr)
            ang = get_angle(b_ptr)
            # check_state decides whenever a bound may be broken or a value is not finite
            # (a NaN fails every comparison here); within them it would pass
            if not (hypot(vx, vy) <= v_cap and abs(w) * radius <= v_cap and isfinite(bx + by + ang)):
                check_state(t, bx, by, vx, vy, w, ang, v_cap, radius)
            p = get_pos(f_ptr)
            fx, fy = p.x, p.y
            d = hypot(fx - px_, fy - py_)
            if d > track_max:
                track_max = d
            at_rest = vx == 0.0 and vy == 0.0 and w == 0.0
            if at_rest and moving:
                events.append(Event(t, "at_rest", "the object stopped"))
            moving = not at_rest

            # -- contact ----------------------------------------------------------
            geometry = self.geometry
            touching = False
            force = 0.0
            if geometry is not None:
                (nx, ny), (cx, cy), depth = geometry
                depth -= margin  # true depth: > 0 penetrating, < 0 a gap
                # the impulse of the arbiter the callback found (the finger's one pair)
                ix, iy = arbiter_impulse(self.arbiter)
                jn = abs(ix * nx + iy * ny)
                touching = jn > 0.0 or depth >= -CONTACT_GAP_TOL
                if touching:
                    if depth > pen_max:
                        pen_max = depth
                        if depth > max_pen:
                            check_penetration(t, depth, max_pen)
                    force = jn / dt
            if k <= per_out:
                # row 0: the mean force over the first output interval (a step's impulse
                # there still carries the start from rest)
                force_out[0] += force / per_out
            if touching:
                u_raw = math.degrees(math.atan2(cy - fy, cx - fx) - fangle)
                u_last = u_last + math.remainder(u_raw - u_last, 360.0)
                mode, vertex = "smooth", -1
                if is_poly:  # the contact point in the body frame (an ellipse's is read per row)
                    c, s = math.cos(ang), math.sin(ang)
                    lx = c * (cx - bx) + s * (cy - by)
                    ly = -s * (cx - bx) + c * (cy - by)
                    mode = "edge"
                    for j, (qx, qy) in enumerate(verts):
                        if math.hypot(lx - qx, ly - qy) <= VERTEX_TOL_M:
                            mode, vertex = "vertex", j
                            break
                if not in_contact:
                    events.append(Event(t, "recontact", f"the finger touches the object again ({mode})"))
                    in_contact = True
                if mode != mode_last and mode != "smooth":
                    if vertex >= 0:
                        feature = f"vertex {vertex}"
                    else:
                        feature = f"edge {obj.edge_of(float(obj.s_of_point(np.array([lx, ly]))))}"
                    if mode_last is not None:
                        kind = "edge_to_vertex" if mode == "vertex" else "vertex_to_edge"
                        events.append(Event(t, kind, f"{feature_last} -> {feature}"))
                    feature_last = feature
                mode_last = mode
            else:
                if in_contact:
                    events.append(Event(t, "contact_lost", "the finger left the object"))
                    in_contact = False
                    mode_last = None
                fxy = self.fbody.position
                prev = self.P[k - 1]
                check_tunnelling(
                    self.poly, (float(prev[0]), float(prev[1])), (fxy[0], fxy[1]), self.finger.radius, t
                )

            if k % per_out == 0:
                i = k // per_out
                fing[i] = (fx, fy)
                pose[i] = (bx, by, math.degrees(ang))
                force_out[i] = force
                if touching:
                    if is_poly:
                        u_out[i] = u_last
                        s_out[i] = (
                            poly_look.s_of_point(lx, ly)
                            if poly_look is not None
                            else float(obj.s_of_point(np.array([lx, ly])))
                        )
                    else:
                        u_true, s_out[i] = smooth_contact(
                            self.obj, self.finger, fx, fy, bx, by, ang, ellipse_look, ellipse_point
                        )
                        u_out[i] = u_last + math.remainder(u_true - u_last, 360.0)
                    mode_out[i] = mode
                else:
                    mode_out[i] = "none"

        meta: dict[str, Any] = {
            "engine": "pymunk",
            "engine_version": str(self.pymunk.version),
            "chipmunk_version": str(self.pymunk.chipmunk_version),
            "penetration_max_m": pen_max,
            "tracking_error_max_m": track_max,
            "support_points": self.n_support,
            "support_pressure": self.pressure.kind,
            "dt_effective_s": dt,
            "steps": self.n_steps,
        }
        if self.friction is not None:
            meta["friction_solver"] = dict(self.friction.stats)
        return Trajectory(
            t=t_out,
            finger=fing,
            pose=pose,
            u=u_out,
            s=s_out,
            contact=mode_out,
            normal_force=force_out,
            backend="pymunk",
            scenario=sc.name,
            events=tuple(sorted(events, key=lambda e: e.t)),
            meta=meta,
        )
