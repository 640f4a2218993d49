"""``check_backend``: the conformance checks any backend, built-in or plugin, must pass.

Plugin authors run it on their class (or its registered name); the project runs it on every
backend. Each check is small and named; a failing backend gets one line per failed check.
The physical checks are deliberately loose (an engine is not the analytic model), the
contract checks exact.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pushpose.errors import BackendError, ScenarioError
from pushpose.geometry import initial_pose, make_finger, make_object
from pushpose.motion import FingerMotion
from pushpose.scenario import (
    FingerSpec,
    MotionSegment,
    ObjectSpec,
    PlaneSpec,
    Scenario,
    StartSpec,
)
from pushpose.simulator import PushSimulator, Setting
from pushpose.trajectory import Trajectory, output_grid

__all__ = ["ConformanceError", "check_backend", "conformance_scenarios"]


class ConformanceError(AssertionError):
    """A backend failed one or more conformance checks; ``failures`` names them."""

    def __init__(self, name: str, failures: list[str]):
        self.failures = failures
        super().__init__(f"backend '{name}' failed {len(failures)} check(s):\n  " + "\n  ".join(failures))


@dataclass(frozen=True)
class CheckReport:
    """What passed (``passed``: check names) and the trajectories the checks produced."""

    backend: str
    passed: tuple[str, ...]
    trajectories: dict[str, Trajectory]


def conformance_scenarios() -> dict[str, Scenario]:
    """Small pushes every disc-finger backend should run: an off-centre triangle push and
    a push through the centroid of a square (which must stay a translation)."""
    base = dict(
        finger=FingerSpec(shape="disc", radius=0.01),
        plane=PlaneSpec(mu=0.3),
        motion=(MotionSegment(duration=0.3, acceleration=(0.0, 0.2)),),
        output_dt=0.02,
    )
    return {
        "triangle": Scenario(
            name="conformance-triangle",
            object=ObjectSpec(shape="polygon", vertices=((0.0, 0.0), (0.12, 0.0), (0.04, 0.09))),
            start=StartSpec(s0=0.08, u0=90.0),
            **base,
        ),
        "square": Scenario(
            name="conformance-square",
            object=ObjectSpec(shape="polygon", vertices=((0.0, 0.0), (0.08, 0.0), (0.08, 0.08), (0.0, 0.08))),
            start=StartSpec(s0=0.04, u0=90.0),
            **base,
        ),
    }


def check_backend(backend: type[PushSimulator] | str, *, physics: bool = True) -> CheckReport:
    """Run every conformance check on ``backend``; raise :class:`ConformanceError` on failure.

    ``physics=False`` skips the two loose physical checks (for backends that are not
    physics engines, such as replay backends).
    """
    from pushpose.registry import get_backend

    cls = get_backend(backend) if isinstance(backend, str) else backend
    name = getattr(cls, "name", repr(cls))
    failures: list[str] = []
    passed: list[str] = []
    trajectories: dict[str, Trajectory] = {}

    def check(label: str, fn: Callable[[], None]) -> None:
        try:
            fn()
        except ConformanceError:
            raise
        except Exception as exc:
            failures.append(f"{label}: {type(exc).__name__}: {exc}")
        else:
            passed.append(label)

    def declared() -> None:
        assert isinstance(cls, type) and issubclass(cls, PushSimulator), "not a PushSimulator subclass"
        assert isinstance(name, str) and name and name != "abstract", "no name"
        for s in cls.settings:
            assert isinstance(s, Setting), f"{s!r} is not a Setting"
            assert s.doc, f"setting {s.name} has no documentation"
            s.coerce(s.default, where=s.name, file=None)
        assert len({s.name for s in cls.settings}) == len(cls.settings), "duplicate setting names"
        version = cls.version()
        assert isinstance(version, str) and version, "version() must return a non-empty string"

    def bad_settings() -> None:
        try:
            cls(definitely_not_a_setting=1)
        except ScenarioError:
            pass
        else:
            raise AssertionError("an unknown setting was accepted")
        sc = dataclasses.replace(conformance_scenarios()["triangle"], backends={name: {"no_such_key": 1}})
        try:
            cls().run(sc)
        except ScenarioError:
            return
        raise AssertionError("an unknown [backends.NAME] key was accepted")

    check("declares name, settings and version", declared)
    check("refuses unknown settings", bad_settings)

    scenarios = conformance_scenarios()
    for key, sc in scenarios.items():

        def contract(key: str = key, sc: Scenario = sc) -> None:
            instance = cls()
            reason = instance.unsupported(sc)
            assert not reason, f"does not run a disc pushing a polygon: {reason}"
            traj = instance.run(sc)
            trajectories[key] = traj
            _check_contract(traj, sc)

        check(f"trajectory contract ({key})", contract)

    if physics and "triangle" in trajectories and "square" in trajectories:
        check(
            "pushes through the centroid stay translations",
            lambda: _check_translation(trajectories["square"]),
        )
        check(
            "agrees loosely with the analytic model",
            lambda: _check_loose(trajectories["triangle"], scenarios),
        )
    if failures:
        raise ConformanceError(name, failures)
    return CheckReport(name, tuple(passed), trajectories)


def _check_contract(traj: Trajectory, sc: Scenario) -> None:
    """Every contract property of one trajectory; all problems in one AssertionError."""
    assert isinstance(traj, Trajectory), f"run() returned {type(traj).__name__}"
    grid = output_grid(sc.duration, sc.output_dt)
    motion = FingerMotion.from_segments(sc.motion)
    obj, finger = make_object(sc.object), make_finger(sc.finger)
    x0, y0, th0 = initial_pose(finger, obj, sc.start.s0, math.radians(sc.start.u0))
    inside = traj.contact != "none"
    times = [e.t for e in traj.events]
    same_grid = len(traj.t) == len(grid) and np.allclose(traj.t, grid, atol=1e-9)
    checks = [
        (same_grid, f"rows are not on the output grid ({len(traj.t)} rows, the grid has {len(grid)})"),
        (
            np.allclose(traj.finger, motion.position(traj.t), atol=1e-4),
            "the finger is off its motion (1e-4 m)",
        ),
        (np.allclose(traj.pose[0, :2], [x0, y0], atol=1e-5), "the initial position is not the contract's"),
        (abs(traj.pose[0, 2] - math.degrees(th0)) < 1e-3, "the initial orientation is not the contract's"),
        (abs(traj.u[0] - sc.start.u0) < 1e-6, "u does not start at u0"),
        (abs(traj.s[0] - sc.start.s0) < 1e-5, "s does not start at s0"),
        (traj.contact[0] != "none", "no contact at t = 0"),
        (bool(np.all(traj.normal_force[np.isfinite(traj.normal_force)] >= -1e-9)), "negative normal force"),
        (bool(np.all((traj.s[inside] >= 0) & (traj.s[inside] < obj.perimeter + 1e-12))), "s outside [0, P)"),
        (bool(np.all(np.abs(np.diff(traj.pose[:, 2])) < 90)), "theta is not continuous"),
        (times == sorted(times) and all(0 <= t <= sc.duration + 1e-9 for t in times), "events out of order"),
    ]
    checks += [
        (key in traj.meta, f"meta lacks {key}") for key in ("wall_time_s", "settings", "backend_version")
    ]
    problems = [msg for ok, msg in checks if not ok]
    assert not problems, "; ".join(problems)


def _check_translation(traj: Trajectory) -> None:
    assert np.abs(traj.pose[:, 2] - traj.pose[0, 2]).max() < 1.0, "the square turned by more than 1 deg"
    assert np.nanmax(np.abs(traj.u - traj.u[0])) < 1.0, "the contact moved by more than 1 deg"


def _check_loose(traj: Trajectory, scenarios: dict[str, Scenario]) -> None:
    from pushpose.analytic.backend import AnalyticSimulator

    try:
        ref = AnalyticSimulator().run(scenarios["triangle"])
    except BackendError as exc:  # pragma: no cover - the reference itself failed
        raise AssertionError(f"analytic reference failed: {exc}") from exc
    both = (ref.contact != "none") & (traj.contact != "none")
    du = np.abs(ref.u[both] - traj.u[both]).max()
    assert du < 5.0, f"u differs from the analytic model by {du:.3g} deg (loose bound 5 deg)"
