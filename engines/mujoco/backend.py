"""The MuJoCo backend class (:class:`MujocoSimulator`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import mujoco

from pushpose.engines.common import REFERENCE_CHECK, EngineSimulator
from pushpose.geometry import make_finger, make_object
from pushpose.pressure import scenario_pressure
from pushpose.scenario import Scenario
from pushpose.trajectory import Trajectory

from .model import cached_model
from .settings import SETTINGS
from .stepping import PushRun

__all__ = ["MujocoSimulator"]


class MujocoSimulator(EngineSimulator):
    """A push in MuJoCo: a velocity-driven heavy finger, the object on sliding feet."""

    name = "mujoco"
    settings = (*SETTINGS, REFERENCE_CHECK)
    #: ``pushpose scorecard`` recipes: (name, role, settings, doc).
    scorecard_recipes = (
        ("default", "default", {}, "feet, N = 256"),
        # measured: reports/engines/mujoco-foot-hop/ (worst max |du| per sweep, CPU per push;
        # light feet stop the tripod's hops: 0.196 -> 0.008 deg)
        (
            "best",
            "best",
            {"support_points": 1024, "dt": 5e-4, "foot_mass_fraction": 0.01},
            "feet of 1 % mass, N = 1024, dt = 0.5 ms",
        ),
        ("naive", "naive", {"support": "spheres"}, "spheres rigid on the object"),
    )

    @classmethod
    def version(cls) -> str:
        return str(mujoco.__version__)

    def recipe(self) -> str:
        """One line naming the modelling recipe these settings give (the constructor's)."""
        st = self._overrides
        if st["support"] == "feet":
            support = "MuJoCo feet (each support sphere on its own vertical slide)"
        else:
            support = "naive: MuJoCo spheres rigid on the object"
        return f"{support}, {st['cone']} cone, N = {st['support_points']}, dt = {st['dt']:g} s"

    def unsupported(self, scenario: Scenario) -> str | None:
        if scenario.finger.shape not in ("disc", "ellipse"):
            return "the mujoco backend models disc and ellipse fingers only"
        return None

    @classmethod
    def raw_step_seconds(cls, scenario: Scenario, steps: int | None = None, **overrides: Any) -> float:
        """CPU time (s) of one bare ``mj_step`` on the push model of ``scenario`` with these
        settings over the push's own steps (its first ``steps``; all by default: see
        :mod:`pushpose.engines.mujoco.timing`), the denominator of the overhead."""
        from .timing import raw_step_seconds

        return raw_step_seconds(scenario, cls(**overrides).settings_for(scenario), steps)

    def _simulate(self, scenario: Scenario, settings: Mapping[str, Any]) -> Trajectory:
        obj = make_object(scenario.object, file=scenario.source)
        finger = make_finger(scenario.finger)
        pm = cached_model(
            obj,
            settings,
            mass=scenario.object.mass,
            plane_mu=scenario.plane.mu,
            g=scenario.plane.g,
            finger=finger,
            contact_mu=scenario.contact.mu,
            pressure=scenario_pressure(scenario, obj),
        )
        return PushRun(pm, scenario, obj, finger, settings).run()
