"""The exact contact frame of a finger on an ellipse (numpy and numba, no Drake).

Drake has no closed-form penetration query between an ellipse (``Ellipsoid`` or a convex mesh)
and the finger: it hands those pairs to FCL's portal refinement, whose normal is measured off
by up to 22 deg on an ellipse (``reports/engines/drake-normal``). A sphere against a box it does
in closed form. So ``walls = "tangent"`` gives Drake, before every step, the ellipse's tangent
plane at the contact as a box, and (for an elliptic finger) a sphere whose point nearest the
box is the finger's contact point: the box-sphere query then returns the two ellipses' exact
common normal, penetration depth and witness points (point contact does not depend on the
sphere's radius). This module computes that frame.

Signed distance of two convex shapes A (the object, centred at the origin of its frame) and B
(the finger, centred at ``c``), as a maximum over the unit direction ``n(phi) = (cos phi,
sin phi)`` (the separating-axis form; at an overlap its value is minus the penetration depth,
the minimum translation distance)::

    d = max_phi  n . c - h_A(n) - h_B(-n)

with ``h`` a shape's support function about its centre (an ellipse: ``sqrt(a^2 n_x^2 + b^2
n_y^2)`` in its own axes; a disc: its radius). The maximiser is the contact normal, outward
from A; the contact points are A's support point along ``n`` and B's along ``-n``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = [
    "ContactFrame",
    "DiscContactAngle",
    "contact_angle",
    "ellipse_contact",
    "ellipse_support",
    "support_point",
]

Array = NDArray[np.float64]

#: Directions of the initial grid search (the maximum is then refined by Newton's method).
GRID = 72
#: Newton iterations on f'(phi) = 0 (quadratic convergence from the best grid angle).
NEWTON_STEPS = 12


@dataclass(frozen=True)
class ContactFrame:
    """The contact between the object ellipse and a finger, in the object's frame.

    ``normal`` (2,) unit, outward from the object; ``point_object`` (2,) m, the object's
    support point along it (where the tangent plane touches); ``point_finger`` (2,) m, the
    finger's support point along ``-normal``; ``distance`` m, the signed distance (negative:
    penetration depth).
    """

    normal: Array
    point_object: Array
    point_finger: Array
    distance: float


def ellipse_support(a: float, b: float, phi: Array | float) -> tuple[Array, Array, Array]:
    """Support function of the ellipse (semi-axes ``a``, ``b`` along its x, y) along
    ``n(phi)`` and its first two derivatives in ``phi`` (each shaped like ``phi``, m)."""
    c, s = np.cos(phi), np.sin(phi)
    g = (a * c) ** 2 + (b * s) ** 2
    h = np.sqrt(g)
    g1 = (b * b - a * a) * np.sin(2 * phi)
    g2 = 2 * (b * b - a * a) * np.cos(2 * phi)
    h1 = g1 / (2 * h)
    h2 = (0.5 * g2 - h1 * h1) / h
    return h, h1, h2


@njit(cache=True)
def _support_kernel(a: float, b: float, phi: float, two: float) -> tuple[float, float, float]:
    """:func:`ellipse_support` at one angle in scalar floats, compiled. ``two`` is 2.0, given
    at run time: Python's ``x ** 2`` of a float is C's ``pow(|x|, 2.0)``, which differs from
    ``x * x`` in the last bit for about 1 in 1000 arguments, and a constant exponent would let
    the compiler turn ``pow`` into that product."""
    c, s = math.cos(phi), math.sin(phi)
    g = math.pow(abs(a * c), two) + math.pow(abs(b * s), two)
    h = math.sqrt(g)
    g1 = (b * b - a * a) * math.sin(2 * phi)
    g2 = 2 * (b * b - a * a) * math.cos(2 * phi)
    h1 = g1 / (2 * h)
    h2 = (0.5 * g2 - h1 * h1) / h
    return h, h1, h2


def _support_scalar(a: float, b: float, phi: float) -> tuple[float, float, float]:
    """:func:`ellipse_support` at one angle, in ``math`` (the same operations in the same
    order: ``math``'s cos, sin and sqrt return numpy's float64 bits on the machines measured,
    ``reports/engines/overhead-probes``), without numpy's per-call cost: the plain-Python
    form of :func:`_support_kernel`."""
    return _support_kernel.py_func(a, b, phi, 2.0)


@njit(cache=True)
def _f_derivs(
    a: float,
    b: float,
    cx: float,
    cy: float,
    radius: float,
    fa: float,
    fb: float,
    fangle: float,
    phi: float,
    two: float,
) -> tuple[float, float, float]:
    """The signed-distance function f(phi) of :func:`ellipse_contact` and its first two
    derivatives (m, m/rad, m/rad^2): a disc finger of ``radius`` when ``fa`` is 0, else an
    ellipse finger (``fa``, ``fb``, turned by ``fangle`` relative to the object)."""
    h, h1, h2 = _support_kernel(a, b, phi, two)
    cs, sn = math.cos(phi), math.sin(phi)
    f = cx * cs + cy * sn - h
    f1 = -cx * sn + cy * cs - h1
    f2 = -cx * cs - cy * sn - h2
    if fa != 0.0:  # h_B(-n) = h_B(n): an ellipse is centrally symmetric
        k, k1, k2 = _support_kernel(fa, fb, phi - fangle, two)
        f, f1, f2 = f - k, f1 - k1, f2 - k2
    else:  # a disc's support function is its radius in every direction
        f = f - radius
    return f, f1, f2


@njit(cache=True)
def _contact_angle_kernel(
    a: float,
    b: float,
    cx: float,
    cy: float,
    radius: float,
    fa: float,
    fb: float,
    fangle: float,
    cs: Array,
    sn: Array,
    h: Array,
    finger_h: Array,
    two: float,
) -> tuple[float, float]:
    """(phi rad, f m) of :func:`ellipse_contact`: the grid's best direction (``cs``, ``sn``,
    ``h`` (GRID,): the object's terms; ``finger_h`` (GRID,): an ellipse finger's support
    function there, unused for a disc), then Newton's method on f'(phi) = 0. The same
    operations in the same order as numpy on the grid and Python floats in the iteration."""
    best, k_best = -math.inf, 0
    for j in range(cs.shape[0]):
        v = cx * cs[j] + cy * sn[j] - h[j]
        v = v - radius if fa == 0.0 else v - finger_h[j]
        if v != v:  # numpy's argmax: the first NaN
            k_best = j
            break
        if v > best:
            best, k_best = v, j
    phi = 2 * math.pi * k_best / cs.shape[0]
    for _ in range(NEWTON_STEPS):
        _, f1, f2 = _f_derivs(a, b, cx, cy, radius, fa, fb, fangle, phi, two)
        if f2 >= 0:  # not concave here (never seen near a maximum): keep the angle
            break
        step = f1 / f2
        phi -= step
        if abs(step) < 1e-14:
            break
    return phi, _f_derivs(a, b, cx, cy, radius, fa, fb, fangle, phi, two)[0]


#: The grid's directions, rad, (GRID,) (read-only).
_GRID_ANGLES = 2 * math.pi * np.arange(GRID) / GRID
_GRID_ANGLES.flags.writeable = False


def _support_h(a: float, b: float, phi: Array) -> Array:
    """:func:`ellipse_support`'s value alone (the same operations), m, shaped like ``phi``."""
    c, s = np.cos(phi), np.sin(phi)
    return np.sqrt((a * c) ** 2 + (b * s) ** 2)


