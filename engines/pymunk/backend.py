"""The pymunk backend class (:class:`PymunkSimulator`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pushpose.engines.common import MAX_ITERATIONS, MAX_SUPPORT_POINTS, REFERENCE_CHECK, EngineSimulator
from pushpose.scenario import Scenario
from pushpose.simulator import Setting
from pushpose.trajectory import Trajectory

from .stepping import PushRun

__all__ = ["FINGER_FRICTION_ELLIPSE_DT", "PYMUNK_ELLIPSE_SIDES", "PymunkSimulator"]

#: Sides of pymunk's ellipse polygon by default. Disc-ellipse sweep, every sample, default
#: dt and N: worst non-sensitive max |du| 0.403 / 0.196 / 0.095 / 0.046 / 0.025 deg at
#: 128 / 256 / 512 / 1024 / 2048 sides, median CPU per push 0.20 / 0.21 / 0.23 / 0.27 /
#: 0.30 s (reports/engines/pymunk-ellipse/disc-ellipse-sides-fresh-pair.csv).
PYMUNK_ELLIPSE_SIDES = 1024

#: The largest dt (s) at which the backend models finger friction on an ellipse. pymunk's
#: finger friction is split from the implicit support-friction solve, an error first order
#: in dt; on the 1024-gon the worst max |du| is 1.14 / 0.60 / 0.27 deg at dt 0.5 / 0.25 /
#: 0.1 ms on the held-out ellipses, and 0.59 / 0.11 deg at 0.5 / 0.1 ms on the disc-ellipse
#: sweep with mu_c = 0.213 (reports/engines/pymunk-ellipse/README.md).
FINGER_FRICTION_ELLIPSE_DT = 1e-4


class PymunkSimulator(EngineSimulator):
    """Planar pushing in pymunk with implicit distributed support friction.

    See :mod:`pushpose.engines.pymunk` for the model, the readout and the failure criteria.
    """

    name = "pymunk"
    #: ``pushpose scorecard`` recipes: (name, role, settings, doc).
    scorecard_recipes = (
        ("default", "default", {}, "implicit support friction, N = 1024"),
        # measured: reports/engines/best-recipes/ (worst max |du| per sweep, CPU per push)
        ("best", "best", {"dt": 1e-4, "ellipse_sides": 1024}, "implicit, dt = 0.1 ms, 1024-gon"),
        ("naive", "naive", {"support": "pivots", "support_points": 256}, "pivot joints"),
    )
    settings = (
        Setting("dt", 5e-4, "s", "time step (rounded down so it divides the output interval)", minimum=1e-7),
        Setting(
            "support_points",
            1024,
            "",
            "number of support points carrying the weight (the realised number is close to it)",
            minimum=1,
            maximum=MAX_SUPPORT_POINTS,
        ),
        Setting(
            "support",
            "implicit",
            "",
            "support friction recipe: implicit (correct), or "
            "the naive pymunk joint recipes pivots and pivot_gear, for comparison",
            choices=("implicit", "pivots", "pivot_gear"),
        ),
        Setting(
            "coupling",
            "contact",
            "",
            "implicit recipe: solve support friction together "
            "with the finger contact's normal row (contact), or alone before pymunk's "
            "contact solve (none, first-order splitting error)",
            choices=("contact", "none"),
        ),
        Setting("iterations", 30, "", "pymunk solver iterations per step", minimum=1, maximum=MAX_ITERATIONS),
        Setting(
            "collision_slop",
            5e-5,
            "m",
            "overlap pymunk leaves uncorrected; above "
            "contact_margin (pymunk's default 0.1 is 10 cm in SI units)",
            minimum=0.0,
        ),
        Setting(
            "collision_bias",
            0.0017970074436457143,
            "",
            "pymunk's fraction of overlap beyond the slop left after 1 s (its default (1 - 0.1)^60)",
            minimum=0.0,
        ),
        Setting(
            "contact_margin",
            1e-5,
            "m",
            "the finger's collision disc is this much larger "
            "than the true one, and the true contact depth is steered to 0, so drift never "
            "drops the contact for a step",
            minimum=0.0,
        ),
        Setting(
            "ellipse_sides",
            PYMUNK_ELLIPSE_SIDES,
            "",
            "sides of the inscribed polygon pymunk collides for an ellipse (u and s are read "
            "off the true ellipse; more sides: a finer facet normal)",
            minimum=8,
        ),
        Setting("max_penetration", 2e-3, "m", "a true contact depth beyond this fails the run", minimum=0.0),
        REFERENCE_CHECK,
    )

    @classmethod
    def version(cls) -> str:
        import pymunk

        return str(pymunk.version)

    def recipe(self) -> str:
        """One line naming the modelling recipe these settings give (the constructor's)."""
        st = self._overrides
        if st["support"] == "implicit":
            how = (
                "with the finger contact's normal row"
                if st["coupling"] == "contact"
                else "split from the contact solve"
            )
            support = f"pymunk contacts + implicit support friction solved by this project ({how})"
        elif st["support"] == "pivots":
            support = "naive: pymunk PivotJoints at the support points (friction along -K^-1 v)"
        else:
            support = "naive: one pymunk PivotJoint + GearJoint (force and torque limited apart)"
        return f"{support}, N = {st['support_points']}, dt = {st['dt']:g} s"

    def unsupported(self, scenario: Scenario) -> str | None:
        if scenario.finger.shape != "disc":
            return "the pymunk backend models disc fingers only"
        if scenario.object.shape == "ellipse" and scenario.contact.mu > 0:
            dt = float(self.settings_for(scenario)["dt"])
            if dt > FINGER_FRICTION_ELLIPSE_DT * (1 + 1e-9):
                return (
                    "the pymunk backend models finger friction (contact.mu > 0) on an ellipse only at "
                    f"dt <= {FINGER_FRICTION_ELLIPSE_DT:g} s (dt = {dt:g} s): its finger-friction "
                    "splitting error exceeds the held-out gate's 0.5 deg at the default dt"
                )
        n = scenario.duration / scenario.output_dt
        if abs(n - round(n)) > 1e-9 * max(1.0, n):
            return "the pymunk backend needs a push duration that is a whole number of output.dt"
        return None

    @classmethod
    def raw_step_seconds(cls, scenario: Scenario, steps: int | None = None, **overrides: Any) -> float:
        """CPU time (s) of one bare ``Space.step`` (with its support-friction callback) on the
        push model of ``scenario`` with these settings
        (see :mod:`pushpose.engines.pymunk.timing`), the denominator of the overhead."""
        from .timing import raw_step_seconds

        return raw_step_seconds(scenario, cls(**overrides).settings_for(scenario), steps)

    def _simulate(self, scenario: Scenario, settings: Mapping[str, Any]) -> Trajectory:
        return PushRun(scenario, settings).run()
