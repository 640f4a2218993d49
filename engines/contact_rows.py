"""What every engine's read-out does with a finger contact: its mode and the mode events.

:class:`ContactRows` is mixed into an engine's per-push read-out. Given the finger-wall
contact point of an output row, it fills the row's ``u`` (deg), ``s`` (m) and ``contact``
columns and records mode changes as :class:`~pushpose.trajectory.Event`\\ s, so every engine
labels contacts and events alike. The host class provides ``obj`` (the object shape),
``finger``, ``vtol`` (vertex tolerance, m), ``events`` (a list) and the running state
``u_prev`` (rad), ``mode_prev`` and ``label_prev``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pushpose.geometry import PolygonShape
from pushpose.trajectory import Event

__all__ = ["ContactRows"]

Array = NDArray[np.float64]


class ContactRows:
    """Mixin: contact mode, ``u``, ``s`` and mode events of one output row."""

    obj: Any
    finger: Any
    vtol: float
    events: list[Event]
    u_prev: float
    mode_prev: str
    label_prev: str

    def feature(self, s: float, p_body: Array) -> tuple[str, str]:
        """Contact mode at boundary point ``p_body`` (parameter ``s``) and a label for events.

        A polygon contact within ``vertex_tolerance`` of a vertex is ``"vertex"``, else
        ``"edge"``; labels name the vertex or edge index (``"vertex 1"``, ``"edge 0"``).
        """
        if not isinstance(self.obj, PolygonShape):
            mode = self.obj.mode_at(s)
            return mode, mode
        dist = np.linalg.norm(self.obj.vertices - p_body, axis=1)
        k = int(np.argmin(dist))
        if dist[k] <= self.vtol:
            return "vertex", f"vertex {k}"
        return "edge", f"edge {self.obj.edge_of(s)}"

    def label_row(
        self,
        r: dict[str, Array],
        i: int,
        t: float,
        scenario: Any,
        count: int,
        pos: Array,
        finger_pos: Array,
        pose: tuple[float, float, float],
    ) -> None:
        """Fill row ``i`` (time ``t``, s) of ``r``: row 0 is the scenario's start; otherwise the
        contact point ``pos`` (world, m; ``count`` contacts, 0 for none) against the finger at
        ``finger_pos`` (m) and the object at ``pose`` = (x m, y m, theta rad)."""
        if i == 0:  # the initial state, as the scenario defines it
            s0 = scenario.start.s0
            r["u"][i], r["s"][i] = scenario.start.u0, s0
            r["contact"][i], self.label_prev = self.feature(s0, self.obj.point(s0))
            self.mode_prev = r["contact"][i]
            return
        if count == 0:
            r["contact"][i] = "none"
            if self.mode_prev != "none":
                self.events.append(Event(t, "contact_lost", f"{self.label_prev} -> none"))
            self.mode_prev = "none"
            return
        x, y, th = pose
        u = float(self.finger.u_of_point(pos[:2] - finger_pos))
        u = self.u_prev + math.remainder(u - self.u_prev, 2 * math.pi)
        self.u_prev = u
        c, s_ = math.cos(th), math.sin(th)
        dx, dy = pos[0] - x, pos[1] - y
        p_body = np.array([c * dx + s_ * dy, -s_ * dx + c * dy])
        s_val = float(self.obj.s_of_point(p_body))
        mode, label = self.feature(s_val, p_body)
        r["u"][i] = math.degrees(u)
        r["s"][i] = s_val
        r["contact"][i] = mode
        if self.mode_prev == "none":
            self.events.append(Event(t, "recontact", f"none -> {label}"))
        elif self.mode_prev != mode:
            self.events.append(Event(t, f"{self.mode_prev}_to_{mode}", f"{self.label_prev} -> {label}"))
        self.mode_prev, self.label_prev = mode, label
