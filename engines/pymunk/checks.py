"""Failure detection of a pymunk push: non-finite or runaway state, penetration, tunnelling."""

from __future__ import annotations

import math

from pushpose.errors import BackendError

__all__ = [
    "UNSTABLE_SPEED_FACTOR",
    "UNSTABLE_SPEED_FLOOR",
    "check_penetration",
    "check_state",
    "check_tunnelling",
]

#: The object is unstable when its speed exceeds this many times the finger's top speed.
UNSTABLE_SPEED_FACTOR = 10.0
#: Floor of the unstable-speed bound, m/s.
UNSTABLE_SPEED_FLOOR = 0.1


def check_state(
    t: float, bx: float, by: float, vx: float, vy: float, w: float, ang: float, v_cap: float, radius: float
) -> None:
    """Raise ``nan`` on a non-finite object state, ``unstable`` on a speed (m/s) or angular
    speed (rad/s) times ``radius`` (m) above ``v_cap`` (m/s)."""
    if not all(map(math.isfinite, (bx, by, vx, vy, w, ang))):
        raise BackendError(f"pymunk: non-finite object state at t = {t:.6g} s", kind="nan", t=t)
    speed = math.hypot(vx, vy)
    if speed > v_cap or abs(w) * radius > v_cap:
        raise BackendError(
            f"pymunk: unstable step at t = {t:.6g} s: object speed {speed:.3g} m/s, "
            f"angular speed {w:.3g} rad/s (bound {v_cap:.3g} m/s)",
            kind="unstable",
            t=t,
        )


def check_penetration(t: float, depth: float, max_pen: float) -> None:
    """Raise ``penetration`` when the true contact depth (m) exceeds ``max_pen`` (m)."""
    if depth > max_pen:
        raise BackendError(
            f"pymunk: penetration {depth:.3g} m beyond max_penetration {max_pen:.3g} m at t = {t:.6g} s",
            kind="penetration",
            t=t,
        )


def check_tunnelling(
    poly, prev: tuple[float, float], pos: tuple[float, float], radius: float, t: float
) -> None:
    """Fail when the finger passed through the object during a step without contact.
    Losing the object is judged against the analytic model after the run
    (:class:`pushpose.engines.common.EngineSimulator`): on a frictionless plane or at a
    vertex the exact model loses contact too while the finger still pushes."""
    # tunnelling: the finger's half-radius disc swept through the object this step
    hit = poly.segment_query(prev, pos, 0.5 * radius)
    if hit is not None and hit.shape is not None:
        raise BackendError(
            f"pymunk: the finger passed through the object at t = {t:.6g} s", kind="lost_contact", t=t
        )
