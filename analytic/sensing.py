"""Pose from pushing: every initial contact s0 consistent with contacts felt on the finger.

Given the object, finger and motion, the sensed initial contact u0 and later contacts
(t_i, u_i), find all s0 with u(s0, t_1) = u_1 over the whole boundary and keep those whose
later contacts agree within a noise tolerance (the paper's section 3).

Root finding: the paper ran Newton from 10 guesses per ellipse and 3 per polygon edge. Here
u(s0, t_1) is scanned on a dense grid of s0 (never across a polygon vertex, where the
initial pose jumps; each edge's grid reaches to within ``VERTEX_GAP`` of its length from
both vertices, so a root between the last interior point and a vertex is bracketed too),
every sign change of u(s0, t_1) - u_1 is bracketed, and brackets are refined by Brent's
method on direct pushes. Grazing roots (a local extremum of the
residual that touches zero without a sign change) are found by minimising |residual|
around scan minima below the tolerance. A Newton solver from the paper's guesses converges
only to roots of the same function, each of which has a sign change or a grazing minimum
that the scan resolves once the grid is finer than the spacing of the roots.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from pushpose.analytic.batch import push_many
from pushpose.analytic.model import PushModel, build_model
from pushpose.errors import ScenarioError
from pushpose.geometry import PolygonShape
from pushpose.scenario import Scenario

__all__ = [
    "Candidate",
    "SenseResult",
    "check_contacts",
    "merge_symmetric",
    "pose_distance",
    "same_pose",
    "scan_grid",
    "sense",
    "sense_model",
]

#: Default noise tolerance on sensed contacts: deg (disc, ellipse fingers) or m (line).
DEFAULT_TOLERANCE_DEG = 0.05
DEFAULT_TOLERANCE_M = 1e-4


@dataclass(frozen=True)
class Candidate:
    """A consistent initial pose: ``s0`` (m), pose ``x, y`` (m) and ``theta`` (deg), and the
    residuals (u_model - u_sensed) at each sensed contact (deg, or m for a line), with
    ``residual`` their largest magnitude."""

    s0: float
    x: float
    y: float
    theta: float
    residuals: tuple[float, ...]

    @property
    def residual(self) -> float:
        return float(max(abs(r) for r in self.residuals))

    def as_dict(self) -> dict[str, float]:
        return {"s0": self.s0, "x": self.x, "y": self.y, "theta": self.theta, "residual": self.residual}


@dataclass(frozen=True)
class SenseResult:
    """``status``: ``unique``, ``ambiguous`` or ``none``; ``candidates`` best first; ``roots``
    every root of the first contact before filtering (s0, m)."""

    status: str
    candidates: tuple[Candidate, ...]
    roots: tuple[float, ...] = ()
    tolerance: float = 0.0
    pushes: int = 0
    info: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"status": self.status, "candidates": [c.as_dict() for c in self.candidates]}


#: A polygon edge's scan reaches this fraction of the edge's length from each vertex (the
#: initial pose is undefined on the vertex itself).
VERTEX_GAP = 1e-6

#: Two poses are "the same" when their centroids are within this distance (m) ...
POSE_TOLERANCE_M = 5e-4
#: ... and their orientations within this angle (deg), up to the shape's symmetry.
POSE_TOLERANCE_DEG = 0.5


def pose_distance(
    a: Candidate | tuple[float, float, float], b: Candidate | tuple[float, float, float], symmetry: int
) -> tuple[float, float]:
    """(centroid distance m, orientation difference deg modulo 360/symmetry) of two poses."""
    ax, ay, at = (a.x, a.y, a.theta) if isinstance(a, Candidate) else a
    bx, by, bt = (b.x, b.y, b.theta) if isinstance(b, Candidate) else b
    period = 360.0 / symmetry
    d = (at - bt) % period
    return math.hypot(ax - bx, ay - by), min(d, period - d)


def same_pose(a: Candidate, b: Candidate, model: PushModel) -> bool:
    """Whether two poses put the object on (nearly) the same region of the plane: centroids
    within POSE_TOLERANCE_M and orientations within POSE_TOLERANCE_DEG up to the shape's
    rotational symmetry (an ellipse turned by 180 deg is the same ellipse)."""
    dist, ang = pose_distance(a, b, model.shape.symmetry_order())
    return dist <= POSE_TOLERANCE_M and ang <= POSE_TOLERANCE_DEG


def merge_symmetric(candidates: Sequence[Candidate], model: PushModel) -> list[Candidate]:
    """Best first, one candidate per distinct pose (see :func:`same_pose`)."""
    out: list[Candidate] = []
    for c in sorted(candidates, key=lambda c: c.residual):
        if not any(same_pose(c, o, model) for o in out):
            out.append(c)
    return out


def scan_grid(
    model: PushModel, per_metre: float = 400.0, *, to_vertices: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Scan points s0 (n,) m and their piece index (n,): per polygon edge or around the
    ellipse; about ``per_metre`` points per metre of boundary (at least 24 a piece). On a
    polygon edge the points are midpoints of equal cells plus, with ``to_vertices``, one
    point ``VERTEX_GAP`` of the edge's length from each vertex, so that the scan brackets
    roots up to the vertices (``to_vertices=False`` is the earlier grid, without them)."""
    shape = model.shape
    if isinstance(shape, PolygonShape):
        pts, piece = [], []
        for k in range(len(shape.vertices)):
            a, b = shape.S[k], shape.S[k + 1]
            n = max(24, math.ceil((b - a) * per_metre))
            # interior points only: the pose is undefined on the vertex itself
            x = a + (b - a) * (np.arange(n) + 0.5) / n
            if to_vertices:
                gap = VERTEX_GAP * (b - a)
                x = np.concatenate([[a + gap], x, [b - gap]])
            pts.append(x)
            piece.append(np.full(len(x), k))
        return np.concatenate(pts), np.concatenate(piece)
    n = max(48, math.ceil(shape.perimeter * per_metre))
    return shape.perimeter * np.arange(n) / n, np.zeros(n, dtype=int)


