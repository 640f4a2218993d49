"""The analytic backend: Jia & Erdmann's contact-motion model, compiled."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from pushpose.analytic.integrator import EV_NAMES, EV_STICK_TO_SLIDE
from pushpose.analytic.model import PushModel, build_model
from pushpose.analytic.solve import PushSolution, solve_push
from pushpose.geometry import EllipseShape, rot
from pushpose.scenario import Scenario
from pushpose.simulator import PushSimulator, Setting
from pushpose.trajectory import Event, Trajectory

__all__ = ["AnalyticSimulator", "solution_to_trajectory"]

_MODE_NAMES = {0: "edge", 1: "vertex", 2: "smooth", 3: "none"}
_FRICTION_NAMES = {0: "frictionless", 1: "sliding +", -1: "sliding -", 2: "sticking"}
_FINGER_CONTACT = {0: "", 1: "slide", -1: "slide", 2: "stick"}


def _mode_label(mode: int, k: int) -> str:
    """'edge 2', 'vertex 0', 'smooth' or 'none'."""
    name = _MODE_NAMES.get(int(mode), "?")
    return name if mode in (2, 3) else f"{name} {int(k)}"


def _overlaps(model: PushModel, finger_xy: np.ndarray, pose: np.ndarray) -> bool:
    """Whether the finger at ``finger_xy`` overlaps the object at ``pose`` (x, y, theta rad)."""
    outline = model.shape.outline(400)[:-1]
    world = outline @ rot(pose[2]).T + pose[:2]
    if model.finger.kind == "line":
        u = np.linspace(-model.finger.length / 2, model.finger.length / 2, 400)
    else:
        u = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    pts = model.finger.point(u) + finger_xy
    # points of the finger strictly inside the (convex, CCW) object outline
    edges = np.roll(world, -1, axis=0) - world
    rel = pts[:, None, :] - world[None, :, :]
    cross = edges[None, :, 0] * rel[..., 1] - edges[None, :, 1] * rel[..., 0]
    scale = model.shape.radius()
    return bool(np.any(np.all(cross > 1e-9 * scale * np.linalg.norm(edges, axis=1), axis=1)))


def solution_to_trajectory(sol: PushSolution, backend: str = "analytic") -> Trajectory:
    """Convert a kernel solution to a :class:`Trajectory` in the contract's units."""
    model = sol.model
    Y, modes, lams, phis, fss = model.to_contract(sol.Y), sol.modes, sol.lams, sol.phis, sol.fss
    n = len(sol.t)
    events = []
    ev = sol.events
    for i, kind in enumerate(ev.kind):
        if kind >= EV_STICK_TO_SLIDE:
            detail = f"{_FRICTION_NAMES[int(ev.fs_from[i])]} -> {_FRICTION_NAMES[int(ev.fs_to[i])]}"
        else:
            detail = (
                f"{_mode_label(ev.mode_from[i], ev.k_from[i])} -> {_mode_label(ev.mode_to[i], ev.k_to[i])}"
            )
        events.append(Event(float(ev.t[i]), EV_NAMES[int(kind)], detail))
    finger_xy = model.motion.position(sol.t)
    free = modes == 3
    if np.any(free):
        for i in np.flatnonzero(free):
            if _overlaps(model, finger_xy[i], Y[i, :3]):
                n = int(i)
                events.append(
                    Event(
                        float(sol.t[i]),
                        "recontact",
                        "the finger reached the object again; impacts are not modelled, the "
                        "trajectory ends here",
                    )
                )
                break
    Y, modes, lams, phis, fss, t = Y[:n], modes[:n], lams[:n], phis[:n], fss[:n], sol.t[:n]
    u = np.asarray(model.finger.u_external(Y[:, 6]), dtype=float)
    shape = model.shape
    if isinstance(shape, EllipseShape):
        s = np.mod(shape.arc_length(Y[:, 7]), shape.perimeter)
    else:
        s = np.mod(Y[:, 7], shape.perimeter)
    free = modes[:n] == 3
    u = np.where(free, np.nan, u)
    s = np.where(free, np.nan, s)
    pose = np.column_stack([Y[:, 0], Y[:, 1], np.degrees(Y[:, 2])])
    contact = np.array([_MODE_NAMES[int(m)] for m in modes], dtype=object)
    return Trajectory(
        t=t,
        finger=finger_xy[:n],
        pose=pose,
        u=u,
        s=s,
        contact=contact,
        normal_force=np.where(free, 0.0, lams * model.scenario.object.mass),
        backend=backend,
        scenario=model.scenario.name,
        events=tuple(events),
        extra={
            "tangential_force": np.where(free, 0.0, phis * model.scenario.object.mass),
            "finger_contact": np.array(
                [_FINGER_CONTACT[int(f)] if not fr else "" for f, fr in zip(fss, free, strict=True)],
                dtype=object,
            ),
        },
        meta={
            "steps": sol.steps,
            "rhs_evaluations": sol.rhs_evaluations,
            "initial_acceleration": sol.initial_acceleration,
            "penetration_max_m": 0.0,
            "tracking_error_max_m": 0.0,
        },
    )


class AnalyticSimulator(PushSimulator):
    """Jia & Erdmann's contact-motion ODEs, integrated by compiled Dormand-Prince 5(4).

    Exact up to the integration tolerances: no penetration, no tracking error.
    """

    name = "analytic"
    settings = (
        Setting(
            "rtol", 1e-8, "", "relative error tolerance of the integrator, per state component", minimum=1e-14
        ),
        Setting(
            "atol", 1e-10, "m, rad, m/s, rad/s", "absolute error tolerance of the integrator", minimum=1e-16
        ),
        Setting(
            "formulation",
            "paper",
            "",
            "'paper': eqs. (10) and (13), with the multiplier form near the degenerate case; "
            "'multiplier': Newton-Euler with the contact multiplier everywhere",
            choices=("paper", "multiplier"),
        ),
        Setting("max_step", 0.05, "s", "largest integrator step", minimum=1e-9),
        Setting(
            "start_delay",
            1e-9,
            "s",
            "time at which the integration is seeded from the start-from-rest accelerations "
            "(positive: exactly at rest the velocity gives no friction direction)",
            minimum=1e-12,
        ),
        Setting("max_steps", 200000, "", "integrator step limit (a failure beyond it)", minimum=1),
    )

    def _simulate(self, scenario: Scenario, settings: Mapping[str, Any]) -> Trajectory:
        model = build_model(scenario)
        sol = solve_push(model, **settings)
        return solution_to_trajectory(sol, self.name)
