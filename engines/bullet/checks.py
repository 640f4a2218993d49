"""Failure detection of a Bullet push: a non-finite or runaway state, a deep penetration."""

from __future__ import annotations

import math

from pushpose.errors import BackendError

__all__ = ["check_penetration", "check_state"]


def check_state(
    t: float, pose: tuple[float, float, float], vel: tuple[float, float, float], limit: float
) -> None:
    """Raise ``nan`` on a non-finite pose (m, m, rad) or velocity (m/s, m/s, rad/s), and
    ``unstable`` when the object's speed exceeds ``limit`` (m/s)."""
    if not all(map(math.isfinite, (*pose, *vel))):
        raise BackendError(f"bullet: non-finite object state at t = {t:.6g} s", kind="nan", t=t)
    speed = math.hypot(vel[0], vel[1])
    if speed > limit:
        raise BackendError(
            f"bullet: object speed {speed:.3g} m/s exceeds {limit:.3g} m/s at t = {t:.6g} s",
            kind="unstable",
            t=t,
        )


def check_penetration(t: float, depth: float, limit: float) -> None:
    """Raise ``penetration`` when the finger is deeper than ``limit`` (m) in the object."""
    if depth > limit:
        raise BackendError(
            f"bullet: the finger penetrates the object by {depth:.3g} m "
            f"(max_penetration {limit:.3g} m) at t = {t:.6g} s",
            kind="penetration",
            t=t,
        )
