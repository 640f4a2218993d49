"""Pack a scenario into the arrays the compiled kernels take."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pushpose.analytic.friction import FrictionData, friction_data
from pushpose.analytic.kernels import EDGE, FINGER_DISC, FINGER_ELLIPSE, FINGER_LINE, SMOOTH
from pushpose.geometry import (
    EllipseShape,
    Finger,
    LineFinger,
    ObjectShape,
    PolygonShape,
    initial_pose,
    make_finger,
    make_object,
)
from pushpose.motion import FingerMotion
from pushpose.scenario import Scenario

__all__ = ["PushModel", "build_model"]

_FINGER_KINDS = {"disc": FINGER_DISC, "ellipse": FINGER_ELLIPSE, "line": FINGER_LINE}


@dataclass(frozen=True, eq=False)
class PushModel:
    """A scenario compiled for the kernels.

    ``arrays`` is the tuple :func:`pushpose.analytic.kernels.contact_rhs` takes;
    ``y0`` (8,) the initial state (internal units), ``mode0``/``k0`` the initial contact mode
    and edge index.
    """

    scenario: Scenario
    finger: Finger
    shape: ObjectShape
    motion: FingerMotion
    friction: FrictionData
    arrays: tuple[Any, ...]
    y0: np.ndarray
    mode0: int
    k0: int

    @property
    def line_half_length(self) -> float:
        return self.finger.length / 2 if isinstance(self.finger, LineFinger) else math.inf


def finger_params(finger: Finger) -> np.ndarray:
    """(p1, p2, cos angle, sin angle) for :func:`pushpose.analytic.kernels.finger_curve`."""
    c, s = math.cos(finger.angle), math.sin(finger.angle)
    if finger.kind == "disc":
        return np.array([finger.radius, 0.0, c, s])
    if finger.kind == "ellipse":
        return np.array([finger.a, finger.b, c, s])
    return np.array([finger.length, 0.0, c, s])


def object_param(shape: ObjectShape, s: float) -> tuple[float, int, int]:
    """(internal s, mode, edge index) for a contract arc length s on ``shape``."""
    if isinstance(shape, PolygonShape):
        return float(s), EDGE, shape.edge_of(s)
    assert isinstance(shape, EllipseShape)
    return float(shape.param_of_s(s)), SMOOTH, 0


def build_model(scenario: Scenario, *, mu: float | None = None, s0: float | None = None) -> PushModel:
    """Compile ``scenario`` (optionally with another plane ``mu`` or start ``s0``)."""
    finger = make_finger(scenario.finger)
    shape = make_object(scenario.object, file=scenario.source)
    motion = FingerMotion.from_segments(scenario.motion)
    fr = friction_data(shape)
    mu_plane = scenario.plane.mu if mu is None else mu
    s_start = scenario.start.s0 if s0 is None else s0
    if isinstance(shape, PolygonShape):
        verts = np.ascontiguousarray(shape.vertices, dtype=float)
        S = np.ascontiguousarray(shape.S, dtype=float)
        okind = 0
    else:
        verts = np.array([[shape.a, shape.b]])
        S = np.zeros(2)
        okind = 1
    arrays = (
        _FINGER_KINDS[finger.kind],
        finger_params(finger),
        okind,
        verts,
        S,
        fr.packed(),
        float(shape.gyration_sq),
        float(mu_plane * scenario.plane.g / shape.area),
        np.ascontiguousarray(motion.breaks),
        np.ascontiguousarray(motion.acc),
        np.ascontiguousarray(motion.p0),
        np.ascontiguousarray(motion.v0),
        float(scenario.contact.mu),
    )
    u0 = float(finger.u_internal(scenario.start.u0))
    x0, y0, th0 = initial_pose(finger, shape, s_start, u0)
    s_int, mode0, k0 = object_param(shape, s_start)
    state = np.array([x0, y0, th0, 0.0, 0.0, 0.0, u0, s_int])
    return PushModel(scenario, finger, shape, motion, fr, arrays, state, mode0, k0)
