"""Bullet on the CI gate's held-out misses: the feet's budget on polygons of more than four
sides and the finger's friction on an ellipse (``reports/engines/bullet-heldout/``).

Oracles: an exhaustive search over subdivision levels (the coarsest cell the budget
allows); a fine uniform Radon rule (moments to degree 5); the analytic model on the true
support against the analytic model on the feet's points; Coulomb's law of the finger
contact (|f_t| = mu f_n while the analytic model slides) and the analytic backend for a push.
"""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import numpy as np
import pytest

pb = pytest.importorskip("pybullet")

from conftest import on_support_points  # noqa: E402

from pushpose.engines.bullet import BulletSimulator  # noqa: E402
from pushpose.engines.bullet.support import fan_levels, radon_support  # noqa: E402
from pushpose.geometry import make_object  # noqa: E402
from pushpose.registry import make_backend  # noqa: E402
from pushpose.scenario import load_scenario  # noqa: E402
from pushpose.studies.compare import agreement  # noqa: E402

GATE = Path(__file__).resolve().parents[1] / ".ci" / "gate"


def _sample(name: str, k: int):
    return list(load_scenario(GATE / f"{name}.toml").samples())[k][1]


@pytest.mark.parametrize("seed", range(6))
def test_fan_levels_give_the_smallest_coarsest_cell_within_the_budget(seed):
    rng = np.random.default_rng(seed)
    areas = rng.uniform(0.1, 1.0, int(rng.integers(1, 5)))
    cells = int(rng.integers(len(areas), 30))
    k = fan_levels(areas, cells)
    assert sum(x * x for x in k) <= cells and min(k) >= 1
    best = min(
        max(a / x**2 for a, x in zip(areas, ks, strict=True))
        for ks in itertools.product(range(1, 6), repeat=len(areas))
        if sum(x * x for x in ks) <= cells
    )
    assert max(a / x**2 for a, x in zip(areas, k, strict=True)) == pytest.approx(best, rel=1e-12)


def test_a_triangle_keeps_its_uniform_levels():
    # one fan triangle: the largest k with 7 k^2 <= n, as before the levels existed
    assert [fan_levels(np.array([1.0]), c)[0] for c in (1, 3, 4, 8, 9, 49)] == [1, 1, 2, 2, 3, 7]


def test_a_pentagon_gets_the_budget_and_its_mixed_rule_stays_exact_to_degree_five():
    obj = make_object(_sample("heldout-02-polygon", 1).object)
    pts, w = radon_support(obj, 63)
    fine, wf = radon_support(obj, 7 * 3 * 36)  # a finer subdivision, another exact rule
    assert len(w) == 63 and 7 * 3 * 25 < len(wf) <= 7 * 3 * 36  # 21 feet with the uniform k before
    r = obj.radius()
    for deg in range(6):
        for i in range(deg + 1):
            a = float(w @ (pts[:, 0] ** i * pts[:, 1] ** (deg - i)))
            b = float(wf @ (fine[:, 0] ** i * fine[:, 1] ** (deg - i)))
            assert a == pytest.approx(b, abs=1e-12 * r**deg)
    assert abs(float(w @ pts[:, 0] ** 6) - float(wf @ fine[:, 0] ** 6)) > 1e-9 * r**6  # it can fail


def _on_points(sc, n: int):
    obj = make_object(sc.object, file=sc.source)
    pts, w = radon_support(obj, n)
    return on_support_points(sc, pts, w)


@pytest.mark.parametrize(
    ("name", "k", "bound"),
    # measured 0.398 and 0.123 deg with 63 feet; 3.686 and 1.950 deg with the 21 feet the
    # uniform k gave (Bullet itself: 3.753 and 1.955 deg), reports/engines/bullet-heldout/
    [("heldout-02-polygon", 1, 0.45), ("heldout-07-polygon", 1, 0.15)],
)
def test_pentagon_feet_follow_the_true_support(name, k, bound):
    analytic = make_backend("analytic")
    sc = _sample(name, k)
    ref = analytic.run(sc).to_dataframe()
    new = agreement(ref, analytic.run(_on_points(sc, 63)).to_dataframe())["u_max_deg"]
    old = agreement(ref, analytic.run(_on_points(sc, 21)).to_dataframe())["u_max_deg"]
    assert new < bound < 1.5 < old


def test_finger_friction_on_an_ellipse_is_coulomb_while_it_slides():
    # heldout-12 sample 1 for 0.3 s, where the analytic model slides throughout. With walls
    # 1 cm high the contact normal tilted 0.4 deg out of the plane, the second friction row
    # (tangent x normal) leaked into the plane and took the cone: f_t / f_n fell to 0.01
    # (mu 0.286), f_n dropped to 0 on some rows, and the whole push ended 17.5 deg off.
    # Measured now: |f_t / f_n - mu| 6e-17 on the rows below, f_n >= 1.15 N, max |du|
    # 0.0085 deg, |dtheta_end| 0.0072 deg; 5 mm walls: f_n 0 on some rows, 0.14 and 0.42 deg
    # (reports/engines/bullet-heldout/finger_coulomb.txt)
    sc = _sample("heldout-12-ellipse", 1)
    (seg,) = sc.motion
    sc = dataclasses.replace(sc, motion=(dataclasses.replace(seg, duration=0.3),))
    ref = make_backend("analytic").run(sc)
    assert set(ref.extra["finger_contact"][1:]) == {"slide"}
    traj = BulletSimulator().run(sc)
    mu = float(sc.contact.mu)
    rows = slice(12, None)  # after the push from rest has built the normal force
    ratio = traj.extra["tangential_force"][rows] / traj.normal_force[rows]
    assert np.all(traj.normal_force[rows] > 0.5)
    assert np.abs(np.abs(ratio) - mu).max() < 1e-9  # the cone's clamp, to rounding
    a = agreement(ref.to_dataframe(), traj.to_dataframe())
    assert a["u_max_deg"] < 0.05 and a["theta_end_deg"] < 0.05
