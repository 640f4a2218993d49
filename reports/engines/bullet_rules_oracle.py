"""The support rules for Bullet's feet, judged by the oracle that isolates them.

Bullet on its feet agrees with the analytic model run on the same support points to
0.004-0.010 deg (``bullet_error_split.txt``), so a rule can be judged without Bullet: the
analytic model on the rule's points (``plane.pressure.kind = "points"``) against the
analytic model on the true support, max |du| over the non-sensitive samples (sensitivity
from :func:`pushpose.studies.compare.sensitivity`) of a bundled sweep (uniform-pressure
sweeps only: a points pressure must be centred on the body origin).

Run: .venv/bin/python reports/engines/bullet_rules_oracle.py SCENARIO.toml EVERY RULE [RULE ...]
RULE: gauss36, radonN (the backend's rules at support_points 36 and N), polar3x12, or a
midpoint split of each fan triangle from vertex 0 into 4 with a rule per sub-triangle
(3 corners, centre): d6x3+r7 (43 points), d6x3+d4 (42), d6x3+g3 (39), r7x4 (28),
d6,d6,r7,r7 (38), ...; d6: Dunavant degree 6 (12 points), d4: Dunavant degree 4 (6),
r7: Radon degree 5 (7), g3: 3-point Gauss degree 2, c1: the centroid.
Prints (worst, median, worst sample, count above 0.5 deg, samples) per rule.
"""

import itertools
import math

import numpy as np
from scipy.special import roots_jacobi

from pushpose.engines.bullet.support import _sub_triangles  # the feet's own sub-triangle walk

D6 = [
    (0.116786275726379, (0.501426509658179, 0.249286745170910, 0.249286745170910)),
    (0.050844906370207, (0.873821971016996, 0.063089014491502, 0.063089014491502)),
    (0.082851075618374, (0.053145049844817, 0.310352451033784, 0.636502499121399)),
]


def d6_bary():
    out = []
    for w, b in D6:
        for perm in sorted(set(itertools.permutations(b))):
            out.append((w, perm))
    return np.array([p for _, p in out]), np.array([w for w, _ in out])


def check_degree():
    bc, w = d6_bary()
    # reference triangle (0,0),(1,0),(0,1): int x^i y^j = i! j! / (i+j+2)!
    x, y = bc[:, 1], bc[:, 2]
    worst = 0
    for i in range(8):
        for j in range(8 - i):
            ex = math.factorial(i) * math.factorial(j) / math.factorial(i + j + 2)
            q = 0.5 * (w * x**i * y**j).sum()
            worst = max(worst, abs(q - ex) / ex)
            if abs(q - ex) / ex > 1e-9:
                print("deg", i + j, "fails", i, j, abs(q - ex) / ex)
    print(len(w), "pts sum", w.sum())


def fan_d6(shape):
    bc, wb = d6_bary()
    v = np.asarray(shape.vertices, float)
    pts, wts = [], []
    for a, b in zip(v, np.roll(v, -1, 0), strict=False):
        area = 0.5 * (a[0] * b[1] - a[1] * b[0])
        corners = np.array([np.zeros(2), a, b])
        pts.append(bc @ corners)
        wts.append(wb * area)
    p = np.vstack(pts)
    w = np.concatenate(wts)
    w = w / w.sum()
    return p - w @ p, w


def polar(shape, nr, nphi, stagger=False):
    x, wx = roots_jacobi(nr, 0.0, 1.0)  # weight (1+x)
    r = (1 + x) / 2
    wr = wx / wx.sum()
    pts, wts = [], []
    for k, (ri, wi) in enumerate(zip(r, wr, strict=False)):
        off = 0.5 * k if stagger else 0.0
        ph = (np.arange(nphi) + off) * 2 * math.pi / nphi
        pts.append(np.stack([shape.a * ri * np.cos(ph), shape.b * ri * np.sin(ph)], 1))
        wts.append(np.full(nphi, wi / nphi))
    return np.vstack(pts), np.concatenate(wts)


def fan_polar(shape, nr, nt):
    from numpy.polynomial.legendre import leggauss

    x, wx = roots_jacobi(nr, 0.0, 1.0)
    r = (1 + x) / 2
    wr = wx / wx.sum()
    t, wt = leggauss(nt)
    t = (1 + t) / 2
    wt = wt / wt.sum()
    v = np.asarray(shape.vertices, float)
    pts, wts = [], []
    for a, b in zip(v, np.roll(v, -1, 0), strict=False):
        area = 0.5 * (a[0] * b[1] - a[1] * b[0])
        for ri, wri in zip(r, wr, strict=False):
            for ti, wti in zip(t, wt, strict=False):
                pts.append(ri * ((1 - ti) * a + ti * b))
                wts.append(area * wri * wti)
    p = np.array(pts)
    w = np.array(wts)
    w = w / w.sum()
    return p - w @ p, w


def whole_tri(shape, k, rule="g3"):
    v = np.asarray(shape.vertices, float)
    if rule == "g3":
        bc = np.array([[2 / 3, 1 / 6, 1 / 6], [1 / 6, 2 / 3, 1 / 6], [1 / 6, 1 / 6, 2 / 3]])
        wb = np.ones(3) / 3
    elif rule == "c1":
        bc = np.array([[1 / 3, 1 / 3, 1 / 3]])
        wb = np.ones(1)
    else:
        bc, wb = d6_bary()
    pts, wts = [], []
    for m in range(1, len(v) - 1):
        a, b, c = v[0], v[m], v[m + 1]
        area = 0.5 * abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
        for corners in _sub_triangles(a, b, c, k):
            pts.append(bc @ corners)
            wts.append(wb * area / k**2)
    p = np.vstack(pts)
    w = np.concatenate(wts)
    w = w / w.sum()
    return p - w @ p, w


