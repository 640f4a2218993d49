"""Geometry for the drawings: object and finger outlines in the world, at chosen instants.

Plain numpy (the compute half): the top-down and animation sections put these arrays in their
contexts and only plot them when rendering.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

__all__ = ["PushShapes", "instants", "poses_at", "push_shapes", "world_outlines"]


def world_outlines(outline: np.ndarray, x: np.ndarray, y: np.ndarray, theta_deg: np.ndarray) -> np.ndarray:
    """Body-frame outline (m, 2) placed at poses (k,) -> world outlines (k, m, 2)."""
    th = np.radians(np.asarray(theta_deg, dtype=float))
    c, s = np.cos(th)[:, None], np.sin(th)[:, None]
    px, py = outline[None, :, 0], outline[None, :, 1]
    wx = c * px - s * py + np.asarray(x, float)[:, None]
    wy = s * px + c * py + np.asarray(y, float)[:, None]
    return np.stack([wx, wy], axis=-1)


def instants(t: np.ndarray, k: int) -> np.ndarray:
    """Indices of ``k`` rows of a time column evenly spread in time, first and last included."""
    t = np.asarray(t, float)
    if len(t) <= k:
        return np.arange(len(t))
    targets = np.linspace(t[0], t[-1], k)
    idx = np.clip(np.searchsorted(t, targets), 0, len(t) - 1)
    return np.unique(idx)


class PushShapes:
    """Outlines of one scenario's object (body frame) and finger (relative to its origin)."""

    def __init__(self, scenario):
        from pushpose.geometry import make_finger, make_object

        self.object = np.asarray(make_object(scenario.object, file=scenario.source).outline(120))
        finger = make_finger(scenario.finger)
        if finger.kind == "line":
            u = np.array([-finger.length / 2, finger.length / 2])
        else:
            u = np.linspace(0.0, 2 * math.pi, 49)
        self.finger = np.asarray(finger.point(u))
        self.finger_closed = finger.kind != "line"


def push_shapes(scenario) -> PushShapes | None:
    """:class:`PushShapes` of a scenario, or None when it is unknown or cannot be built."""
    if scenario is None:
        return None
    try:
        return PushShapes(scenario)
    except Exception:
        return None


def poses_at(traj: pd.DataFrame, times: np.ndarray) -> dict[str, np.ndarray]:
    """Object pose and finger origin of a push at ``times`` (the last row held after its end;
    NaN before its start)."""
    t = traj["t"].to_numpy(float)
    out = {}
    for col in ("x", "y", "theta", "finger_x", "finger_y"):
        v = traj[col].to_numpy(float)
        ok = np.isfinite(v)
        if ok.sum() == 0:
            out[col] = np.full(len(times), np.nan)
            continue
        vals = np.interp(times, t[ok], v[ok])
        vals[times < t[ok][0] - 1e-12] = np.nan
        out[col] = vals
    return out


def drawn_at(shapes: PushShapes, traj: pd.DataFrame, times: np.ndarray) -> dict[str, np.ndarray]:
    """World outlines of the object ``(k, m, 2)`` and the finger ``(k, f, 2)`` of one push at
    ``times`` (k,), m."""
    at = poses_at(traj, times)
    return {
        "object": world_outlines(shapes.object, at["x"], at["y"], at["theta"]),
        "finger": shapes.finger[None] + np.stack([at["finger_x"], at["finger_y"]], axis=-1)[:, None],
    }
