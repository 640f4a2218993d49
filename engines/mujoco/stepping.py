"""Stepping one MuJoCo push: the velocity-driven finger, sub-steps between output rows, checks.

The per-step checks (penetration, missed contacts) use the contacts of the step just
taken, which belong to its start.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from itertools import pairwise
from typing import Any

import mujoco
import numpy as np

from pushpose.engines.common import speed_limit, substeps
from pushpose.errors import BackendError
from pushpose.geometry import Finger, ObjectShape, initial_pose
from pushpose.motion import FingerMotion
from pushpose.pressure import scenario_pressure
from pushpose.scenario import Scenario
from pushpose.trajectory import Trajectory, output_grid

from .checks import ContactWatch, check_health
from .model import MujocoModel, settle
from .readout import PushReadout
from .settings import SLIDE_RATIO

__all__ = ["PushRun", "interval_steps"]


def interval_steps(t_out: np.ndarray, dt: float) -> list[tuple[float, int]]:
    """The steps between consecutive output times ``t_out`` ((n_out,) s) at the requested
    step ``dt`` (s): one (h s, count) per interval (n_out - 1 of them), split by
    :func:`~pushpose.engines.common.substeps` as every engine splits its intervals."""
    return [substeps(float(b - a), dt) for a, b in pairwise(t_out)]


class PushRun(PushReadout):
    """One push on a compiled model: stepping, read-out and failure checks."""

    def __init__(
        self,
        pm: MujocoModel,
        scenario: Scenario,
        obj: ObjectShape,
        finger: Finger,
        settings: Mapping[str, Any],
    ):
        self.pm, self.scenario, self.obj, self.finger = pm, scenario, obj, finger
        self.settings = settings
        self.m = pm.model
        self.d = mujoco.MjData(self.m)
        self.motion = FingerMotion.from_segments(scenario.motion)
        self.f6 = np.zeros(6)
        self.fromto = np.zeros(6)
        self.gap_max = float(settings["contact_gap"])
        self.vtol = float(settings["vertex_tolerance"])
        self.mu_c = float(scenario.contact.mu)
        self.tcf_stick = float(settings["contact_friction_solref"])
        self.tcf_slide = float(settings["contact_slide_friction_solref"]) or self.tcf_stick
        self.switch_friction = self.mu_c > 0 and pm.finger_pair >= 0 and self.tcf_slide != self.tcf_stick

    # -- the run -------------------------------------------------------------------------

    def plan_steps(self, t_out: np.ndarray, dt_req: float) -> tuple[list[tuple[float, int, int]], list]:
        """The steps of the push: per output row ``i`` (of ``t_out``, (n_out,) s) the step
        size h (s), the number of sub-steps to the next row (both from
        :func:`interval_steps`, the plan the raw timer steps too) and the index of its first
        step in the targets; and the targets, the prescribed finger positions p(t + h) (m)
        one step ahead of every step, as a list of [x, y] (the last row's: the step a next
        row would take, of the step size before it). All targets come from one
        :meth:`FingerMotion.position` call on the step times the row-by-row loop used,
        ``t_a + h k + h``, so the same numbers."""
        plan = []
        times = []
        first = 0
        h = dt_req
        for t_a, (h, n_sub) in zip(t_out[:-1].tolist(), interval_steps(t_out, dt_req), strict=True):
            plan.append((h, n_sub, first))
            times.append(t_a + h * np.arange(n_sub) + h)
            first += n_sub
        plan.append((h, 1, first))  # the last row
        times.append(np.array([float(t_out[-1]) + h]))
        return plan, self.motion.position(np.concatenate(times)).tolist()

    def run(self) -> Trajectory:
        pm, m, d, sc, st = self.pm, self.m, self.d, self.scenario, self.settings
        oq, fq, fd = pm.obj_qpos, pm.finger_qpos, pm.finger_dof
        u0 = float(self.finger.u_internal(sc.start.u0))
        d.qpos[oq : oq + 3] = initial_pose(self.finger, self.obj, sc.start.s0, u0)
        d.qpos[fq : fq + 2] = 0.0
        if self.switch_friction:  # a push starts in the sticking zone's time constant
            m.pair_solreffriction[pm.finger_pair, 0] = self.tcf_stick
        settle_steps = settle(pm, d, float(st["settle_time"]))

        t_out = output_grid(sc.duration, sc.output_dt)
        n_out = len(t_out)
        self.start_rows(n_out, u0, self.mu_c > 0)
        dt_req = float(st["dt"])
        max_pen = float(st["max_penetration"])
        v_limit = speed_limit(self.motion, t_out, float(st["max_speed"]))
        watch = ContactWatch(int(st["lost_contact_steps"]), self.gap_max)
        fg, wg = pm.finger_geom, pm.wall_geom
        pen_max = 0.0
        track_max = 0.0
        steps = 0
        h_min = dt_req
        plan, targets_all = self.plan_steps(t_out, dt_req)
        step_contacts = self.step_contacts
        switch = self.switch_friction
        slide_ratio_mu = SLIDE_RATIO * self.mu_c
        solref_friction = m.pair_solreffriction
        pair = pm.finger_pair
        # views into data: the finger's coordinates and velocities (set in place each step)
        qpos_f, qvel_f = d.qpos[fq : fq + 2], d.qvel[fd : fd + 2]
        for i in range(n_out):
            t_a = float(t_out[i])
            h, n_sub, first = plan[i]
            if i == n_out - 1:  # the last row: the velocity a next step would get
                tx, ty = targets_all[first]
                qx, qy = qpos_f.tolist()
                qvel_f[0] = (tx - qx) / h
                qvel_f[1] = (ty - qy) / h
                self.record(i, t_a)
                break
            m.opt.timestep = h
            h_min = min(h_min, h)
            targets = targets_all[first : first + n_sub]
            fpos = []
            qx, qy = qpos_f.tolist()
            for k in range(n_sub):
                # (p(t + h) - q) / h in floats: numpy's float64 operations, the same bits
                tx, ty = targets[k]
                qvel_f[0] = (tx - qx) / h
                qvel_f[1] = (ty - qy) / h
                if k == 0:
                    # mj_step is checkPos, checkVel, forward, checkAcc, Euler: the row's
                    # read-out needs the forward pass of this state, so the step reuses it
                    mujoco.mj_checkPos(m, d)
                    mujoco.mj_checkVel(m, d)
                    self.record(i, t_a)  # runs mj_forward
                    mujoco.mj_checkAcc(m, d)
                    mujoco.mj_Euler(m, d)
                else:
                    mujoco.mj_step(m, d)
                steps += 1
                q = qpos_f.tolist()
                fpos.append(q)
                qx, qy = q
                # the contacts in data now describe the start of this step (time t_k)
                cnt, f_n, f_t, dmin = step_contacts(switch)
                if switch and f_n > 0.0:  # the friction time constant for the next step
                    # by this one's zone: on the cone sliding, inside it sticking
                    sliding = abs(f_t) >= slide_ratio_mu * f_n
                    solref_friction[pair, 0] = self.tcf_slide if sliding else self.tcf_stick
                if cnt:
                    pen = -dmin
                    if pen > pen_max:
                        pen_max = pen
                        if pen > max_pen:
                            t_k = float(t_a + h * k)
                            raise BackendError(
                                f"the finger penetrates the object by {pen:.3g} m "
                                f"(max_penetration {max_pen:.3g} m) at t = {t_k:.6g} s",
                                kind="penetration",
                                t=t_k,
                            )
                    watch.seen()
                else:  # geom poses in data are still those of the step's start
                    gap = mujoco.mj_geomDistance(m, d, fg, wg, 1e-3, None)
                    watch.update(float(t_a + h * k), False, gap)
            err = np.array(fpos) - np.array(targets)
            far = int(np.argmax((err * err).sum(axis=1)))
            track_max = max(track_max, math.hypot(*err[far]))
            check_health(pm, d, float(t_out[i + 1]), v_limit)

        return self.trajectory(
            t_out,
            "mujoco",
            sc.name,
            {
                "engine": "mujoco",
                "engine_version": str(mujoco.__version__),
                "penetration_max_m": float(pen_max),
                "tracking_error_max_m": float(track_max),
                "support_points": int(pm.n_support),
                "support": pm.support,
                "support_pressure": scenario_pressure(sc, self.obj).kind,
                # every mj_step of the push, the settling's included (as Drake and Bullet
                # count theirs): what the push's CPU time pays for, the overhead's steps
                "steps": int(steps + settle_steps),
                "settle_steps": int(settle_steps),
                "dt_min_s": float(h_min),
            },
        )
