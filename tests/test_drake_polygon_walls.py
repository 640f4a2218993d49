"""The Drake backend's nearest-feature polygon wall (``walls = "tangent"``, the default).

Drake sums the point pairs of every wall box a finger overlaps; with one box per edge a
finger pressed ``delta`` into an edge within ``sqrt(2 r delta)`` of a vertex also overlaps the
neighbouring edge's box at the vertex (``reports/engines/drake-heldout/probe_pairs_*.txt``:
held-out 7-gon, a second pair carrying up to half the force with its normal 0.1 to 2.5 deg
off the edge's). The default gives Drake one box, on the polygon's feature nearest the finger.

Oracles:
* geometry: the box's nearest point to the finger centre is the polygon's, at the same
  distance, against a brute-force minimum over densely sampled boundary points (vertices
  included), for centres all around a triangle and a hexagon;
* in the built Drake model, the finger put ``delta`` into an edge near an obtuse vertex gives
  one point pair with the edge's normal and the exact depth (the per-edge boxes give two,
  the artefact this replaces), and around the vertex one pair along the vertex-to-centre
  direction, also as the box is moved from edge to vertex and back (its pose is cached).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pushpose.engines.drake.walls import nearest_wall

ROOT = Path(__file__).resolve().parents[1]
HEXAGON = np.array(
    [
        [0.05, 0.0],
        [0.025, 0.0433012701892],
        [-0.025, 0.0433012701892],
        [-0.05, 0.0],
        [-0.025, -0.0433012701892],
        [0.025, -0.0433012701892],
    ]
)
TRIANGLE = np.array([[0.0, 0.0], [0.12, 0.0], [0.04, 0.09]]) - np.array([0.16, 0.09]) / 3


def _box_nearest(centre: np.ndarray, box) -> np.ndarray:
    """Nearest point (2,) of the box's footprint (a rectangle) to ``centre`` (outside it)."""
    c3, heading, size = box
    c, s = math.cos(heading), math.sin(heading)
    ex, ey = np.array([c, s]), np.array([-s, c])
    rel = centre - c3[:2]
    lx = np.clip(rel @ ex, -size[0] / 2, size[0] / 2)
    ly = np.clip(rel @ ey, -size[1] / 2, size[1] / 2)
    return c3[:2] + lx * ex + ly * ey


def _boundary(poly: np.ndarray, per_edge: int) -> np.ndarray:
    nxt = np.roll(poly, -1, axis=0)
    t = np.linspace(0.0, 1.0, per_edge + 1)[:, None, None]
    return (poly + t * (nxt - poly)).reshape(-1, 2)  # t = 0 and 1: the vertices exactly


@pytest.mark.parametrize("poly", [TRIANGLE, HEXAGON], ids=["triangle", "hexagon"])
def test_nearest_wall_box_has_the_polygons_nearest_point(poly):
    rng = np.random.default_rng(7)
    per_edge = 20000
    pts = _boundary(poly, per_edge)
    h = float(np.max(np.hypot(*(np.roll(poly, -1, axis=0) - poly).T))) / per_edge
    phi = rng.uniform(0.0, 2 * math.pi, 200)
    for k, ph in enumerate(phi):
        # a centre outside: from the centroid along phi to past the boundary by 1 to 30 mm
        d = np.array([math.cos(ph), math.sin(ph)])
        reach = np.max(pts @ d)
        centre = (reach + rng.uniform(1e-3, 3e-2)) * d
        _, box = nearest_wall(poly, centre, 0.005, 2e-3, 4e-3)
        q = _box_nearest(centre, box)
        gaps = np.hypot(*(pts - centre).T)
        j = int(np.argmin(gaps))
        dist = float(np.hypot(*(q - centre)))
        # sampled distance overestimates by at most h^2 / (8 d) on an edge (d >= 1 mm)
        assert dist <= gaps[j] + 1e-15, k
        assert gaps[j] - dist < h * h / 8e-3 + 1e-15, k
        assert np.hypot(*(q - pts[j])) < h, k  # the same nearest point, to the spacing
        assert abs(box[0][2]) == 0.0 and box[2][2] == pytest.approx(0.01)


