"""Bullet's ``best`` scorecard recipe builds the model it claims on every bundled sweep.

The recipe (``BulletSimulator.scorecard_recipes``) was chosen by measurement
(``reports/engines/bullet-best/README.md``); these checks hold the model it builds to what
that README and the recipe's description state, without stepping it:

- mass conservation: the links of all the feet's multibodies carry exactly the object's
  mass (the object link keeps what the feet and slide links do not take);
- each foot's mass is ``min(foot_mass, m w_i)`` of its support weight ``w_i``;
- the feet go on ``ceil(N / feet_per_body)`` multibodies (the fewer, the smaller Bullet's
  gear-tie error, ``reports/engines/bullet-frictionless/README.md``);
- the description names the settings (feet, foot mass in g, dt in ms).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pb = pytest.importorskip("pybullet")

from pushpose.engines.bullet import BulletSimulator, build_world  # noqa: E402
from pushpose.engines.bullet.model import feet_per_body  # noqa: E402
from pushpose.geometry import make_finger, make_object  # noqa: E402
from pushpose.pressure import scenario_pressure  # noqa: E402
from pushpose.scenario import load_scenario  # noqa: E402
from pushpose.studies.scorecard import bundled_sweeps  # noqa: E402

BEST = next(r for r in BulletSimulator.scorecard_recipes if r[0] == "best")


def test_best_recipe_description_states_its_settings():
    _, role, settings, doc = BEST
    assert role == "best"
    assert f"{settings['support_points']} Radon feet" in doc
    assert f"feet of {settings['foot_mass'] * 1e3:g} g" in doc
    assert f"dt = {settings['dt'] * 1e3:g} ms" in doc


@pytest.mark.parametrize("path", bundled_sweeps(), ids=lambda p: p.stem)
def test_best_recipe_builds_with_conserved_mass(path):
    sc = load_scenario(path)
    sim = BulletSimulator(**BEST[2])
    if sim.unsupported(sc) is not None:
        pytest.skip(f"bullet does not model {path.stem}")  # a declared limit, not a crash
    st = sim.settings_for(sc)
    obj = make_object(sc.object, file=sc.source)
    pressure = scenario_pressure(sc, obj)
    mass = float(sc.object.mass)
    bm = build_world(
        obj,
        st,
        mass=mass,
        plane_mu=float(sc.plane.mu),
        g=float(sc.plane.g),
        finger=make_finger(sc.finger),
        contact_mu=float(sc.contact.mu),
        pressure=None if pressure.kind == "uniform" else pressure,
    )
    try:
        n = bm.n_support
        assert len(bm.bodies) == math.ceil(n / feet_per_body("feet"))
        total = 0.0
        feet_masses = []
        for part in bm.bodies:
            total += pb.getDynamicsInfo(part.body, -1, physicsClientId=bm.cid)[0]
            for j in range(pb.getNumJoints(part.body, physicsClientId=bm.cid)):
                total += pb.getDynamicsInfo(part.body, j, physicsClientId=bm.cid)[0]
            feet_masses += [pb.getDynamicsInfo(part.body, f, physicsClientId=bm.cid)[0] for f in part.feet]
        assert total == pytest.approx(mass, rel=1e-12)
        np.testing.assert_allclose(feet_masses, np.minimum(st["foot_mass"], mass * bm.weights), rtol=1e-12)
    finally:
        bm.close()