def check_contacts(
    model: PushModel, contacts: Sequence[tuple[float, float]], *, source: str | None = None
) -> None:
    """Refuse contacts out of time order, outside the push, or not finite (ScenarioError)."""
    if not contacts:
        raise ScenarioError("give at least one contact T:U after the start", file=source, key="--contact")
    duration = model.scenario.duration
    last = 0.0
    for i, (t, u) in enumerate(contacts):
        if not (math.isfinite(t) and math.isfinite(u)):
            raise ScenarioError(f"contact {i + 1} ({t}:{u}) is not finite", file=source, key="--contact")
        if not 0.0 < t <= duration * (1 + 1e-12):
            raise ScenarioError(
                f"contact {i + 1} at t = {t} s is outside the push (0, {duration:g}] s",
                file=source,
                key="--contact",
            )
        if t <= last:
            raise ScenarioError(
                f"contact {i + 1} at t = {t} s is out of time order", file=source, key="--contact"
            )
        last = t
        if model.finger.kind == "line" and not abs(u) < model.finger.length / 2:
            raise ScenarioError(
                f"contact {i + 1}: u = {u} m is off the line finger "
                f"(half-length {model.finger.length / 2:g} m)",
                file=source,
                key="--contact",
            )


class _Pusher:
    """Evaluates u(s0, t_i) - u_i for one s0 at a time (direct pushes), counting them."""

    def __init__(self, model: PushModel, times: np.ndarray, targets: np.ndarray, settings: dict):
        self.model = model
        self.grid = np.concatenate([[0.0], times])
        self.targets = targets
        self.settings = settings
        self.count = 0

    def residuals(self, s0: float) -> np.ndarray:
        res = push_many(self.model, np.array([s0]), self.grid, threads=1, **self.settings)
        self.count += 1
        return res.u[0, 1:] - self.targets

    def first(self, s0: float) -> float:
        r = self.residuals(s0)[0]
        return float(r) if math.isfinite(r) else math.nan


