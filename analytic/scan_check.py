"""Does the sensing scan find every root? A check against a 10x denser scan.

For generated polygon draws (the Table 1 generators, polygon rows), the first sensed
contact u(s0, T/2) of the true push is solved for s0 by :func:`sensing.sense_model` with
the scan grid up to the vertices (the default) and with the earlier grid (cell midpoints
only), and u(s0, T/2) - u_1 is scanned on a grid ``factor`` times denser (up to the
vertices). A dense bracket with a sign change whose Brent root fits the contact (within
the sensing tolerance, the test :func:`sensing.sense_model` applies to its roots) and that
holds no root of a scan is a root that scan missed.

``python -m pushpose.analytic.scan_check --draws 200 --out reports/sensing-scan/results.json``
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
from scipy import optimize

from pushpose.analytic.batch import push_many
from pushpose.analytic.generators import draw_scenario, rng_for
from pushpose.analytic.model import PushModel, build_model
from pushpose.analytic.sensing import DEFAULT_TOLERANCE_DEG, scan_grid, sense_model
from pushpose.analytic.solve import solve_push
from pushpose.atomic import atomic_write_text

__all__ = ["check_draw", "dense_roots", "main"]

#: The Table 1 rows with polygon objects (only polygons have vertices).
ROWS = ("ellipse-polygon", "polygon-friction")
#: A dense root is found by a scan when one of the scan's roots is this close, m (far below
#: the dense grid's spacing; Brent roots of the same contact differ by ~1e-10 m, the
#: integration tolerance over the slope of u(s0)).
MATCH_M = 1e-6


def dense_roots(model: PushModel, t1: float, u1: float, per_metre: float, tolerance: float) -> list[float]:
    """Roots s0 (m) of u(s0, t1) = u1 from sign changes on the scan grid of ``per_metre``
    (up to the vertices), each refined by Brent's method and kept when its residual is
    within ``tolerance`` (rad)."""
    s, piece = scan_grid(model, per_metre)
    grid = np.array([0.0, t1])
    r = push_many(model, s, grid).u[:, 1] - u1

    def residual(x: float) -> float:
        v = push_many(model, np.array([x]), grid, threads=1).u[0, 1] - u1
        return float(v) if math.isfinite(v) else math.nan

    out = []
    for i in range(len(s) - 1):
        if piece[i] != piece[i + 1] or not (np.isfinite(r[i]) and np.isfinite(r[i + 1])):
            continue
        if np.sign(r[i]) == np.sign(r[i + 1]):
            continue
        try:
            x = optimize.brentq(residual, s[i], s[i + 1], xtol=1e-13, rtol=1e-13, maxiter=100)
        except (ValueError, RuntimeError):
            continue
        res = residual(x)
        if math.isfinite(res) and abs(res) <= tolerance:
            out.append(float(x))
    return out


def check_draw(row: str, seed: int, index: int, factor: float = 10.0, per_metre: float = 400.0) -> dict:
    """Roots of one draw: found by the scan up to the vertices (``after``), by the earlier
    grid (``before``) and by the ``factor`` times denser scan, with the dense roots each
    scan missed (no root of the scan within MATCH_M)."""
    sc = draw_scenario(row, rng_for(seed, row, index))
    model = build_model(sc)
    T = sc.duration
    sol = solve_push(model, t_grid=np.array([0.0, T / 2, T]))
    contacts = [(T / 2, float(sol.Y[1, 6])), (T, float(sol.Y[2, 6]))]
    tol = math.radians(DEFAULT_TOLERANCE_DEG)
    after = sense_model(model, contacts, tolerance=tol, per_metre=per_metre).roots
    before = sense_model(model, contacts, tolerance=tol, per_metre=per_metre, scan_to_vertices=False).roots
    dense = dense_roots(model, contacts[0][0], contacts[0][1], factor * per_metre, tol)

    def missed(found: tuple[float, ...]) -> list[float]:
        return [x for x in dense if not any(abs(x - f) <= MATCH_M for f in found)]

    # where the earlier grid's misses lie: beyond an edge's first or last cell midpoint
    # (next to a vertex), or between midpoints (where pushes start losing contact)
    mids, piece = scan_grid(model, per_metre, to_vertices=False)
    shape_s = model.shape.S if hasattr(model.shape, "S") else None

    def next_to_vertex(x: float) -> bool:
        if shape_s is None:
            return False
        k = int(np.searchsorted(shape_s, x, side="right") - 1)
        pts = mids[piece == k]
        return bool(x < pts.min() or x > pts.max())

    return {
        "row": row,
        "index": index,
        "s0": sc.start.s0,
        "dense_roots": dense,
        "roots_before": list(before),
        "roots_after": list(after),
        "missed_before": missed(before),
        "missed_before_next_to_vertex": [x for x in missed(before) if next_to_vertex(x)],
        "missed_after": missed(after),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=200, help="draws in all, shared by the rows")
    ap.add_argument("--rows", nargs="+", default=list(ROWS), choices=ROWS, help="generator rows")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--factor", type=float, default=10.0, help="density of the check scan")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    records = []
    for i in range(args.draws):
        row = args.rows[i % len(args.rows)]
        records.append(check_draw(row, args.seed, i // len(args.rows), args.factor))
        print(
            f"{i + 1}/{args.draws} {row} {records[-1]['index']}: dense {len(records[-1]['dense_roots'])}, "
            f"missed before {len(records[-1]['missed_before'])}, after {len(records[-1]['missed_after'])}",
            flush=True,
        )
    totals = {
        "draws": len(records),
        "dense_roots": sum(len(r["dense_roots"]) for r in records),
        "missed_before": sum(len(r["missed_before"]) for r in records),
        "missed_before_next_to_vertex": sum(len(r["missed_before_next_to_vertex"]) for r in records),
        "missed_after": sum(len(r["missed_after"]) for r in records),
        "draws_missing_before": sum(1 for r in records if r["missed_before"]),
        "draws_missing_after": sum(1 for r in records if r["missed_after"]),
    }
    payload = {
        "seed": args.seed,
        "factor": args.factor,
        "rows": list(ROWS),
        "totals": totals,
        "draws": records,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out, json.dumps(payload, indent=1) + "\n")
    print(json.dumps(totals))
    return 0


if __name__ == "__main__":
    sys.exit(main())
