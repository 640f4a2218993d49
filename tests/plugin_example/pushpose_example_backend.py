"""An example third-party pushpose backend: the analytic model in its multiplier form.

It follows the checklist in ``pushpose.simulator``: subclass PushSimulator, declare settings,
implement ``_simulate``, register under the ``pushpose.backends`` entry-point group.
"""

from __future__ import annotations

from pushpose.simulator import PushSimulator, Setting


class MultiplierBackend(PushSimulator):
    """Newton-Euler with the contact multiplier everywhere, at a tighter tolerance."""

    name = "example"
    settings = (Setting("rtol", 1e-10, "", "relative tolerance of the integrator", minimum=1e-14),)

    @classmethod
    def version(cls) -> str:
        return "0.1.0"

    def _simulate(self, scenario, settings):
        from pushpose.analytic.backend import solution_to_trajectory
        from pushpose.analytic.model import build_model
        from pushpose.analytic.solve import solve_push

        sol = solve_push(build_model(scenario), rtol=settings["rtol"], formulation="multiplier")
        return solution_to_trajectory(sol, backend=self.name)