@functools.lru_cache(maxsize=64)
def _grid_support(a: float, b: float) -> tuple[Array, Array, Array]:
    """(cos, sin, support function) of the ellipse on the ``GRID`` directions (each (GRID,)),
    a model's constants (read-only arrays)."""
    out = (np.cos(_GRID_ANGLES), np.sin(_GRID_ANGLES), _support_h(a, b, _GRID_ANGLES))
    for v in out:
        v.flags.writeable = False
    return out


#: The ellipse finger's grid support function when the finger is a disc (unused).
_NO_FINGER = np.zeros(GRID)
_NO_FINGER.flags.writeable = False


def support_point(a: float, b: float, phi: float) -> tuple[float, float]:
    """The ellipse's boundary point (x, y) m whose outward normal is at angle ``phi``."""
    c, s = math.cos(phi), math.sin(phi)
    h = math.hypot(a * c, b * s)
    return a * a * c / h, b * b * s / h


def _support_point(a: float, b: float, phi: float) -> Array:
    """:func:`support_point` as an array (2,) m."""
    return np.array(support_point(a, b, phi))


def contact_angle(
    a: float,
    b: float,
    centre: Array | tuple[float, float],
    *,
    radius: float | None = None,
    finger_axes: tuple[float, float] | None = None,
    finger_angle: float = 0.0,
) -> tuple[float, float]:
    """(phi rad, signed distance m) of :func:`ellipse_contact` (the same arguments): the
    contact normal's angle in the object frame and the distance, without building the frame."""
    if (radius is None) == (finger_axes is None):
        raise ValueError("give exactly one of radius and finger_axes")
    cx, cy = float(centre[0]), float(centre[1])
    cs, sn, h = _grid_support(float(a), float(b))
    if finger_axes is not None:
        fa, fb = float(finger_axes[0]), float(finger_axes[1])
        finger_h = _support_h(fa, fb, _GRID_ANGLES - finger_angle)
        r = 0.0
    else:
        fa = fb = 0.0
        finger_h = _NO_FINGER
        r = float(radius)
    return _contact_angle_kernel(
        float(a), float(b), cx, cy, r, fa, fb, float(finger_angle), cs, sn, h, finger_h, 2.0
    )


