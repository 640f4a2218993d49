"""The finger-wall point pairs Drake reports on a polygon push, row by row, against the
nearest feature of the rigid polygon.

For every output row (the step about to be taken): the number of finger-wall point pairs,
each pair's wall geometry name, depth (m) and the angle of its normal in the object frame
(deg); and the exact penetration of the finger's disc into the convex polygon (the signed
distance of the finger centre to the polygon: depth = r - distance, normal from the nearest
point), with the nearest feature (edge k or vertex k). A row with two pairs where the
polygon has one nearest feature is the union-of-boxes artefact (a box whose corner the
finger overlaps while its nearest feature is the neighbouring edge).

Run: .venv/bin/python reports/engines/drake-heldout/probe_pairs.py SCENARIO.toml SAMPLE
       T0 T1 [--set key=value ...]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from trace_push import _value, sample_scenario

import pushpose
from pushpose.engines.drake import backend as db
from pushpose.engines.support import engine_outline


def nearest_feature(outline: np.ndarray, c: np.ndarray) -> tuple[float, np.ndarray, str]:
    """Distance (m) of ``c`` (2,) outside the convex CCW ``outline`` (m, 2), the outward unit
    normal from the nearest point, and the feature ("edge k" or "vertex k")."""
    best = (math.inf, np.zeros(2), "")
    m = len(outline)
    for k in range(m):
        a, b = outline[k], outline[(k + 1) % m]
        e = b - a
        t = float(np.clip((c - a) @ e / (e @ e), 0.0, 1.0))
        p = a + t * e
        d = float(np.hypot(*(c - p)))
        if d < best[0]:
            feat = f"vertex {k}" if t == 0.0 else f"vertex {(k + 1) % m}" if t == 1.0 else f"edge {k}"
            best = (d, (c - p) / d, feat)
    return best


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario")
    ap.add_argument("sample", type=int)
    ap.add_argument("t0", type=float)
    ap.add_argument("t1", type=float)
    ap.add_argument("--set", action="append", default=[])
    a = ap.parse_args(argv)
    settings = {k: _value(v) for k, v in (s.split("=", 1) for s in a.set)}
    sc = sample_scenario(a.scenario, a.sample)
    sim = pushpose.make_backend("drake", **settings)
    full = sim.settings_for(sc)
    _, obj = db.model_for(sc, full)
    outline = engine_outline(obj)
    radius = float(sc.finger.radius)
    print(f"# {sc.name} sample {a.sample} settings {settings}; finger radius {radius} m")
    print("# t | exact: feature, depth m, normal deg | drake pairs: wall id, depth m, normal deg, |force| N")
    orig = db._PushRun.record

    def record(self, i, t, max_pen):
        orig(self, i, t, max_pen)
        if not (a.t0 <= t <= a.t1):
            return
        xv = self.st.qv()
        ox, oy, oth = db.get_pose(self.pm, xv)
        fq = self.pm.finger_q
        co, so = math.cos(oth), math.sin(oth)
        dx, dy = xv[fq] - ox, xv[fq + 1] - oy
        c = np.array([co * dx + so * dy, -so * dx + co * dy])
        dist, n, feat = nearest_feature(outline, c)
        res = self.st.contact_results()
        parts = []
        for k in range(res.num_point_pair_contacts()):
            info = res.point_pair_contact_info(k)
            pair = info.point_pair()
            fid = self.pm.finger_id
            if fid not in (pair.id_A, pair.id_B):
                continue
            wall = pair.id_B if pair.id_A == fid else pair.id_A
            if wall not in self.pm.wall_ids:
                continue
            nw = np.asarray(pair.nhat_BA_W)[:2]  # from B into A
            if pair.id_A != fid:  # B is the finger: turn it to point out of the wall
                nw = -nw
            nb = np.array([co * nw[0] + so * nw[1], -so * nw[0] + co * nw[1]])
            f = float(np.linalg.norm(np.asarray(info.contact_force())))
            ang = math.degrees(math.atan2(nb[1], nb[0]))
            parts.append(f"wall id {wall.get_value()} {pair.depth:.3e} {ang:9.4f} F={f:.4f}")
        print(
            f"{t:5.3f} | {feat:9s} {radius - dist:.3e} {math.degrees(math.atan2(n[1], n[0])):9.4f} | "
            + " ; ".join(parts)
        )

    db._PushRun.record = record
    sim.run(sc)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