def _check_reachable(model, times, targets, u_scan, tolerance) -> None:
    """Refuse a sensed u that no initial pose reaches at its time (ScenarioError)."""
    for i, (t, u) in enumerate(zip(times, targets, strict=True)):
        col = u_scan[:, i]
        col = col[np.isfinite(col)]
        ext = model.finger.u_external
        if col.size == 0:
            raise ScenarioError(
                f"contact {i + 1} at t = {t:g} s is impossible: every push has lost contact by then",
                file=model.scenario.source,
                key="--contact",
            )
        lo, hi = col.min(), col.max()
        # the scan samples u(s0, t) only at its grid: allow for the largest step between
        # neighbouring scan points, so a sharp peak between them is not called impossible
        steps = np.abs(np.diff(u_scan[:, i]))
        margin = tolerance + (float(np.nanmax(steps)) if np.isfinite(steps).any() else 0.0)
        if not lo - margin <= u <= hi + margin:
            raise ScenarioError(
                f"contact {i + 1}: u = {float(ext(u)):.6g} at t = {t:g} s is impossible: "
                "pushes from u0 reach "
                f"only [{float(ext(lo)):.6g}, {float(ext(hi)):.6g}] then",
                file=model.scenario.source,
                key="--contact",
            )


#: Bisections that locate where pushes start losing contact before the first sensed time.
LOSS_BISECTIONS = 30


def _roots_to_contact_loss(s_grid, piece, r1, wrap, perimeter, residual_fn) -> list[float]:
    """Roots between a scan point whose push keeps contact until t_1 and a neighbour whose
    push has lost it (residual NaN), where the scan sees no sign change: the boundary of
    contact is approached by bisection, and the first point still in contact whose residual
    has the other sign brackets a root with the scan point (Brent's method)."""
    out: list[float] = []
    n = len(r1)
    finite = np.isfinite(r1)
    pairs = [(i, i + 1) for i in range(n - 1) if piece[i] == piece[i + 1] and finite[i] != finite[i + 1]]
    if wrap and finite[-1] != finite[0]:
        pairs.append((n - 1, 0))

    def resid(x: float) -> float:
        return residual_fn(x % perimeter)

    for i, j in pairs:
        a, b = s_grid[i], s_grid[j] + (perimeter if j < i else 0.0)
        lo, hi = (a, b) if finite[i] else (b, a)  # lo in contact, hi not
        r_lo = r1[i] if finite[i] else r1[j]
        start = lo
        other = None
        for _ in range(LOSS_BISECTIONS):
            mid = 0.5 * (lo + hi)
            rm = resid(mid)
            if math.isfinite(rm):
                lo = mid
                if np.sign(rm) != np.sign(r_lo):
                    other = mid
                    break
            else:
                hi = mid
        if other is None:
            continue
        x0, x1 = min(start, other), max(start, other)
        try:
            out.append(float(optimize.brentq(resid, x0, x1, xtol=1e-13, rtol=1e-13, maxiter=100)) % perimeter)
        except (ValueError, RuntimeError):
            continue
    return out


