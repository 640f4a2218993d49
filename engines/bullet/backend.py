"""The Bullet backend class (:class:`BulletSimulator`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pushpose.engines.common import REFERENCE_CHECK, EngineSimulator
from pushpose.geometry import DiscFinger, make_finger, make_object
from pushpose.pressure import scenario_pressure
from pushpose.scenario import Scenario
from pushpose.trajectory import Trajectory

from ._pybullet import pb
from .layout import LayoutError, feet_layout
from .settings import SETTINGS
from .stepping import PushRun

__all__ = ["BulletSimulator"]


class BulletSimulator(EngineSimulator):
    """A push in PyBullet: a velocity-driven heavy finger, the object on sliding feet."""

    name = "bullet"
    settings = (*SETTINGS, REFERENCE_CHECK)
    #: ``pushpose scorecard`` recipes: (name, role, settings, doc).
    scorecard_recipes = (
        (
            "default",
            "default",
            {},
            "feet on x, y, z slides, cone friction, Radon 7-point feet (N <= 63: 63 on a "
            "triangle on two multibodies tied by gears; polar rule on an ellipse), flat "
            "walls, dt = 1 ms",
        ),
        (
            "best",
            "best",
            {"support_points": 112, "foot_mass": 3e-4, "dt": 5e-4},
            "112 Radon feet on a triangle (3 multibodies tied by gears), feet of 0.3 g, dt = 0.5 ms "
            "(reports/engines/bullet-best/)",
        ),
        ("gauss", "alternative", {"quadrature": "gauss"}, "earlier 3-point Gauss feet (36 on a triangle)"),
        ("feet_z", "naive", {"support": "feet_z"}, "feet on z slides only (biased friction direction)"),
        ("box", "naive", {"support": "box"}, "one prism on the ground, pyramid friction"),
    )

    @classmethod
    def version(cls) -> str:
        from importlib import metadata

        try:
            return metadata.version("pybullet")
        except metadata.PackageNotFoundError:  # pragma: no cover - a source build
            return f"api {pb.getAPIVersion()}"

    def recipe(self) -> str:
        """One line naming the modelling recipe these settings give (the constructor's)."""
        st = self._overrides
        if st["support"] == "box":
            return f"naive: one Bullet prism on the ground, default pyramid friction, dt = {st['dt']:g} s"
        cone = "cone" if st["cone"] else "pyramid"
        if st["support"] == "feet":
            feet = "Bullet feet on local x, y slides held by motors and a z slide"
        else:
            feet = "Bullet feet on z slides only (MuJoCo's construction; biased friction direction)"
        rule = "Radon 7-point" if st["quadrature"] == "radon" else "3-point Gauss"
        walls = "" if st["walls"] == "auto" else f", {st['walls']} walls"
        n = st["support_points"]
        return f"{feet}, {cone} friction, {rule} support, N <= {n}{walls}, dt = {st['dt']:g} s"

    def unsupported(self, scenario: Scenario) -> str | tuple[str, str] | None:
        if scenario.finger.shape != "disc":
            return "the bullet backend models disc fingers only"
        st = self.settings_for(scenario)
        if st["support"] == "box" and st["walls"] == "flat":
            return (
                f"backends.{self.name}.walls",
                "walls = 'flat' needs the feet: the 'box' recipe stands its walls on the floor",
            )
        if st["support"] != "box":  # settings whose feet cannot be built are bad input
            obj = make_object(scenario.object, file=scenario.source)
            pressure = scenario_pressure(scenario, obj)
            try:
                feet_layout(
                    obj, None if pressure.kind == "uniform" else pressure, st, float(scenario.object.mass)
                )
            except LayoutError as e:
                return (f"backends.{self.name}.{e.setting}", e.reason)
        return None

    @classmethod
    def raw_step_seconds(cls, scenario: Scenario, steps: int | None = None, **overrides: Any) -> float:
        """CPU time (s) of one engine step of the push of ``scenario`` with these settings:
        its first ``steps`` steps (default all, the settling's too) replayed with their
        drive and no read-out (see :mod:`pushpose.engines.bullet.timing`), the denominator
        of the overhead."""
        from .timing import raw_step_seconds

        return raw_step_seconds(scenario, cls(**overrides).settings_for(scenario), steps)

    def _simulate(self, scenario: Scenario, settings: Mapping[str, Any]) -> Trajectory:
        obj = make_object(scenario.object, file=scenario.source)
        finger = make_finger(scenario.finger)
        assert isinstance(finger, DiscFinger)
        return PushRun(scenario, obj, finger, settings).run()