_a1 = (6 - math.sqrt(15)) / 21
_a2 = (6 + math.sqrt(15)) / 21
_w1 = (155 - math.sqrt(15)) / 1200
_w2 = (155 + math.sqrt(15)) / 1200
R7 = (
    np.array(
        [
            [1 / 3, 1 / 3, 1 / 3],
            [_a1, _a1, 1 - 2 * _a1],
            [_a1, 1 - 2 * _a1, _a1],
            [1 - 2 * _a1, _a1, _a1],
            [_a2, _a2, 1 - 2 * _a2],
            [_a2, 1 - 2 * _a2, _a2],
            [1 - 2 * _a2, _a2, _a2],
        ]
    ),
    np.array([9 / 40, _w1, _w1, _w1, _w2, _w2, _w2]),
)


def sub4(shape, rules):
    """Fan from vertex 0, each triangle split into 4 by midpoints; a rule per sub-triangle
    (corner 0, corner 1, corner 2, centre)."""
    v = np.asarray(shape.vertices, float)
    pts, wts = [], []
    for m in range(1, len(v) - 1):
        a, b, c = v[0], v[m], v[m + 1]
        ab, bc_, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        area = 0.5 * abs((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
        for tri, rule in zip([(a, ab, ca), (ab, b, bc_), (ca, bc_, c), (bc_, ca, ab)], rules, strict=False):
            bcs, wb = rule
            pts.append(bcs @ np.array(tri))
            wts.append(wb / wb.sum() * area / 4)
    p = np.vstack(pts)
    w = np.concatenate(wts)
    w = w / w.sum()
    return p - w @ p, w


D4 = (
    np.array(
        sorted(set(itertools.permutations((0.108103018168070, 0.445948490915965, 0.445948490915965))))
        + sorted(set(itertools.permutations((0.816847572980459, 0.091576213509771, 0.091576213509771))))
    ),
    np.array([0.223381589678011] * 3 + [0.109951743655322] * 3),
)
G3 = (np.array([[2 / 3, 1 / 6, 1 / 6], [1 / 6, 2 / 3, 1 / 6], [1 / 6, 1 / 6, 2 / 3]]), np.ones(3) / 3)
C1 = (np.array([[1 / 3, 1 / 3, 1 / 3]]), np.ones(1))


def rule_by_name(name):
    from pushpose.engines.bullet.support import bullet_support

    if name == "gauss36":
        return lambda o, p: bullet_support(o, p, 36, "gauss")
    if name.startswith("radon"):  # radonN: the backend's rule at support_points N
        n_req = int(name[5:])
        return lambda o, p: bullet_support(o, p, n_req, "radon")
    if name == "polar3x12":
        return lambda o, p: polar(o, 3, 12)
    parts = {"d6": d6_bary(), "d4": D4, "r7": R7, "g3": G3, "c1": C1}
    if "+" in name:
        corner, centre = name.split("+")
        rs = [parts[corner.split("x")[0]]] * 3 + [parts[centre]]
    elif name.endswith("x4"):
        rs = [parts[name[:-2]]] * 4
    else:
        rs = [parts[x] for x in name.split(",")]
    return lambda o, p: sub4(o, rs)


import dataclasses  # noqa: E402

from pushpose.geometry import make_object  # noqa: E402
from pushpose.pressure import scenario_pressure  # noqa: E402
from pushpose.registry import make_backend  # noqa: E402
from pushpose.scenario import PressureSpec, load_scenario  # noqa: E402
from pushpose.studies.compare import agreement, sensitivity  # noqa: E402

A = make_backend("analytic")


def base(path, every=1):
    rows = []
    for i, (v, sc) in enumerate(load_scenario(path).samples()):
        if i % every:
            rows.append((v, sc, None, True))
            continue
        rows.append((v, sc, A.run(sc).to_dataframe(), sensitivity(sc).sensitive))
    return rows


def with_points(sc, rule):
    obj = make_object(sc.object, file=sc.source)
    pr = scenario_pressure(sc, obj)
    pts, w = rule(obj, None if pr.kind == "uniform" else pr)
    spec = PressureSpec(kind="points", points=tuple(map(tuple, pts)), weights=tuple(w))
    return dataclasses.replace(sc, plane=dataclasses.replace(sc.plane, pressure=spec))


def evaluate(rows, rule):
    out = []
    for i, (_, sc, ref, sens) in enumerate(rows):
        if sens:
            continue
        d = A.run(with_points(sc, rule)).to_dataframe()
        out.append((agreement(ref, d)["u_max_deg"], i))
    u = np.array([o[0] for o in out])
    k = int(np.argmax(u))
    return float(u.max()), float(np.median(u)), out[k][1], int((u > 0.5).sum()), len(u)


if __name__ == "__main__":
    import sys

    path, every, *names = sys.argv[1:]
    rows = base(path, int(every))
    for name in names:
        w, m, k, above, n = evaluate(rows, rule_by_name(name))
        print(
            f"{path} every {every} {name}: worst {w:.3f} (sample {k}), median {m:.3f} deg, "
            f"{above} of {n} above 0.5"
        )
