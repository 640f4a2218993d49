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
from pushpose.errors import BackendError

from .settings import SLIDE_RATIO

__all__ = ["PushReadout"]

Array = NDArray[np.float64]


class PushReadout(ContactRows):
    """The read-out half of a push run (mixed into :class:`~.stepping.PushRun`).

    Expects ``pm``, ``m``, ``d``, ``scenario``, ``obj``, ``finger``, ``rows``, ``f6``,
    ``fromto``, ``gap_max``, ``vtol``, ``mu_c`` and the event state on ``self``.
    """

    # -- contacts ------------------------------------------------------------------------

    def finger_first(self) -> int:
        """Index of the first finger-wall contact in ``data`` (``ncon`` when there is none).

        The finger-wall pair is the model's last contact pair and MuJoCo lists contacts pair
        by pair, so the finger's contacts end the list (no foot pair has the finger): a scan
        back from the end finds them without a pass over the N support contacts.
        :meth:`record` checks this premise against the whole list on every output row.
        """
        d = self.d
        return self._finger_first(d.contact.geom, d.ncon)

    def _finger_first(self, geom: NDArray[np.int32], j: int) -> int:
        """:meth:`finger_first` on the contact list's geom pairs ``geom`` (ncon, 2), ``j`` = ncon."""
        if j == 0:
            return 0
        fing = self.pm.finger_geom
        tail = geom[j - 8 if j > 8 else 0 : j].tolist()
        while tail and fing in tail[-1]:
            tail.pop()
            j -= 1
        if j and not tail:  # eight or more finger contacts: scan on
            while j and fing in geom[j - 1].tolist():
                j -= 1
        return j

    def finger_forces(self, j: int) -> tuple[float, float]:
        """Normal and tangential force (N) on the object from the finger contacts ``j:ncon``
        in ``data``, summed: normal along the finger's outward normal n, tangential along
        z x n (the analytic model's finger tangent, so the sign conventions agree)."""
        d, m, f6 = self.d, self.m, self.f6
        ncon = d.ncon
        if j == ncon:
            return 0.0, 0.0
        contact = d.contact  # one view of the list for all its fields
        geoms = contact.geom[j:ncon].tolist()
        frames = contact.frame[j:ncon].tolist()  # rows of 9: normal (geom1 -> geom2), tangents
        wall = self.pm.wall_geom
        normal = tangential = 0.0
        for k, g in enumerate(geoms):
            mujoco.mj_contactForce(m, d, j + k, f6)
            a, b, c = f6[:3].tolist()  # floats: numpy's float64 arithmetic, faster
            n0, n1, n2, t0, t1, t2, u0, u1, u2 = frames[k]
            # the force in the contact frame acts on geom2; n points from the finger to the
            # walls: the force on the walls in world axes, frame^T f (x, y only), and n
            sign = 1.0 if g[1] == wall else -1.0
            fx = sign * (n0 * a + t0 * b + u0 * c)
            fy = sign * (n1 * a + t1 * b + u1 * c)
            fz = sign * (n2 * a + t2 * b + u2 * c)
            nx, ny, nz = sign * n0, sign * n1, sign * n2
            normal += fx * nx + fy * ny + fz * nz
            tangential += fy * nx - fx * ny  # f . (z x n)
        return normal, tangential

    def step_contacts(self, forces: bool) -> tuple[int, float, float, float]:
        """The per-step check's view of the finger-wall contacts in ``data``: (count, normal
        force N, tangential force N, min dist m); the forces are 0 unless ``forces``."""
        d = self.d
        ncon = d.ncon
        if ncon == 0:
            return 0, 0.0, 0.0, 0.0
        contact = d.contact
        j = self._finger_first(contact.geom, ncon)
        if j == ncon:
            return 0, 0.0, 0.0, 0.0
        normal, tangential = self.finger_forces(j) if forces else (0.0, 0.0)
        return ncon - j, normal, tangential, min(contact.dist[j:ncon].tolist())

    def finger_contacts(self) -> tuple[int, Array, float, float]:
        """Finger-wall contacts in ``data``: (count, mean point (3,), normal force N,
        tangential force N), the forces as :meth:`finger_forces`. Raises
        :class:`BackendError` if a finger contact precedes a support contact (the premise of
        :meth:`finger_first`)."""
        d = self.d
        ncon = d.ncon
        contact = d.contact
        geom = contact.geom
        j = self._finger_first(geom, ncon)
        if j and (geom[:j] == self.pm.finger_geom).any():
            raise BackendError(
                f"MuJoCo listed a finger contact before a support contact at t = {d.time:.6g} s",
                kind="numerical",
                t=float(d.time),
            )
        if j == ncon:
            return 0, np.zeros(3), 0.0, 0.0
        normal, tangential = self.finger_forces(j)
        pos = contact.pos[j:ncon]
        return ncon - j, pos[0].copy() if ncon - j == 1 else pos.mean(axis=0), normal, tangential

    def record(self, i: int, t: float) -> None:
        """Fill output row ``i`` (time ``t``) from the current state, after an ``mj_forward``.

        Called with the finger velocity already set for the coming step, so the normal force
        is the one the engine applies over that step.
        """
        pm, m, d, sc, r = self.pm, self.m, self.d, self.scenario, self.rows
        mujoco.mj_forward(m, d)
        oq, fq = pm.obj_qpos, pm.finger_qpos
        qpos = d.qpos
        fpos = qpos[fq : fq + 2].copy()
        x, y, th = qpos[oq : oq + 3].tolist()
        r["finger"][i] = fpos
        r["pose"][i] = (x, y, math.degrees(th))
        cnt, pos, force, tangential = self.finger_contacts()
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