def _hexagon_stepper():
    import pushpose
    from pushpose.engines.drake.backend import _Stepper, model_for

    sc = pushpose.load_scenario(ROOT / "scenarios" / "hexagon.toml")
    sc = sc.replace_value(sc.sweep.parameter, float(sc.sweep.values[0]))

    def make(walls: str):
        pm, _ = model_for(sc, pushpose.make_backend("drake", walls=walls).settings_for(sc))
        return _Stepper(pm), float(sc.finger.radius)

    return make


def _finger_pairs(st, centre_obj: np.ndarray, pose: tuple[float, float, float]):
    """Put the finger centre at ``centre_obj`` (object frame) with the object at ``pose``;
    return Drake's finger-wall pairs as (normal towards the finger, object frame; depth)."""
    from pushpose.engines.drake.backend import set_pose

    pm = st.pm
    rot = np.array([[math.cos(pose[2]), -math.sin(pose[2])], [math.sin(pose[2]), math.cos(pose[2])]])
    x = st.qv()
    set_pose(pm, x, pose)
    cw = rot @ centre_obj + np.array(pose[:2])
    x[pm.finger_q : pm.finger_q + 3] = [cw[0], cw[1], 0.0]
    st.set_qv(x)
    st.place_tangent()
    res = st.contact_results()
    out = []
    for k in range(res.num_point_pair_contacts()):
        pr = res.point_pair_contact_info(k).point_pair()
        if pm.finger_id not in (pr.id_A, pr.id_B):
            continue
        nh = np.asarray(pr.nhat_BA_W)[:2]
        nh = -nh if pr.id_B == pm.finger_id else nh
        out.append((rot.T @ nh, float(pr.depth)))
    return out


def test_one_pair_with_the_exact_normal_near_and_at_a_vertex():
    pytest.importorskip("pydrake")
    make = _hexagon_stepper()
    st, r = make("tangent")
    boxes, _ = make("boxes")
    delta, pose = 1.8e-5, (0.01, -0.02, math.radians(30.0))
    a, v = HEXAGON[0], HEXAGON[1]  # edge 0 ends at vertex 1 (interior angle 120 deg)
    t_hat = (v - a) / np.hypot(*(v - a))
    n_edge = np.array([t_hat[1], -t_hat[0]])
    near = math.sqrt(2 * r * delta)  # the finger overlaps the vertex closer than this
    edge_centres = [v - f * near * t_hat + (r - delta) * n_edge for f in (0.9, 0.5, 0.1)]
    n1 = HEXAGON[2] - v
    n1 = np.array([n1[1], -n1[0]]) / np.hypot(*n1)
    vertex_dirs = [
        (n_edge * (1 - w) + n1 * w) / np.hypot(*(n_edge * (1 - w) + n1 * w)) for w in (0.2, 0.5, 0.8)
    ]
    vertex_centres = [v + (r - delta) * m for m in vertex_dirs]
    # edge, vertex, edge again: the one box follows (and is re-posed only when it moves)
    sequence = [(c, n_edge) for c in edge_centres] + list(zip(vertex_centres, vertex_dirs, strict=True))
    sequence += [(edge_centres[0], n_edge)]
    for centre, n in sequence:
        pairs = _finger_pairs(st, centre, pose)
        assert len(pairs) == 1
        nh, depth = pairs[0]
        assert math.degrees(abs(math.atan2(nh[0] * n[1] - nh[1] * n[0], nh @ n))) < 1e-9
        assert depth == pytest.approx(delta, abs=1e-12)
    # the per-edge boxes: the neighbouring edge's box at the vertex is a second pair
    for centre in edge_centres:
        pairs = _finger_pairs(boxes, centre, pose)
        assert len(pairs) == 2
        tilt = [
            math.degrees(abs(math.atan2(nh[0] * n_edge[1] - nh[1] * n_edge[0], nh @ n_edge)))
            for nh, _ in pairs
        ]
        assert min(tilt) < 1e-9 and max(tilt) > 0.01
