"""Failure detection of a MuJoCo push: engine warnings, non-finite or runaway states, a lost contact."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from pushpose.errors import BackendError

from .model import MujocoModel

__all__ = ["ContactWatch", "check_health"]

_BAD_WARNINGS = (
    (mujoco.mjtWarning.mjWARN_BADQACC, "nan"),
    (mujoco.mjtWarning.mjWARN_BADQVEL, "nan"),
    (mujoco.mjtWarning.mjWARN_BADQPOS, "nan"),
    (mujoco.mjtWarning.mjWARN_CONTACTFULL, "unstable"),
    (mujoco.mjtWarning.mjWARN_CNSTRFULL, "unstable"),
)


def check_health(pm: MujocoModel, data: mujoco.MjData, t: float, speed_limit: float) -> None:
    """Raise :class:`BackendError` on MuJoCo warnings, a non-finite state or a runaway object.

    ``kind`` is ``"nan"`` for bad or non-finite values, ``"unstable"`` for full contact or
    constraint buffers and for an object faster than ``speed_limit`` (m/s).
    """
    counts = data.warning.number.tolist()
    for warning, kind in _BAD_WARNINGS:
        if counts[warning] > 0:
            raise BackendError(f"MuJoCo raised {warning.name} by t = {t:.6g} s", kind=kind, t=t)
    qvel = data.qvel
    if not (np.isfinite(data.qpos).all() and np.isfinite(qvel).all()):
        raise BackendError(f"the MuJoCo state is not finite at t = {t:.6g} s", kind="nan", t=t)
    od = pm.obj_dof
    speed = math.hypot(*qvel[od : od + 2].tolist())
    if speed > speed_limit:
        raise BackendError(
            f"object speed {speed:.3g} m/s exceeds {speed_limit:.3g} m/s at t = {t:.6g} s",
            kind="unstable",
            t=t,
        )


class ContactWatch:
    """Per-step watch on the finger contact: decides when a missing contact is a failure.

    A push may lose contact for real (the object slides away, or the disc slips past a
    vertex while still accelerating: the Figure 5 triangle does so for s0 near a vertex),
    and those rows are reported with contact ``"none"``. What an engine must not do is lose
    an object the finger is still pushing into: MuJoCo reporting no contact while finger
    and object overlap by more than ``tolerance`` (m) for more than ``limit`` steps in a
    row raises :class:`BackendError` with kind ``"lost_contact"``.
    """

    def __init__(self, limit: int, tolerance: float):
        self.limit = limit
        self.tolerance = tolerance
        self.missed = 0

    def seen(self) -> None:
        """Record one step with the contact reported."""
        self.missed = 0

    def update(self, t: float, in_contact: bool, gap: float) -> None:
        """Record one step: ``gap`` is the finger-object distance (m; < 0 overlap)."""
        if in_contact or gap >= -self.tolerance:
            self.missed = 0
            return
        self.missed += 1
        if self.missed > self.limit:
            raise BackendError(
                f"MuJoCo lost the object at t = {t:.6g} s: no contact for {self.missed} "
                f"steps while the finger overlaps it by {-gap:.3g} m",
                kind="lost_contact",
                t=t,
            )
