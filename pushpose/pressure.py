"""Support pressure distributions (``[plane.pressure]``) resolved on an object's shape.

A rigid object resting on a plane is in moment balance about the horizontal axes through
its centre of mass, so its centre of pressure is its centre of mass. The three kinds
(model and accuracy in ``docs/physics.md``, *Support pressure*):

* ``uniform``: pressure and density uniform; centre of mass at the area centroid;
* ``points``: k >= 3 non-collinear support points p_i (body frame, m) with loads w_i > 0.
  The mass stays uniform (centre of mass at the area centroid, I = m eta^2), so the loads
  must be centred on it: sum w_i p_i = 0. Three points without weights are a tripod, whose
  loads follow uniquely from statics (the barycentric coordinates of the centroid in their
  triangle, refused when it lies outside); more points without weights get equal loads,
  which must then be centred. In the analytic model each point is a soft point contact
  with a small torsional radius (:data:`TORSION_RADIUS`);
* ``linear``: density, and with it the pressure (each column of the object rests on the
  plane beneath it), proportional to 1 + g.p with p in the body frame (area centroid at
  0; its mean over the area is 1). The centre of mass, which is the centre of pressure,
  moves to c_m = J g / A (J the second-moment tensor about the centroid), and the moment
  of inertia about it is m (int |p|^2 rho dA / A - |c_m|^2). Polygons only (the analytic
  ellipse kernels assume the centre of mass at the ellipse's centre).

Every problem is a one-line :class:`~pushpose.errors.ScenarioError` naming the file and the
``plane.pressure`` key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pushpose.errors import ScenarioError
from pushpose.geometry import EllipseShape, ObjectShape, PolygonShape, make_object
from pushpose.scenario import PressureSpec

__all__ = [
    "CENTRE_TOLERANCE",
    "TORSION_RADIUS",
    "SupportPressure",
    "linear_moments",
    "resolve_pressure",
    "scenario_pressure",
    "tripod_weights",
    "validate_pressure",
]

Array = NDArray[np.float64]

#: The loads' centre must be the centre of mass within this fraction of the object's size.
CENTRE_TOLERANCE = 1e-9
#: Default torsional radius of a point support in the analytic model, relative to the
#: object's radius (``plane.pressure.torsion_radius`` sets it in metres): each point resists
#: spinning about itself with up to this radius times its friction force (a disc foot of
#: radius r has 2 r / 3), which keeps the friction continuous when the rotation centre
#: crosses a support point, where a pushed tripod pivots. Its cost and measured effect are
#: in docs/physics.md (smaller is closer to bare points and stiffer to integrate).
TORSION_RADIUS = 1e-3

_KEY = "plane.pressure"


@dataclass(frozen=True, eq=False)
class SupportPressure:
    """A pressure distribution resolved on one shape (body frame: area centroid at 0, m).

    ``com`` (2,): centre of mass = centre of pressure. ``gyration_sq``: I / m about ``com``,
    m^2. ``gradient`` (2,): g of the density 1 + g.p, 1/m (zeros unless ``linear``).
    ``points`` (k, 2) and ``weights`` (k,) summing to 1: the support points (``points``
    only, else None). ``torsion_radius``: m, the analytic model's soft-point radius.
    """

    kind: str
    com: Array
    gyration_sq: float
    gradient: Array
    points: Array | None = None
    weights: Array | None = None
    torsion_radius: float = 0.0

    @property
    def shifted(self) -> bool:
        """Whether the centre of mass is off the area centroid."""
        return bool(np.any(self.com != 0.0))

    def density(self, p: Array) -> Array:
        """Relative density (mean 1 over the area) at body-frame points p (..., 2)."""
        p = np.asarray(p, dtype=float)
        return 1.0 + p @ self.gradient


def uniform(shape: ObjectShape) -> SupportPressure:
    return SupportPressure("uniform", np.zeros(2), float(shape.gyration_sq), np.zeros(2))


def _triangle_rule(order: int = 4) -> tuple[Array, Array, Array]:
    x, w = np.polynomial.legendre.leggauss(order)
    x, w = 0.5 * (x + 1.0), 0.5 * w
    xi, eta = np.meshgrid(x, x, indexing="ij")
    return (xi * (1 - eta)).ravel(), (xi * eta).ravel(), (np.outer(w, w) * xi).ravel()


def polygon_moment(shape: PolygonShape, f) -> float:
    """int f(p) dA over the polygon (body frame) for a polynomial f of degree <= 6, exact:
    a collapsed Gauss rule on the fan of triangles about the centroid."""
    l1, l2, wq = _triangle_rule()
    v = shape.vertices
    total = 0.0
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        det = a[0] * b[1] - a[1] * b[0]
        p = l1[:, None] * a + l2[:, None] * b
        total += det * float(wq @ f(p))
    return total


def linear_moments(shape: PolygonShape, gradient: Array) -> tuple[Array, float]:
    """Centre of mass (2,) and I/m about it (m^2) of the density 1 + g.p on ``shape``."""
    g = np.asarray(gradient, dtype=float)
    area = shape.area

    def rho(p):
        return 1.0 + p @ g

    com = np.array([polygon_moment(shape, lambda p, i=i: p[:, i] * rho(p)) for i in range(2)]) / area
    i0 = polygon_moment(shape, lambda p: (p * p).sum(1) * rho(p)) / area
    return com, float(i0 - com @ com)


def tripod_weights(points: Array, centre: Array) -> Array:
    """Loads (3,) summing to 1 of three points whose weighted centre is ``centre``."""
    a = np.vstack([np.asarray(points, dtype=float).T, np.ones(3)])
    return np.linalg.solve(a, np.array([centre[0], centre[1], 1.0]))


def _inside(shape: ObjectShape, p: Array, tol: float) -> bool:
    if isinstance(shape, PolygonShape):
        return bool(np.all(((p - shape.vertices) * shape.normals).sum(1) <= tol))
    assert isinstance(shape, EllipseShape)
    return (p[0] / shape.a) ** 2 + (p[1] / shape.b) ** 2 <= 1.0 + tol / shape.radius()


def _fmt(p) -> str:
    return "(" + ", ".join(f"{float(x):.6g}" for x in p) + ")"


def resolve_pressure(
    spec: PressureSpec | None, shape: ObjectShape, *, file: str | None = None
) -> SupportPressure:
    """Validate ``spec`` on ``shape`` and resolve it; raises :class:`ScenarioError`."""
    if spec is None:
        return uniform(shape)
    if not isinstance(spec, PressureSpec):  # a sweep set it to a number
        raise ScenarioError(f"cannot vary '{_KEY}'", file=file, key="sweep.parameter")
    if spec.kind == "uniform":
        return uniform(shape)
    size = shape.radius()
    tol = CENTRE_TOLERANCE * size
    if spec.kind == "linear":
        if not isinstance(shape, PolygonShape):
            raise ScenarioError(
                "a linear pressure (shifted centre of mass) is modelled on polygons only: the "
                "analytic ellipse kernels assume the centre of mass at the ellipse's centre",
                file=file,
                key=f"{_KEY}.kind",
            )
        g = np.asarray(spec.gradient, dtype=float)
        rho = 1.0 + shape.vertices @ g
        k = int(np.argmin(rho))
        if rho[k] <= 0.0:
            raise ScenarioError(
                f"the pressure 1 + g.p is {rho[k]:.6g} at vertex {k} {_fmt(shape.vertices[k])} m "
                "(body frame): it must stay > 0 on the object",
                file=file,
                key=f"{_KEY}.gradient",
            )
        com, eta2 = linear_moments(shape, g)
        return SupportPressure("linear", com, eta2, g)
    if spec.kind != "points":
        raise ScenarioError(f"unknown pressure kind {spec.kind!r}", file=file, key=f"{_KEY}.kind")
    pts = np.asarray(spec.points, dtype=float)
    n = len(pts)
    if n < 3:
        raise ScenarioError(f"needs at least 3 support points, got {n}", file=file, key=f"{_KEY}.points")
    for i, p in enumerate(pts):
        if not _inside(shape, p, tol):
            raise ScenarioError(
                f"support point {_fmt(p)} m is outside the object (body frame: area centroid at 0)",
                file=file,
                key=f"{_KEY}.points[{i}]",
            )
    # collinear: the smaller principal spread of the points vanishes
    rel = pts - pts.mean(0)
    spread = np.linalg.eigvalsh(rel.T @ rel / n)
    if math.sqrt(max(spread[0], 0.0)) <= 1e-9 * size:
        raise ScenarioError(
            "the support points are collinear: they cannot carry the object (it would tip over)",
            file=file,
            key=f"{_KEY}.points",
        )
    centre = np.zeros(2)  # the mass stays uniform: centre of mass at the area centroid
    if spec.weights is None:
        if n == 3:
            w = tripod_weights(pts, centre)
            if np.any(w <= 1e-12):
                k = int(np.argmin(w))
                where = "outside" if w[k] < -1e-12 else "on the edge of"
                raise ScenarioError(
                    f"the centre of mass (0, 0) is {where} the triangle of the 3 support points: "
                    f"statics gives point {k} the load fraction {w[k]:.6g}, and a support can only push "
                    "(the object would tip over)",
                    file=file,
                    key=f"{_KEY}.points",
                )
        else:
            w = np.full(n, 1.0 / n)
            c = w @ pts
            if np.hypot(*c) > tol:
                raise ScenarioError(
                    f"the loads of {n} > 3 support points are statically indeterminate; equal loads "
                    f"are centred at {_fmt(c)} m, not on the centre of mass (0, 0): give weights",
                    file=file,
                    key=f"{_KEY}.weights",
                )
    else:
        w = np.asarray(spec.weights, dtype=float)
        if len(w) != n:
            raise ScenarioError(
                f"needs one weight per support point: {len(w)} weights for {n} points",
                file=file,
                key=f"{_KEY}.weights",
            )
        for i, wi in enumerate(w):
            if not wi > 0.0:
                raise ScenarioError(f"must be > 0, got {wi:g}", file=file, key=f"{_KEY}.weights[{i}]")
        w = w / w.sum()
        c = w @ pts
        off = float(np.hypot(*c))
        if off > tol:
            raise ScenarioError(
                f"the loads are centred at {_fmt(c)} m, {off:.3g} m off the centre of mass (0, 0) "
                f"(tolerance {tol:.3g} m): a resting object's centre of pressure is its centre of mass",
                file=file,
                key=f"{_KEY}.weights",
            )
    return SupportPressure(
        "points",
        np.zeros(2),
        float(shape.gyration_sq),
        np.zeros(2),
        np.ascontiguousarray(pts),
        np.ascontiguousarray(w),
        TORSION_RADIUS * size if spec.torsion_radius is None else float(spec.torsion_radius),
    )


def scenario_pressure(scenario, shape: ObjectShape | None = None) -> SupportPressure:
    """The resolved pressure of a scenario (``shape`` defaults to its object's)."""
    if shape is None:
        shape = make_object(scenario.object, file=scenario.source)
    return resolve_pressure(getattr(scenario.plane, "pressure", None), shape, file=scenario.source)


def validate_pressure(scenario) -> None:
    """Check a scenario's ``[plane.pressure]`` on its object; raise :class:`ScenarioError`."""
    spec = getattr(scenario.plane, "pressure", None)
    if spec is None or (isinstance(spec, PressureSpec) and spec.kind == "uniform"):
        return
    scenario_pressure(scenario)
