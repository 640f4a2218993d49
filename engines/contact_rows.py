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
from bisect import bisect_right
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pushpose.geometry import EllipseShape, PolygonShape
from pushpose.trajectory import Event, Trajectory

__all__ = ["ContactRows", "EllipseLookup", "PolygonLookup"]

Array = NDArray[np.float64]

#: Polygons with at most this many vertices are looked up in plain Python floats
#: (:class:`PolygonLookup`); larger ones through the shape's own numpy methods.
LOOKUP_MAX_VERTICES = 64


class PolygonLookup:
    """One point at a time, in Python floats, what :class:`~pushpose.geometry.PolygonShape`
    computes with numpy for arrays: the boundary parameter of a point (``s_of_point``), the
    edge holding ``s`` (``edge_of``) and the nearest vertex. The same operations in the
    same order, so the same numbers; for a few vertices this is many times faster than
    numpy's per-call cost (an engine labels every output row)."""

    def __init__(self, shape: PolygonShape):
        self.vertices = [(float(x), float(y)) for x, y in shape.vertices]
        self.tangents = [(float(x), float(y)) for x, y in shape.tangents]
        self.S = [float(v) for v in shape.S]
        self.lengths = [float(v) for v in np.diff(shape.S)]
        self.perimeter = float(shape.perimeter)

    def s_of_point(self, px: float, py: float) -> float:
        """s (m) of the boundary point nearest (px, py) (body frame, m), in [0, perimeter)."""
        best = math.inf
        s_best = 0.0
        for (vx, vy), (tx, ty), length, s0 in zip(
            self.vertices, self.tangents, self.lengths, self.S, strict=False
        ):
            tau = min(max((px - vx) * tx + (py - vy) * ty, 0.0), length)
            dx, dy = px - (vx + tau * tx), py - (vy + tau * ty)
            dist = math.sqrt(dx * dx + dy * dy)
            if dist < best:
                best, s_best = dist, s0 + tau
        return s_best % self.perimeter

    def edge_of(self, s: float) -> int:
        """Index k of the edge holding s (S[k] <= s < S[k+1])."""
        return min(max(bisect_right(self.S, s) - 1, 0), len(self.vertices) - 1)

    def nearest_vertex(self, px: float, py: float) -> tuple[int, float]:
        """(index, distance m) of the vertex nearest (px, py), the first of equals."""
        best, k_best = math.inf, 0
        for k, (vx, vy) in enumerate(self.vertices):
            dx, dy = vx - px, vy - py
            dist = math.sqrt(dx * dx + dy * dy)
            if dist < best:
                best, k_best = dist, k
        return k_best, best


class EllipseLookup:
    """``s_of_point`` of an :class:`~pushpose.geometry.EllipseShape` for one point: its 30
    Newton steps in Python floats (``math``'s cos and sin give numpy's float64 bits on the
    machines measured, ``reports/engines/overhead-probes``), the start angle and the arc
    length through the shape's own numpy and scipy calls. The same operations in the same
    order, so the same numbers, without numpy's per-call cost on 0-d arrays (an engine
    labels every output row)."""

    def __init__(self, shape: EllipseShape):
        self.shape = shape
        self.a, self.b = float(shape.a), float(shape.b)
        self.perimeter = shape.perimeter

    def s_of_point(self, px: float, py: float) -> float:
        """s (m) of the boundary point nearest (px, py) (body frame, m), in [0, perimeter)."""
        a, b = self.a, self.b
        t = float(np.arctan2(py / b, px / a))
        for _ in range(30):
            c, s_ = math.cos(t), math.sin(t)
            d0, d1 = -a * s_, b * c
            r0, r1 = a * c - px, b * s_ - py
            f = r0 * d0 + r1 * d1
            fp = (d0 * d0 + d1 * d1) + (r0 * (-a * c) + r1 * (-b * s_))
            t = t - f / fp
        return float(np.mod(self.shape.arc_length(np.mod(t, 2 * math.pi)), self.perimeter))