def _find_roots(s_grid, piece, r1, wrap, perimeter, residual_fn, tolerance, to_loss=True) -> list[float]:
    """Roots of residual_fn from a scan (s_grid, piece, r1 = residual on the grid): sign
    changes, with ``to_loss`` sign changes up to where pushes lose contact, and folds."""
    roots: list[float] = (
        _roots_to_contact_loss(s_grid, piece, r1, wrap, perimeter, residual_fn) if to_loss else []
    )
    same_piece = piece[1:] == piece[:-1]
    finite = np.isfinite(r1)
    idx = np.flatnonzero(same_piece & finite[:-1] & finite[1:] & (np.sign(r1[:-1]) != np.sign(r1[1:])))
    pairs = [(i, i + 1) for i in idx]
    if wrap and finite[-1] and finite[0] and np.sign(r1[-1]) != np.sign(r1[0]):
        pairs.append((len(r1) - 1, 0))
    for i, j in pairs:
        if r1[i] == 0.0:
            roots.append(float(s_grid[i]))
            continue
        a, b = s_grid[i], s_grid[j] + (perimeter if j < i else 0.0)
        try:
            roots.append(
                float(optimize.brentq(residual_fn, a, b, xtol=1e-13, rtol=1e-13, maxiter=100)) % perimeter
            )
        except (ValueError, RuntimeError):
            continue
    # folds: at a local minimum of |r1| without a sign change, u(s0, t1) may turn back
    # between scan points, hiding a pair of roots (or grazing zero). Find the true local
    # extremum of r1 there; if it crosses zero, bracket both roots; if it comes within the
    # tolerance, keep it as a grazing root.
    absr = np.abs(r1)
    for i in range(1, len(r1) - 1):
        if not (same_piece[i - 1] and same_piece[i] and finite[i - 1] and finite[i] and finite[i + 1]):
            continue
        if not (absr[i] <= absr[i - 1] and absr[i] <= absr[i + 1]):
            continue
        if absr[i - 1] <= tolerance and absr[i + 1] <= tolerance:
            continue  # inside a band consistent with the first contact: see _bands
        if not np.sign(r1[i - 1]) == np.sign(r1[i]) == np.sign(r1[i + 1]):
            continue
        dip = max(absr[i - 1] - absr[i], absr[i + 1] - absr[i])
        if absr[i] > max(3 * tolerance, 0.5 * dip):
            continue
        sgn = float(np.sign(r1[i]))

        def signed(x: float, sgn: float = sgn) -> float:
            r = residual_fn(x)
            return sgn * r if math.isfinite(r) else 1e9

        lo, hi = s_grid[i - 1], s_grid[i + 1]
        res = optimize.minimize_scalar(signed, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
        if not res.success:
            continue
        if res.fun < 0.0:  # crossed: two roots around the extremum
            for a, b in ((lo, res.x), (res.x, hi)):
                try:
                    roots.append(
                        float(optimize.brentq(residual_fn, a, b, xtol=1e-13, rtol=1e-13, maxiter=100))
                    )
                except (ValueError, RuntimeError):
                    continue
        elif res.fun < tolerance:
            roots.append(float(res.x))
    return roots


def _bands(s_grid, piece, u_scan, targets, tolerance, residuals_fn) -> list[float]:
    """Starts inside bands of s0 where the first contact barely changes (|r1| <= tolerance at
    three or more neighbouring scan points, for example a push that hardly turns the object).
    Every s0 there fits the first contact, so the later contacts decide: in each band, the
    minimum of the largest residual over all contacts, ``residuals_fn(s0) -> (k,)`` (direct
    pushes, or the table's interpolants)."""
    r = u_scan - targets[None, :]
    inside = np.isfinite(r[:, 0]) & (np.abs(r[:, 0]) <= tolerance)
    out: list[float] = []
    i = 0
    n = len(s_grid)
    while i < n:
        if not inside[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and inside[j + 1] and piece[j + 1] == piece[i]:
            j += 1
        if j - i >= 2:
            worst = np.nanmax(np.abs(r[i : j + 1]), axis=1)
            k = i + int(np.nanargmin(worst))
            lo, hi = s_grid[max(k - 1, i)], s_grid[min(k + 1, j)]

            def objective(x: float) -> float:
                res = residuals_fn(x)
                return float(np.max(np.abs(res))) if np.all(np.isfinite(res)) else 1e9

            best = optimize.minimize_scalar(
                objective, bounds=(lo, hi), method="bounded", options={"xatol": 1e-10}
            )
            if best.success and best.fun <= tolerance:
                out.append(float(best.x))
        i = j + 1
    return out


def sense_model(
    model: PushModel,
    contacts: Sequence[tuple[float, float]],
    *,
    tolerance: float | None = None,
    per_metre: float = 400.0,
    settings: dict | None = None,
    table=None,
    scan_to_vertices: bool = True,
) -> SenseResult:
    """Sense the initial pose for ``model`` (whose start.u0 is the sensed u0).

    ``contacts``: (t_i, u_i) in s and internal finger units (rad, or m for a line).
    ``tolerance`` (same units) decides consistency. With a
    :class:`pushpose.analytic.table.SenseTable`, the scan and the root refinement use the
    table's interpolant instead of pushes; every candidate is then checked by a direct push.
    ``scan_to_vertices``: the scan brackets roots up to each vertex (:func:`scan_grid`'s
    ``to_vertices``) and up to where pushes lose contact before t_1; False is the earlier
    scan (cell midpoints, sign changes between finite points only), kept to measure what it
    missed.
    """
    settings = dict(settings or {})
    times = np.array([c[0] for c in contacts], dtype=float)
    targets = np.array([c[1] for c in contacts], dtype=float)
    if tolerance is None:
        tolerance = (
            DEFAULT_TOLERANCE_M if model.finger.kind == "line" else math.radians(DEFAULT_TOLERANCE_DEG)
        )
    pusher = _Pusher(model, times, targets, settings)
    if table is None:
        s_grid, piece = scan_grid(model, per_metre, to_vertices=scan_to_vertices)
        u_scan = push_many(model, s_grid, np.concatenate([[0.0], times]), **settings).u[:, 1:]
        pusher.count += len(s_grid)
        residual_fn = pusher.first
        residuals_fn = pusher.residuals
    else:
        s_grid, piece = table.s0, table.piece
        u_scan = table.lookup(times)
        residual_fn = table.interpolant(times[0], targets[0])
        per_time = [table.interpolant(t, u) for t, u in zip(times, targets, strict=True)]

        def residuals_fn(x: float) -> np.ndarray:
            return np.array([f(x) for f in per_time])

    _check_reachable(model, times, targets, u_scan, tolerance)
    r1 = u_scan[:, 0] - targets[0]
    wrap = not isinstance(model.shape, PolygonShape)
    roots = _find_roots(
        s_grid, piece, r1, wrap, model.shape.perimeter, residual_fn, tolerance, to_loss=scan_to_vertices
    )
    roots += _bands(s_grid, piece, u_scan, targets, tolerance, residuals_fn)

    # a sign change across a jump of u(s0) (an unstable start that turns either way) is
    # not a root: keep only points where the first residual really vanishes, on a push
    kept = []
    candidates = []
    for s0 in sorted({round(r, 13) for r in roots}):
        resid = pusher.residuals(s0)
        if not (math.isfinite(resid[0]) and abs(resid[0]) <= tolerance):
            continue
        kept.append(s0)
        if np.all(np.isfinite(resid)) and np.max(np.abs(resid)) <= tolerance:
            m = build_model(model.scenario, s0=s0)
            x, y, th = m.pose0
            candidates.append(
                Candidate(
                    float(s0),
                    float(x),
                    float(y),
                    math.degrees(th),
                    tuple(float(model.finger.u_external(r)) for r in resid),
                )
            )
    candidates = merge_symmetric(candidates, model)
    status = "none" if not candidates else ("unique" if len(candidates) == 1 else "ambiguous")
    return SenseResult(
        status, tuple(candidates), tuple(kept), float(model.finger.u_external(tolerance)), pusher.count
    )


def sense(
    scenario: Scenario,
    contacts: Sequence[tuple[float, float]],
    *,
    tolerance: float | None = None,
    per_metre: float = 400.0,
    settings: dict | None = None,
) -> SenseResult:
    """Sense from a scenario with contacts (t_i, u_i) in file units (deg, or m for a line).

    ``start.s0`` is ignored; ``start.u0`` is the sensed initial contact; ``tolerance`` in
    file units (default 0.05 deg, or 0.1 mm for a line finger).
    """
    model = build_model(scenario)
    check_contacts(model, contacts, source=scenario.source)
    internal = [(float(t), float(model.finger.u_internal(u))) for t, u in contacts]
    tol = None if tolerance is None else float(model.finger.u_internal(tolerance))
    return sense_model(model, internal, tolerance=tol, per_metre=per_metre, settings=settings)
