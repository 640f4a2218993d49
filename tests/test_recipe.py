"""PushSimulator.recipe(): a one-line description of the modelling recipe a backend's
settings give, in run metadata and reports."""

from __future__ import annotations

import dataclasses

from conftest import bundled

from pushpose.analytic.backend import AnalyticSimulator
from pushpose.engines.mujoco import MujocoSimulator
from pushpose.engines.pymunk import PymunkSimulator


def test_the_default_recipe_is_the_backend_name():
    assert AnalyticSimulator().recipe() == "analytic"


def test_engine_recipes_follow_their_settings():
    assert MujocoSimulator().recipe() == (
        "MuJoCo feet (each support sphere on its own vertical slide), elliptic cone, N = 256, dt = 0.001 s"
    )
    assert MujocoSimulator(support="spheres", cone="pyramidal").recipe() == (
        "naive: MuJoCo spheres rigid on the object, pyramidal cone, N = 256, dt = 0.001 s"
    )
    assert (
        PymunkSimulator()
        .recipe()
        .startswith("pymunk contacts + implicit support friction solved by this project")
    )
    assert PymunkSimulator(support="pivots").recipe().startswith("naive: pymunk PivotJoints")
    assert "split from the contact solve" in PymunkSimulator(coupling="none").recipe()


def test_a_scenario_override_changes_the_recipe_and_is_stamped_in_the_metadata():
    sc = bundled("figure5-triangle")
    sc = dataclasses.replace(sc, sweep=None, backends={"pymunk": {"coupling": "none"}})
    sim = PymunkSimulator()
    assert "split from the contact solve" in sim.recipe_for(sc)
    assert sim.recipe() == PymunkSimulator().recipe()  # the instance itself is unchanged
    assert sim.run(sc).meta["recipe"] == sim.recipe_for(sc)
    assert AnalyticSimulator().run(sc).meta["recipe"] == "analytic"
