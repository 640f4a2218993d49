"""Reading one MuJoCo push out into output rows: the finger contact, u, s, mode and forces.

Read-out timing: after ``mj_step`` the positions are those at the end of the step while the
contacts and forces in ``data`` were computed at its start. Each output row is therefore
read after an ``mj_forward`` at the row's own state (the finger velocity already set for
the coming step; ``mj_forward`` does not write the warm start, so this changes nothing).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import NDArray

from pushpose.engines.contact_rows import ContactRows

from .settings import SLIDE_RATIO

__all__ = ["PushReadout"]

Array = NDArray[np.float64]
_NO_POINT = np.zeros(3)
_NO_POINT.flags.writeable = False


class PushReadout(ContactRows):
    """The read-out half of a push run (mixed into :class:`~.stepping.PushRun`).

    Expects ``pm``, ``m``, ``d``, ``scenario``, ``obj``, ``finger``, ``rows``, ``f6``,
    ``fromto``, ``gap_max``, ``vtol``, ``mu_c`` and the event state on ``self``.
    """

    # -- contacts ------------------------------------------------------------------------

    def finger_contacts(
        self, forces: bool = True, position: bool = True
    ) -> tuple[int, Array, float, float, float]:
        """Finger-wall contacts in ``data``: (count, mean point (3,), normal force N,
        tangential force N, min dist). Without ``position`` the point is zeros (the
        per-step checks do not need it).

        The forces are those on the object summed over the contact's points (0 unless
        ``forces``): normal along the finger's outward normal n, tangential along z x n
        (the analytic model's finger tangent, so the sign conventions agree).
        """
        d = self.d
        ncon = d.ncon
        if ncon == 0:
            return 0, np.zeros(3), 0.0, 0.0, 0.0
        geoms = d.contact.geom[:ncon]
        wall, fing = self.pm.wall_geom, self.pm.finger_geom
        sel = np.flatnonzero(
            ((geoms[:, 0] == wall) & (geoms[:, 1] == fing)) | ((geoms[:, 0] == fing) & (geoms[:, 1] == wall))
        )
        if len(sel) == 0:
            return 0, np.zeros(3), 0.0, 0.0, 0.0
        normal = tangential = 0.0
        for k in sel if forces else ():
            mujoco.mj_contactForce(self.m, d, int(k), self.f6)
            frame = d.contact.frame[k].reshape(3, 3)  # rows: normal (geom1 -> geom2), tangents
            # the force in the frame acts on geom2; n points from the finger to the walls
            sign = 1.0 if int(geoms[k, 1]) == wall else -1.0
            f_wall = sign * (frame.T @ self.f6[:3])
            n = sign * frame[0]
            normal += float(f_wall @ n)
            tangential += float(f_wall[1] * n[0] - f_wall[0] * n[1])  # f . (z x n)
        pos = d.contact.pos[sel].mean(axis=0) if position else _NO_POINT
        return len(sel), pos, normal, tangential, float(d.contact.dist[sel].min())

    def record(self, i: int, t: float) -> None:
        """Fill output row ``i`` (time ``t``) from the current state, after an ``mj_forward``.

        Called with the finger velocity already set for the coming step, so the normal force
        is the one the engine applies over that step.
        """
        pm, m, d, sc, r = self.pm, self.m, self.d, self.scenario, self.rows
        mujoco.mj_forward(m, d)
        oq, fq = pm.obj_qpos, pm.finger_qpos
        fpos = d.qpos[fq : fq + 2].copy()
        x, y, th = (float(v) for v in d.qpos[oq : oq + 3])
        r["finger"][i] = fpos
        r["pose"][i] = (x, y, math.degrees(th))
        cnt, pos, force, tangential, _ = self.finger_contacts()
        if cnt == 0:
            gap = mujoco.mj_geomDistance(
                m, d, pm.finger_geom, pm.wall_geom, 2 * self.gap_max + 1e-9, self.fromto
            )
            if gap <= self.gap_max:
                cnt, pos, force, tangential = 1, 0.5 * (self.fromto[:3] + self.fromto[3:]), 0.0, 0.0
        r["normal_force"][i] = force if cnt else 0.0
        if self.mu_c > 0:
            self.record_friction(i, cnt, force, tangential)
        self.label_row(r, i, t, sc, cnt, pos, fpos, (x, y, th))

    def record_friction(self, i: int, cnt: int, normal: float, tangential: float) -> None:
        """The finger-contact friction columns of row ``i`` (``contact.mu > 0`` only).

        ``tangential_force`` (N, on the object along the finger tangent z x n, as the
        analytic model's) and ``finger_contact``: ``"slide"`` when the force is on the
        friction cone (MuJoCo's sliding zone puts it there to 1e-4), ``"stick"`` inside it,
        ``""`` without contact. A row whose contact has parted for the step (a gap within
        ``contact_gap``, no force) keeps the previous row's mode.
        """
        r = self.rows
        r["tangential_force"][i] = tangential if cnt else 0.0
        if not cnt:
            mode = ""
        elif normal > 0.0:
            mode = "slide" if abs(tangential) >= SLIDE_RATIO * self.mu_c * normal else "stick"
        else:
            mode = self.friction_prev
        r["finger_contact"][i] = mode
        self.friction_prev = mode