class DiscContactAngle:
    """The contact normal's angle of :func:`ellipse_contact` for a disc finger of ``radius``
    (m) on the ellipse (``a``, ``b``, m), one finger centre at a time: the model's grid
    built once, then the compiled search (the same numbers as :func:`contact_angle`)."""

    def __init__(self, a: float, b: float, radius: float):
        self.a, self.b, self.radius = float(a), float(b), float(radius)
        self.grid = _grid_support(self.a, self.b)

    def __call__(self, cx: float, cy: float) -> float:
        """phi (rad, object frame) of the finger centred at (cx, cy) (m, object frame)."""
        cs, sn, h = self.grid
        return _contact_angle_kernel(
            self.a, self.b, cx, cy, self.radius, 0.0, 0.0, 0.0, cs, sn, h, _NO_FINGER, 2.0
        )[0]


def ellipse_contact(
    a: float,
    b: float,
    centre: Array | tuple[float, float],
    *,
    radius: float | None = None,
    finger_axes: tuple[float, float] | None = None,
    finger_angle: float = 0.0,
) -> ContactFrame:
    """The contact frame of the ellipse (``a``, ``b``, m) and a finger centred at ``centre``
    ((2,) m, object frame): a disc of ``radius`` or an ellipse of ``finger_axes`` turned by
    ``finger_angle`` (rad, relative to the object). The best of ``GRID`` directions starts
    Newton's method on f'(phi) = 0."""
    phi, f = contact_angle(a, b, centre, radius=radius, finger_axes=finger_axes, finger_angle=finger_angle)
    cx, cy = float(centre[0]), float(centre[1])
    n = np.array([math.cos(phi), math.sin(phi)])
    p_a = _support_point(a, b, phi)
    if radius is not None:
        p_b = np.array([cx, cy]) - radius * n
    else:
        fa, fb = finger_axes  # type: ignore[misc]
        q = _support_point(fa, fb, phi + math.pi - finger_angle)  # finger frame, along -n
        cf, sf = math.cos(finger_angle), math.sin(finger_angle)
        p_b = np.array([cx + cf * q[0] - sf * q[1], cy + sf * q[0] + cf * q[1]])
    return ContactFrame(normal=n, point_object=p_a, point_finger=p_b, distance=f)
