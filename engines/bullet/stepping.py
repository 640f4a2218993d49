"""Stepping one Bullet push: settling, the velocity-driven finger, the step loop and its rows.

The finger is driven kinematically: before every step its joints are reset to the
prescribed position with the step's mean velocity ``(p(t + h) - p(t)) / h``, and a velocity
motor holds that velocity through the step, so the step ends on the prescribed path.
The feet's constant loads are joint forces on their z slides, set before every step
(Bullet clears them after each).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from pushpose.engines.common import speed_limit, substeps
from pushpose.geometry import DiscFinger, ObjectShape, PolygonShape, initial_pose
from pushpose.motion import FingerMotion
from pushpose.pressure import scenario_pressure
from pushpose.scenario import Scenario
from pushpose.trajectory import Event, Trajectory, output_grid

from ._pybullet import pb
from .checks import check_penetration, check_state
from .model import BulletModel, build_world
from .readout import contact_forces, finger_position, nearest_contact, object_state
from .settings import BODY_Z

__all__ = ["PushRun"]


class PushRun:
    """One push in its own Bullet client: build, settle, step, read out, disconnect."""

    def __init__(self, scenario: Scenario, obj: ObjectShape, finger: DiscFinger, settings: Mapping[str, Any]):
        self.scenario, self.obj, self.finger, self.settings = scenario, obj, finger, settings
        self.motion = FingerMotion.from_segments(scenario.motion)
        self.pressure = scenario_pressure(scenario, obj)
        self.mu_c = float(scenario.contact.mu)
        self.gap_max = float(settings["contact_gap"])
        self.vtol = float(settings["vertex_tolerance"])

    def run(self) -> Trajectory:
        sc = self.scenario
        bm = build_world(
            self.obj,
            self.settings,
            mass=float(sc.object.mass),
            plane_mu=float(sc.plane.mu),
            g=float(sc.plane.g),
            finger=self.finger,
            contact_mu=self.mu_c,
            pressure=None if self.pressure.kind == "uniform" else self.pressure,
        )
        try:
            return self._run(bm)
        finally:
            bm.close()

    # -- state --------------------------------------------------------------------------

    def _set_object(self, bm: BulletModel, pose: tuple[float, float, float]) -> None:
        """Put the object at ``pose`` at rest."""
        if bm.obj_link < 0:
            quat = pb.getQuaternionFromEuler([0.0, 0.0, pose[2]])
            pos, _ = pb.getBasePositionAndOrientation(bm.body, physicsClientId=bm.cid)
            pb.resetBasePositionAndOrientation(
                bm.body, [pose[0], pose[1], pos[2]], quat, physicsClientId=bm.cid
            )
            pb.resetBaseVelocity(bm.body, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], physicsClientId=bm.cid)
            return
        for part in bm.bodies:
            for j in range(3):
                pb.resetJointState(part.body, j, pose[j], 0.0, physicsClientId=bm.cid)

    def _drive(self, bm: BulletModel, p: np.ndarray, v: np.ndarray) -> None:
        """Finger at ``p`` (m) with velocity ``v`` (m/s) for the coming step; feet loads."""
        for j in range(2):
            pb.resetJointState(bm.finger, j, float(p[j]), float(v[j]), physicsClientId=bm.cid)
        pb.setJointMotorControlArray(
            bm.finger,
            [0, 1],
            pb.VELOCITY_CONTROL,
            targetVelocities=[float(v[0]), float(v[1])],
            forces=[1e12, 1e12],
            physicsClientId=bm.cid,
        )
        for part in bm.bodies:
            if part.feet and np.any(part.loads > 0):
                pb.setJointMotorControlArray(
                    part.body, part.feet, pb.TORQUE_CONTROL, forces=list(-part.loads), physicsClientId=bm.cid
                )

    def settle_steps(self, dt: float) -> int:
        """The ``stepSimulation`` calls of the settling before the push (step ``dt``, s)."""
        return math.ceil(float(self.settings["settle_time"]) / dt - 1e-9)

    def _settle(
        self, bm: BulletModel, pose: tuple[float, float, float], dt: float, limit: int | None = None
    ) -> int:
        """Settle the feet under their loads with the object held at ``pose`` and the finger
        still (at most ``limit`` steps: the raw timer's shorter replays); return the steps taken."""
        zero = np.zeros(2)
        n = self.settle_steps(dt) if limit is None else min(limit, self.settle_steps(dt))
        for _ in range(n):
            self._set_object(bm, pose)
            self._drive(bm, zero, zero)
            pb.stepSimulation(physicsClientId=bm.cid)
        self._set_object(bm, pose)
        for part in bm.bodies:
            for link in part.feet:  # keep the settled heights, at rest
                q = pb.getJointState(part.body, link, physicsClientId=bm.cid)[0]
                pb.resetJointState(part.body, link, q, 0.0, physicsClientId=bm.cid)
            for link in part.holds:
                pb.resetJointState(part.body, link, 0.0, 0.0, physicsClientId=bm.cid)
        return n

    def interval(self, t_a: float, t_b: float, dt: float) -> tuple[float, np.ndarray, np.ndarray]:
        """The steps from output time ``t_a`` to ``t_b`` (s) at most ``dt`` (s) long:
        (their length h s, their times (n + 1,) s, the finger's targets there (n + 1, 2) m);
        step k drives the finger from target k to k + 1."""
        h, n_sub = substeps(t_b - t_a, dt)
        ts = t_a + h * np.arange(n_sub + 1)
        return h, ts, self.motion.position(ts)

    # -- the run ------------------------------------------------------------------------

    def _run(self, bm: BulletModel) -> Trajectory:
        sc, st, obj, finger = self.scenario, self.settings, self.obj, self.finger
        u0 = float(finger.u_internal(sc.start.u0))
        pose0 = initial_pose(finger, obj, sc.start.s0, u0)
        dt_req = float(st["dt"])
        settle = self._settle(bm, pose0, dt_req)

        t_out = output_grid(sc.duration, sc.output_dt)
        n_out = len(t_out)
        fing = np.zeros((n_out, 2))
        pose = np.zeros((n_out, 3))
        u = np.full(n_out, np.nan)
        s = np.full(n_out, np.nan)
        contact = np.empty(n_out, dtype=object)
        normal = np.zeros(n_out)
        tangential = np.zeros(n_out)
        pose[0] = (pose0[0], pose0[1], math.degrees(pose0[2]))
        u[0], s[0] = sc.start.u0, sc.start.s0
        contact[0], label = self._feature(sc.start.s0, obj.point(sc.start.s0))
        mode_prev, self.u_prev = contact[0], float(sc.start.u0)
        events: list[Event] = []

        limit = speed_limit(self.motion, t_out, float(st["max_speed"]))
        max_pen = float(st["max_penetration"])
        pen_max = track_max = 0.0
        steps = settle  # every stepSimulation of the push, the settling's too
        h_set = dt_req
        h_min = dt_req
        for i in range(n_out - 1):
            h, ts, targets = self.interval(float(t_out[i]), float(t_out[i + 1]), dt_req)
            n_sub = len(ts) - 1
            if h != h_set:
                pb.setPhysicsEngineParameter(fixedTimeStep=h, physicsClientId=bm.cid)
                h_set = h
            h_min = min(h_min, h)
            for k in range(n_sub):
                self._drive(bm, targets[k], (targets[k + 1] - targets[k]) / h)
                pb.stepSimulation(physicsClientId=bm.cid)
                steps += 1
                cnt, f_n, f_t, dmin = contact_forces(bm)
                if cnt and -dmin > pen_max:
                    pen_max = -dmin
                    check_penetration(float(ts[k]), pen_max, max_pen)
                track_max = max(track_max, math.dist(finger_position(bm), targets[k + 1]))
                if i == 0:  # row 0: the mean over the first interval (the push from rest)
                    normal[0] += f_n / n_sub
                    tangential[0] += f_t / n_sub
            t_b = float(t_out[i + 1])
            q, vel = object_state(bm)
            check_state(t_b, q, vel, limit)
            fp = finger_position(bm)
            fing[i + 1] = fp
            pose[i + 1] = (q[0], q[1], math.degrees(q[2]))
            u_deg, s_val, gap, p_body = nearest_contact(obj, finger.radius, fp, q)
            touching = (cnt > 0 and f_n > 0.0) or gap <= self.gap_max
            if not touching:
                contact[i + 1] = "none"
                if mode_prev != "none":
                    events.append(Event(t_b, "contact_lost", f"{label} -> none"))
                mode_prev = "none"
                continue
            normal[i + 1], tangential[i + 1] = (f_n, f_t) if cnt else (0.0, 0.0)
            u_c = u_deg - math.degrees(float(finger.angle))  # finger frame, deg
            u_c = self.u_prev + math.remainder(u_c - self.u_prev, 360.0)
            self.u_prev = u_c
            u[i + 1], s[i + 1] = u_c, s_val
            mode, new_label = self._feature(s_val, p_body)
            contact[i + 1] = mode
            if mode_prev == "none":
                events.append(Event(t_b, "recontact", f"none -> {new_label}"))
            elif mode_prev != mode:
                events.append(Event(t_b, f"{mode_prev}_to_{mode}", f"{label} -> {new_label}"))
            mode_prev, label = mode, new_label

        extra = {"tangential_force": tangential} if self.mu_c > 0 else {}
        return Trajectory(
            t=t_out,
            finger=fing,
            pose=pose,
            u=u,
            s=s,
            contact=contact,
            normal_force=normal,
            backend="bullet",
            scenario=sc.name,
            events=tuple(events),
            extra=extra,
            meta={
                "engine": "bullet",
                "engine_version": str(pb.getAPIVersion()),
                "penetration_max_m": float(pen_max),
                "tracking_error_max_m": float(track_max),
                "support_points": int(bm.n_support) if bm.support != "box" else 0,
                "support": bm.support,
                "feet_bodies": len(bm.bodies),
                "support_pressure": self.pressure.kind,
                "steps": int(steps),
                "settle_steps": int(settle),
                "dt_min_s": float(h_min),
                "finger_height_m": BODY_Z,
            },
        )

    def _feature(self, s: float, p_body: np.ndarray) -> tuple[str, str]:
        """Contact mode at boundary point ``p_body`` (parameter ``s``) and its event label."""
        obj = self.obj
        if not isinstance(obj, PolygonShape):
            mode = obj.mode_at(s)
            return mode, mode
        dist = np.linalg.norm(obj.vertices - p_body, axis=1)
        k = int(np.argmin(dist))
        if dist[k] <= self.vtol:
            return "vertex", f"vertex {k}"
        return "edge", f"edge {obj.edge_of(s)}"
