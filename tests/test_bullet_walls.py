"""The Bullet backend's walls: Bullet's GJK between the finger's sphere and the hull of a
prism of many vertices misplaces the contact normal by degrees, and far less on a flat
hull; so an ellipse's walls are flat by default, and its pushes agree.

Oracles: the closed-form nearest point of the same polygon (normal and distance); the
analytic model on the very support points of the feet for a push.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

pb = pytest.importorskip("pybullet")

from conftest import SCENARIOS, on_support_points  # noqa: E402

from pushpose.engines.bullet import BulletSimulator  # noqa: E402
from pushpose.engines.bullet.model import _walls_shape, walls_kind  # noqa: E402
from pushpose.engines.bullet.settings import FLAT_HALF, SETTINGS, WALL_HALF  # noqa: E402
from pushpose.engines.bullet.support import bullet_support  # noqa: E402
from pushpose.engines.support import engine_outline  # noqa: E402
from pushpose.errors import ScenarioError  # noqa: E402
from pushpose.geometry import EllipseShape  # noqa: E402
from pushpose.registry import make_backend  # noqa: E402
from pushpose.scenario import load_scenario  # noqa: E402

ELLIPSE = EllipseShape(0.05, 0.03)  # disc-ellipse's
R = 0.01  # its finger's radius


def _nearest(poly: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Closed-form nearest point (2,) of the closed polygon ``poly`` (n, 2) to ``q`` (2,)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    t = np.clip(((q - a) * ab).sum(1) / (ab * ab).sum(1), 0.0, 1.0)
    c = a + t[:, None] * ab
    return c[int(np.argmin(((c - q) ** 2).sum(1)))]


def _normal_errors(sides: int, half: float, n: int = 60) -> tuple[float, float]:
    """(max |normal error| deg, max |distance error| m) of Bullet's finger-wall closest
    points on the walls of half-height ``half`` (m) of the ``sides``-gon, the finger 50 um
    into contact at n places over a quarter of the ellipse, against the polygon's closed
    form."""
    cid = pb.connect(pb.DIRECT)
    try:
        walls = _walls_shape(cid, ELLIPSE, half, sides)
        body = pb.createMultiBody(0.0, walls, -1, [0, 0, 0], physicsClientId=cid)
        pb.changeDynamics(body, -1, collisionMargin=1e-6, physicsClientId=cid)
        sphere = pb.createCollisionShape(pb.GEOM_SPHERE, radius=R, physicsClientId=cid)
        finger = pb.createMultiBody(0.0, sphere, -1, [1, 1, 0], physicsClientId=cid)
        poly = engine_outline(ELLIPSE, sides)
        worst_n = worst_d = 0.0
        for phi in np.linspace(0.01, math.pi / 2 - 0.01, n):
            nrm = np.array([ELLIPSE.b * math.cos(phi), ELLIPSE.a * math.sin(phi)])
            c = np.array([ELLIPSE.a * math.cos(phi), ELLIPSE.b * math.sin(phi)])
            c = c + nrm / np.linalg.norm(nrm) * (R - 5e-5)
            pb.resetBasePositionAndOrientation(finger, [c[0], c[1], 0], [0, 0, 0, 1], physicsClientId=cid)
            k = min(pb.getClosestPoints(finger, body, 0.05, physicsClientId=cid), key=lambda k: k[8])
            d = c - _nearest(poly, c)
            e = math.remainder(math.atan2(k[7][1], k[7][0]) - math.atan2(d[1], d[0]), 2 * math.pi)
            worst_n = max(worst_n, abs(math.degrees(e)))
            worst_d = max(worst_d, abs(k[8] - (np.linalg.norm(d) - R)))
        return worst_n, worst_d
    finally:
        pb.disconnect(cid)


def test_flat_walls_misplace_the_normal_far_less_than_the_prism():
    # measured on these 60 places: 2.44 / 0.94 / 0.037 deg max normal error on the 512-gon
    # prism, the 512-gon flat and the octagon prism, distance errors 1.0e-4 / 8.5e-6 m
    # (400 places: 3.49 / 1.03 / 0.040 deg, reports/engines/bullet-ellipse/walls_normal.txt);
    # the bounds sit between them, so each check can fail
    prism, prism_d = _normal_errors(512, WALL_HALF)
    flat, flat_d = _normal_errors(512, FLAT_HALF)
    octagon, _ = _normal_errors(8, WALL_HALF)
    assert prism > 2.0 and prism_d > 5e-5
    assert flat < 1.2 and flat_d < 2e-5
    assert octagon < 0.1


def test_auto_walls_are_flat():
    st = {s.name: s.default for s in SETTINGS}
    assert st["walls"] == "auto" and walls_kind(st) == "flat"
    assert walls_kind({**st, "walls": "prism"}) == "prism"
    assert walls_kind({**st, "walls": "flat"}) == "flat"


def test_flat_walls_with_the_box_are_a_one_line_error():
    sc = load_scenario(SCENARIOS / "disc-ellipse.toml")
    with pytest.raises(ScenarioError, match="walls") as err:
        BulletSimulator(support="box", walls="flat").run(dataclasses.replace(sc, sweep=None))
    assert "\n" not in str(err.value)


def test_default_ellipse_push_agrees_with_the_analytic_model_on_the_same_points():
    # disc-ellipse sample 5 (s0 = 5.3 cm, the worst with the prism walls): the analytic
    # model on the feet's very points and loads is the oracle. Measured 0.098 deg max |du|
    # and 0.092 deg |dtheta_end| at the defaults (flat walls), 0.699 / 0.265 deg with
    # walls = 'prism' (reports/engines/bullet-ellipse/README.md)
    _, sc = list(load_scenario(SCENARIOS / "disc-ellipse.toml").samples())[5]
    pts, w = bullet_support(ELLIPSE, None, BulletSimulator().settings_for(sc)["support_points"])
    same = on_support_points(sc, pts, w)
    traj = BulletSimulator().run(sc)
    ref = make_backend("analytic").run(same)
    both = (traj.contact != "none") & (ref.contact != "none")
    assert both.sum() > 0.9 * len(both)
    assert np.abs(traj.u[both] - ref.u[both]).max() < 0.15
    assert np.abs(traj.pose[:, 2] - ref.pose[:, 2]).max() < 0.15
