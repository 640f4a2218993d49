"""What every engine backend shares: the check against the analytic model's contact.

An engine cannot know by itself whether losing the object is physics or failure: near a
polygon vertex the exact model loses contact too. :class:`EngineSimulator` therefore runs
the analytic model on the same scenario after the engine (a few milliseconds) and raises
:class:`~pushpose.errors.BackendError` of kind ``lost_contact`` when the engine has no
contact on two or more consecutive output rows while the analytic model still has it, more
than ``REFERENCE_GRACE_S`` before the analytic model's own contact loss.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from itertools import pairwise
from typing import Any

import numpy as np

from pushpose.errors import BackendError
from pushpose.scenario import Scenario
from pushpose.simulator import PushSimulator, Setting
from pushpose.trajectory import Trajectory

__all__ = [
    "MAX_ITERATIONS",
    "MAX_PENETRATION",
    "MAX_SPEED",
    "MAX_SUPPORT_POINTS",
    "REFERENCE_CHECK",
    "REFERENCE_GRACE_S",
    "VERTEX_TOLERANCE",
    "EngineSimulator",
    "check_contact_against_reference",
    "speed_limit",
    "substeps",
]

#: The most support points a ``support_points`` setting may request; more is refused at load
#: (exit 2). 24 times the most any study uses (4096, pymunk's convergence sweep): a bound
#: against a typo, which would otherwise build arrays that do not fit in memory.
MAX_SUPPORT_POINTS = 100_000

#: The most solver iterations an ``iterations`` setting may ask for: the engines hold it in a
#: C int (pymunk's ``Space.iterations``, MuJoCo's ``opt.iterations``, Bullet's
#: ``numSolverIterations``); a larger value overflowed (pymunk: OverflowError).
MAX_ITERATIONS = 2**31 - 1

#: An engine may lose contact this long before the analytic model does, s.
REFERENCE_GRACE_S = 0.02

REFERENCE_CHECK = Setting(
    "reference_check",
    True,
    "",
    "fail the run (lost_contact) when the engine loses the object while the analytic model keeps it",
)


# settings every 3-D engine backend declares alike
MAX_PENETRATION = Setting(
    "max_penetration",
    5e-4,
    "m",
    "fail (kind 'penetration') when the finger penetrates the object deeper",
    minimum=0.0,
)
VERTEX_TOLERANCE = Setting(
    "vertex_tolerance",
    1e-4,
    "m",
    "a contact point this close to a polygon vertex is reported as 'vertex'",
    minimum=0.0,
)
MAX_SPEED = Setting(
    "max_speed",
    10.0,
    "m/s",
    "fail (kind 'unstable') when the object moves faster than this plus the finger's top speed",
    minimum=0.0,
)


def substeps(span: float, dt: float) -> tuple[float, int]:
    """How an engine steps an interval of ``span`` s at the requested step ``dt`` s: (h s, n),
    n = ceil(span / dt) steps (less 1e-9, so a span of a whole number of ``dt`` in floats stays
    whole; at least one) of h = span / n, the largest step not above ``dt`` dividing it."""
    n = max(1, math.ceil(span / dt - 1e-9))
    return span / n, n


def check_contact_against_reference(scenario: Scenario, traj: Trajectory, backend: str) -> None:
    """Raise BackendError if ``traj`` loses contact where the analytic model keeps it."""
    from pushpose.analytic.backend import AnalyticSimulator

    try:
        ref = AnalyticSimulator().run(scenario)
    except BackendError:
        return  # no reference to judge by
    lost_ref = [e.t for e in ref.events if e.kind in ("contact_lost", "off_finger_end", "recontact")]
    t_ref = min(lost_ref) if lost_ref else np.inf
    ref_contact = dict(zip(np.round(ref.t, 9), ref.contact != "none", strict=True))
    bad = [
        t
        for t, c in zip(traj.t, traj.contact, strict=True)
        if c == "none" and ref_contact.get(round(float(t), 9), False) and t < t_ref - REFERENCE_GRACE_S
    ]
    dt = scenario.output_dt
    runs = [b for a, b in pairwise(bad) if b - a <= 1.5 * dt]
    if runs:
        raise BackendError(
            f"{backend} lost the object at t = {bad[0]:.4g} s while the analytic model keeps contact"
            + (f" until {t_ref:.4g} s" if np.isfinite(t_ref) else ""),
            kind="lost_contact",
            t=float(bad[0]),
        )


class EngineSimulator(PushSimulator):
    """Base of the engine backends: after ``_simulate``, the reference contact check."""

    def run(self, scenario: Scenario) -> Trajectory:
        traj = super().run(scenario)
        settings: Mapping[str, Any] = traj.meta.get("settings", {})
        if settings.get("reference_check", True):
            check_contact_against_reference(scenario, traj, self.name)
        return traj


def speed_limit(motion: Any, t_out: np.ndarray, max_speed: float) -> float:
    """The object speed (m/s) above which an engine's step counts as unstable: the
    ``max_speed`` setting plus the finger's top speed over the push (its velocity at the
    motion's segment breaks and at the output times ``t_out`` (n,), s)."""
    v = motion.velocity(np.append(motion.breaks, t_out))
    return max_speed + float(np.max(np.linalg.norm(v, axis=1)))
