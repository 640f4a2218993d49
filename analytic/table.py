"""The precompiled sensing table, the paper's proposal for future work.

For a fixed object, finger, plane, motion and sensed initial contact u0, u(s0, t) is
tabulated once on a fine s0 grid (per polygon edge, vertices excluded, or around the
ellipse) and a fine time grid, and cached on disk under a hash of everything it depends
on. A query reads u at the sensed times by cubic interpolation in t, brackets the roots of
the first contact in the table, refines them on a local cubic interpolant in s0, and checks
every candidate with one direct push, so the table answers with the direct method's
candidates at a fraction of its cost.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from pushpose.analytic.batch import push_many
from pushpose.analytic.model import PushModel, build_model
from pushpose.analytic.sensing import SenseResult, check_contacts, scan_grid, sense_model
from pushpose.atomic import atomic_write_bytes
from pushpose.fingerprint import cache_root, fingerprint
from pushpose.scenario import Scenario

__all__ = ["SenseTable", "cache_dir", "sense_with_table", "table_for"]

TABLE_FORMAT = 1


def cache_dir() -> Path:
    """Where tables are cached: $PUSHPOSE_CACHE, else ~/.cache/pushpose, then /tables."""
    return cache_root() / "tables"


@dataclass(frozen=True, eq=False)
class SenseTable:
    """u(s0, t): ``s0`` (n,) m, ``piece`` (n,) edge index, ``t`` (m,) s, ``u`` (n, m) internal
    units (NaN once contact is lost); ``perimeter`` of the object, m; ``key`` the hash of
    what it was built from."""

    key: str
    s0: np.ndarray
    piece: np.ndarray
    t: np.ndarray
    u: np.ndarray
    perimeter: float

    def lookup(self, times: np.ndarray) -> np.ndarray:
        """u at ``times`` (k,) for every s0: (n, k), cubic in t (NaN where contact is lost)."""
        times = np.asarray(times, dtype=float)
        j = np.clip(np.searchsorted(self.t, times) - 2, 0, len(self.t) - 4)
        out = np.empty((len(self.s0), len(times)))
        for c, (tq, j0) in enumerate(zip(times, j, strict=True)):
            ts = self.t[j0 : j0 + 4]
            us = self.u[:, j0 : j0 + 4]
            # Lagrange cubic through four neighbouring times
            w = np.ones(4)
            for a in range(4):
                for b in range(4):
                    if a != b:
                        w[a] *= (tq - ts[b]) / (ts[a] - ts[b])
            out[:, c] = us @ w
        return out

    def interpolant(self, t1: float, target: float):
        """A callable s0 -> u(s0, t1) - target on the table (cubic splines per piece)."""
        col = self.lookup(np.array([t1]))[:, 0] - target
        splines = {}
        for k in np.unique(self.piece):
            sel = self.piece == k
            xs, ys = self.s0[sel], col[sel]
            ok = np.isfinite(ys)
            if ok.sum() >= 4:
                splines[int(k)] = (xs[0], xs[-1], CubicSpline(xs[ok], ys[ok]))
        perimeter = self.perimeter

        def f(s0: float) -> float:
            s = s0 % perimeter
            for lo, hi, sp in splines.values():
                if lo <= s <= hi:
                    return float(sp(s))
            # between the last scan point of a piece and its vertex: nearest piece
            best = min(splines.values(), key=lambda v: min(abs(s - v[0]), abs(s - v[1])))
            return float(best[2](s))

        return f

    def to_bytes(self) -> bytes:
        buf = io.BytesIO()
        np.savez_compressed(
            buf, key=self.key, s0=self.s0, piece=self.piece, t=self.t, u=self.u, perimeter=self.perimeter
        )
        return buf.getvalue()

    @classmethod
    def from_file(cls, path: Path) -> SenseTable:
        with np.load(path) as z:
            return cls(str(z["key"]), z["s0"], z["piece"], z["t"], z["u"], float(z["perimeter"]))


def table_key(model: PushModel, per_metre: float, dt: float, settings: dict) -> str:
    """The fingerprint (:func:`pushpose.fingerprint.fingerprint`: the package's source hash
    included) of everything a table depends on (the start s0 is not among them)."""
    sc: Scenario = model.scenario
    payload = {
        "format": TABLE_FORMAT,
        "object": asdict(sc.object),
        "finger": asdict(sc.finger),
        "plane": asdict(sc.plane),
        "plane_mu_g_over_area": float(model.arrays.mug_over_area),
        "contact": asdict(sc.contact),
        "motion": [asdict(m) for m in sc.motion],
        "u0": float(model.y0[6]),
        "per_metre": per_metre,
        "dt": dt,
        "settings": settings,
    }
    return fingerprint("sense-table", **payload)


def table_for(
    model: PushModel,
    *,
    per_metre: float = 3000.0,
    dt: float = 0.002,
    settings: dict | None = None,
    cache: bool = True,
) -> SenseTable:
    """The table for ``model``: from the disk cache, or built (and cached)."""
    settings = dict(settings or {})
    key = table_key(model, per_metre, dt, settings)
    path = cache_dir() / f"{key}.npz"
    if cache and path.exists():
        try:
            table = SenseTable.from_file(path)
            if table.key == key:
                return table
        except (OSError, ValueError, KeyError):
            pass
    s0, piece = scan_grid(model, per_metre)
    n_t = max(4, round(model.scenario.duration / dt))
    t = np.linspace(0.0, model.scenario.duration, n_t + 1)
    batch = push_many(model, s0, t, **settings)
    table = SenseTable(key, s0, piece, t, batch.u, model.shape.perimeter)
    if cache:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, table.to_bytes())
    return table


def sense_with_table(
    scenario: Scenario,
    contacts: Sequence[tuple[float, float]],
    *,
    tolerance: float | None = None,
    table: SenseTable | None = None,
    settings: dict | None = None,
) -> SenseResult:
    """:func:`pushpose.analytic.sensing.sense`, answered from the (cached) table."""
    model = build_model(scenario)
    check_contacts(model, contacts, source=scenario.source)
    internal = [(float(t), float(model.finger.u_internal(u))) for t, u in contacts]
    tol = None if tolerance is None else float(model.finger.u_internal(tolerance))
    table = table or table_for(model, settings=settings)
    return sense_model(model, internal, tolerance=tol, settings=settings, table=table)