class ContactRows:
    """Mixin: contact mode, ``u``, ``s`` and mode events of one output row."""

    obj: Any
    finger: Any
    vtol: float
    events: list[Event]
    u_prev: float
    mode_prev: str
    label_prev: str

    def start_rows(self, n_out: int, u0: float, finger_friction: bool) -> None:
        """Allocate ``self.rows`` for ``n_out`` output rows (finger (n_out, 2) m, pose
        (n_out, 3) m and rad, u, s, contact, normal_force (n_out,); with ``finger_friction``
        also tangential_force and finger_contact) and reset the labelling state to the
        start (``u0``: the finger's start u in its internal units)."""
        self.rows: dict[str, Any] = {
            "finger": np.zeros((n_out, 2)),
            "pose": np.zeros((n_out, 3)),
            "u": np.full(n_out, np.nan),
            "s": np.full(n_out, np.nan),
            "contact": np.empty(n_out, dtype=object),
            "normal_force": np.zeros(n_out),
        }
        if finger_friction:
            self.rows["tangential_force"] = np.zeros(n_out)
            self.rows["finger_contact"] = np.full(n_out, "", dtype=object)
        self.friction_prev = ""
        self.events = []
        self.u_prev = u0
        self.mode_prev = self.label_prev = "start"

    def trajectory(self, t: Array, backend: str, scenario: str, meta: Mapping[str, Any]) -> Trajectory:
        """The push as a :class:`~pushpose.trajectory.Trajectory`: the output times ``t``
        (n_out,) s, ``self.rows`` (the finger-friction columns, when recorded, as ``extra``),
        ``self.events``, and the backend's name, the scenario's name and its ``meta``."""
        r = self.rows
        return Trajectory(
            t=t,
            finger=r["finger"],
            pose=r["pose"],
            u=r["u"],
            s=r["s"],
            contact=r["contact"],
            normal_force=r["normal_force"],
            backend=backend,
            scenario=scenario,
            events=tuple(self.events),
            extra={k: r[k] for k in ("tangential_force", "finger_contact") if k in r},
            meta=meta,
        )

    def _lookup(self) -> PolygonLookup | EllipseLookup | None:
        """The plain-float lookup of a small polygon or an ellipse object (built once per
        host), else None."""
        obj = self.obj
        cached = self.__dict__.get("_polygon_lookup")
        if cached is not None and cached[0] is obj:
            return cached[1]
        look: PolygonLookup | EllipseLookup | None = None
        if isinstance(obj, PolygonShape) and len(obj.vertices) <= LOOKUP_MAX_VERTICES:
            look = PolygonLookup(obj)
        elif isinstance(obj, EllipseShape):
            look = EllipseLookup(obj)
        self.__dict__["_polygon_lookup"] = (obj, look)
        return look

    def feature(self, s: float, p_body: Array) -> tuple[str, str]:
        """Contact mode at boundary point ``p_body`` (parameter ``s``) and a label for events.

        A polygon contact within ``vertex_tolerance`` of a vertex is ``"vertex"``, else
        ``"edge"``; labels name the vertex or edge index (``"vertex 1"``, ``"edge 0"``).
        """
        if not isinstance(self.obj, PolygonShape):
            mode = self.obj.mode_at(s)
            return mode, mode
        look = self._lookup()
        if look is not None:
            k, dist_k = look.nearest_vertex(float(p_body[0]), float(p_body[1]))
            if dist_k <= self.vtol:
                return "vertex", f"vertex {k}"
            return "edge", f"edge {look.edge_of(s)}"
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
        bx, by = c * dx + s_ * dy, -s_ * dx + c * dy
        p_body = np.array([bx, by])
        look = self._lookup()
        s_val = (
            look.s_of_point(float(bx), float(by)) if look is not None else float(self.obj.s_of_point(p_body))
        )
        mode, label = self.feature(s_val, p_body)
        r["u"][i] = math.degrees(u)
        r["s"][i] = s_val
        r["contact"][i] = mode
        if self.mode_prev == "none":
            self.events.append(Event(t, "recontact", f"none -> {label}"))
        elif self.mode_prev != mode:
            self.events.append(Event(t, f"{self.mode_prev}_to_{mode}", f"{self.label_prev} -> {label}"))
        self.mode_prev, self.label_prev = mode, label
