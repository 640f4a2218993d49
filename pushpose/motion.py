"""Finger motion: from rest at the world origin, piecewise-constant acceleration."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["FingerMotion"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class FingerMotion:
    """Piecewise-constant finger acceleration starting at rest at (0, 0).

    Attributes (k segments): ``breaks`` (k + 1,) segment start times with ``breaks[-1]`` the
    end, s; ``acc`` (k, 2) m/s^2; ``p0`` (k, 2) and ``v0`` (k, 2) position (m) and velocity
    (m/s) at each segment start.
    """

    breaks: Array
    acc: Array
    p0: Array
    v0: Array

    @classmethod
    def from_segments(cls, segments) -> FingerMotion:
        """Build from a scenario's ``motion`` (a sequence of MotionSegment)."""
        durations = np.array([seg.duration for seg in segments], dtype=float)
        acc = np.array([seg.acceleration for seg in segments], dtype=float).reshape(-1, 2)
        breaks = np.concatenate([[0.0], np.cumsum(durations)])
        p0 = np.zeros_like(acc)
        v0 = np.zeros_like(acc)
        for i in range(1, len(acc)):
            d = durations[i - 1]
            v0[i] = v0[i - 1] + acc[i - 1] * d
            p0[i] = p0[i - 1] + v0[i - 1] * d + 0.5 * acc[i - 1] * d * d
        return cls(breaks=breaks, acc=acc, p0=p0, v0=v0)

    @property
    def duration(self) -> float:
        return float(self.breaks[-1])

    def _segment(self, t: Array) -> tuple[Array, Array]:
        k = np.clip(np.searchsorted(self.breaks, t, side="right") - 1, 0, len(self.acc) - 1)
        return k, t - self.breaks[k]

    def position(self, t: float | Array) -> Array:
        """Finger origin at time(s) t, shape (..., 2), m."""
        t = np.asarray(t, dtype=float)
        k, tau = self._segment(t)
        tau = tau[..., None]
        return self.p0[k] + self.v0[k] * tau + 0.5 * self.acc[k] * tau**2

    def velocity(self, t: float | Array) -> Array:
        """Finger velocity at time(s) t, shape (..., 2), m/s."""
        t = np.asarray(t, dtype=float)
        k, tau = self._segment(t)
        return self.v0[k] + self.acc[k] * tau[..., None]

    def acceleration(self, t: float | Array) -> Array:
        """Finger acceleration at time(s) t (right-continuous), shape (..., 2), m/s^2."""
        t = np.asarray(t, dtype=float)
        k, _ = self._segment(t)
        return self.acc[k]
