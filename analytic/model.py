"""Pack a scenario into the arrays the compiled kernels take."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pushpose.analytic.friction import FrictionData, friction_data
from pushpose.analytic.kernels import EDGE, FINGER_DISC, FINGER_ELLIPSE, FINGER_LINE, SMOOTH, KernelModel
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
from pushpose.pressure import SupportPressure, scenario_pressure
from pushpose.scenario import Scenario

__all__ = ["PushModel", "build_model"]

_FINGER_KINDS = {"disc": FINGER_DISC, "ellipse": FINGER_ELLIPSE, "line": FINGER_LINE}


@dataclass(frozen=True, eq=False)
class PushModel:
    """A scenario compiled for the kernels.

    ``arrays`` is the :class:`pushpose.analytic.kernels.KernelModel` the compiled kernels take;
    ``y0`` (8,) the initial state (internal units), ``mode0``/``k0`` the initial contact mode
    and edge index.

    The kernels work about the centre of mass: their frame is the contract's body frame
    (``shape``'s, area centroid at 0) shifted by ``com_offset`` (body frame, m; non-zero for
    a linear pressure only), so the kernel state's ``(x, y)`` is the centre of mass and its
    velocity the centre of mass's. ``y0`` is a kernel state; :meth:`to_contract` and
    :meth:`to_kernel` convert states, :attr:`pose0` is the contract's initial pose.
    """

    scenario: Scenario
    finger: Finger
    shape: ObjectShape
    motion: FingerMotion
    friction: FrictionData
    arrays: KernelModel
    y0: np.ndarray
    mode0: int
    k0: int
    pressure: SupportPressure | None = None
    com_offset: np.ndarray = field(default_factory=lambda: np.zeros(2))

    @property
    def line_half_length(self) -> float:
        return self.finger.length / 2 if isinstance(self.finger, LineFinger) else math.inf

    @property
    def pose0(self) -> tuple[float, float, float]:
        """The initial pose (x, y, theta) of the contract's body frame (m, m, rad)."""
        y = self.to_contract(self.y0)
        return float(y[0]), float(y[1]), float(y[2])

    def _shift(self, Y: np.ndarray, sign: float) -> np.ndarray:
        cx, cy = (float(v) for v in self.com_offset)
        if cx == 0.0 and cy == 0.0:
            return Y
        Y = np.array(Y, dtype=float, copy=True)
        th = Y[..., 2]
        rcx = np.cos(th) * cx - np.sin(th) * cy  # R(theta) com_offset
        rcy = np.sin(th) * cx + np.cos(th) * cy
        w = Y[..., 5]
        Y[..., 0] += sign * rcx
        Y[..., 1] += sign * rcy
        Y[..., 3] -= sign * w * rcy  # v_com = v_origin + w J R c
        Y[..., 4] += sign * w * rcx
        return Y

    def to_contract(self, Y: np.ndarray) -> np.ndarray:
        """Kernel states (..., 8) as states of the contract's body frame (pose and velocity
        of the area centroid); the same array when ``com_offset`` is 0."""
        return self._shift(Y, -1.0)

    def to_kernel(self, Y: np.ndarray) -> np.ndarray:
        """Contract states (..., 8) as kernel states (centre of mass); inverse of
        :meth:`to_contract`."""
        return self._shift(Y, 1.0)

    def contract_xy(self, x: np.ndarray, y: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Kernel positions (centre of mass) at angles ``theta`` (rad) as contract positions."""
        cx, cy = (float(v) for v in self.com_offset)
        if cx == 0.0 and cy == 0.0:
            return x, y
        c, s = np.cos(theta), np.sin(theta)
        return x - (c * cx - s * cy), y - (s * cx + c * cy)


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
    pressure = scenario_pressure(scenario, shape)
    # the kernels' frame has its origin at the centre of mass (shifted by a linear pressure)
    com = np.asarray(pressure.com, dtype=float)
    fr = friction_data(shape, pressure)
    mu_plane = scenario.plane.mu if mu is None else mu
    s_start = scenario.start.s0 if s0 is None else s0
    if isinstance(shape, PolygonShape):
        verts = np.ascontiguousarray(
            shape.vertices - com if pressure.shifted else shape.vertices, dtype=float
        )
        S = np.ascontiguousarray(shape.S, dtype=float)
        okind = 0
    else:
        verts = np.array([[shape.a, shape.b]])
        S = np.zeros(2)
        okind = 1
    arrays = KernelModel(
        finger_kind=_FINGER_KINDS[finger.kind],
        finger_params=finger_params(finger),
        object_kind=okind,
        verts=verts,
        S=S,
        friction=fr.packed(),
        eta2=float(pressure.gyration_sq),
        mug_over_area=float(mu_plane * scenario.plane.g / shape.area),
        breaks=np.ascontiguousarray(motion.breaks, dtype=float),
        acc=np.ascontiguousarray(motion.acc, dtype=float),
        p0=np.ascontiguousarray(motion.p0, dtype=float),
        v0=np.ascontiguousarray(motion.v0, dtype=float),
        mu_c=float(scenario.contact.mu),
    )
    u0 = float(finger.u_internal(scenario.start.u0))
    x0, y0, th0 = initial_pose(finger, shape, s_start, u0)
    s_int, mode0, k0 = object_param(shape, s_start)
    state = np.array([x0, y0, th0, 0.0, 0.0, 0.0, u0, s_int])
    model = PushModel(scenario, finger, shape, motion, fr, arrays, state, mode0, k0, pressure, com)
    if pressure.shifted:
        object.__setattr__(model, "y0", model.to_kernel(state))
    return model
