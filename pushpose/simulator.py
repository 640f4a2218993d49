"""The :class:`PushSimulator` interface every backend implements.

To implement a new backend:

1. Subclass :class:`PushSimulator`; set ``name`` and list your tunables in ``settings``
   as :class:`Setting` objects (default, unit, documentation).
2. Implement ``_simulate(scenario, settings) -> Trajectory``: run one push of a validated
   :class:`~pushpose.scenario.Scenario` and return rows on the scenario's output grid
   (``t = 0, dt, 2 dt, ...`` up to the push duration), in the contract's units.
3. Optionally override ``version()`` (the engine's version string),
   ``unsupported(scenario)`` (a reason string when a scenario is outside what you model) and
   ``recipe()`` (one line naming the modelling recipe your settings give, read from
   ``self.instance_settings``; reports print it wherever they say an engine agrees).
4. Raise :class:`~pushpose.errors.BackendError` (with ``kind``) when the run fails; never
   return a trajectory you know to be wrong.
5. Register the class under the entry-point group ``pushpose.backends``, run
   :func:`pushpose.conformance.check_backend` on it, and you are done.

Callers use only :meth:`PushSimulator.run`; it merges the scenario's ``[backends.NAME]``
overrides into the settings, validates them, times the run and stamps ``meta``.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import time
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from pushpose.errors import BackendError, ScenarioError
from pushpose.scenario import Scenario
from pushpose.trajectory import Trajectory

__all__ = ["PushSimulator", "Setting"]


@dataclass(frozen=True)
class Setting:
    """A backend tunable: its ``default``, ``unit`` (``""`` if none) and a one-line ``doc``.

    ``choices`` restricts strings; ``minimum`` bounds numbers from below and ``maximum``
    from above (both inclusive).
    """

    name: str
    default: Any
    unit: str
    doc: str
    choices: tuple[Any, ...] | None = None
    minimum: float | None = None
    maximum: float | None = None

    def coerce(self, value: Any, *, where: str, file: str | None) -> Any:
        """Check ``value`` against this setting's type and bounds; return it, typed."""
        kind = type(self.default)
        if kind is bool:
            if not isinstance(value, bool):
                raise ScenarioError("must be true or false", file=file, key=where)
            return value
        if kind in (int, float):
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ScenarioError(f"must be a number, got {value!r}", file=file, key=where)
            if kind is int and float(value) != int(value):
                raise ScenarioError(f"must be a whole number, got {value!r}", file=file, key=where)
            if not math.isfinite(float(value)):
                raise ScenarioError(f"must be finite, got {value!r}", file=file, key=where)
            if self.minimum is not None and value < self.minimum:
                raise ScenarioError(f"must be >= {self.minimum:g}, got {value!r}", file=file, key=where)
            if self.maximum is not None and value > self.maximum:
                raise ScenarioError(f"must be <= {self.maximum:g}, got {value!r}", file=file, key=where)
            return kind(value)
        if kind is str:
            if not isinstance(value, str):
                raise ScenarioError(f"must be a string, got {value!r}", file=file, key=where)
            if self.choices is not None and value not in self.choices:
                raise ScenarioError(
                    f"must be one of {', '.join(map(repr, self.choices))}, got {value!r}",
                    file=file,
                    key=where,
                )
            return value
        return value


class PushSimulator(ABC):
    """A way to simulate one push: ``run(scenario) -> Trajectory``.

    Construct with keyword settings (see ``settings``) to change defaults for every run;
    a scenario's ``[backends.NAME]`` table overrides them per scenario.
    """

    name: ClassVar[str] = "abstract"
    settings: ClassVar[tuple[Setting, ...]] = ()

    def __init__(self, **overrides: Any) -> None:
        self._overrides = self.resolve_settings(overrides, where="settings", file=None)

    @classmethod
    def version(cls) -> str:
        """Version string of the engine behind this backend."""
        import pushpose

        return pushpose.__version__

    @classmethod
    def setting_defaults(cls) -> dict[str, Any]:
        return {s.name: s.default for s in cls.settings}

    @classmethod
    def resolve_settings(
        cls, values: Mapping[str, Any], *, where: str, file: str | None, base: Mapping[str, Any] | None = None
    ) -> dict[str, Any]:
        """Validate ``values`` against ``settings`` and merge them over ``base`` (or defaults)."""
        known = {s.name: s for s in cls.settings}
        merged = dict(base) if base is not None else cls.setting_defaults()
        for key, value in values.items():
            if key not in known:
                allowed = ", ".join(sorted(known)) or "none"
                raise ScenarioError(
                    f"unknown setting for backend '{cls.name}' (allowed: {allowed})",
                    file=file,
                    key=f"{where}.{key}",
                )
            merged[key] = known[key].coerce(value, where=f"{where}.{key}", file=file)
        return merged

    @property
    def instance_settings(self) -> dict[str, Any]:
        """This instance's settings: the defaults with the constructor's overrides."""
        return dict(self._overrides)

    def recipe(self) -> str:
        """One line describing the modelling recipe that ``instance_settings`` give (how
        the contact, the support friction and the solver are modelled), for reports and
        run metadata. The default is the backend's name."""
        return self.name

    def recipe_for(self, scenario: Scenario) -> str:
        """:meth:`recipe` under ``scenario``'s ``[backends.NAME]`` overrides."""
        return self._with_settings(self.settings_for(scenario)).recipe()

    def _with_settings(self, settings: Mapping[str, Any]) -> PushSimulator:
        clone = copy.copy(self)
        clone._overrides = dict(settings)
        return clone

    def settings_for(self, scenario: Scenario) -> dict[str, Any]:
        """Effective settings for ``scenario``: defaults, constructor overrides, scenario table."""
        table = scenario.backends.get(self.name, {})
        return self.resolve_settings(
            table, where=f"backends.{self.name}", file=scenario.source, base=self._overrides
        )

    def unsupported(self, scenario: Scenario) -> str | tuple[str, str] | None:
        """A reason why this backend cannot run ``scenario`` (optionally as ``(key, reason)``
        naming the scenario key at fault), or None if it can."""
        return None

    def run(self, scenario: Scenario) -> Trajectory:
        """Simulate one push of ``scenario`` and return its :class:`Trajectory`.

        Raises :class:`ScenarioError` for bad settings or an unsupported scenario and
        :class:`BackendError` when the simulation fails.
        """
        settings = self.settings_for(scenario)
        reason = self.unsupported(scenario)
        if reason:
            key, why = reason if isinstance(reason, tuple) else (f"backends.{self.name}", reason)
            raise ScenarioError(
                f"backend '{self.name}' cannot run this scenario: {why}", file=scenario.source, key=key
            )
        start = time.perf_counter()
        traj = self._simulate(scenario, settings)
        wall = time.perf_counter() - start
        if not isinstance(traj, Trajectory):
            raise BackendError(f"backend '{self.name}' returned {type(traj).__name__}, not a Trajectory")
        meta = {
            "backend_version": self.version(),
            "recipe": self._with_settings(settings).recipe(),
            "settings": settings,
            "wall_time_s": wall,
            **dict(traj.meta),
        }
        return dataclasses.replace(traj, meta=meta)

    @abstractmethod
    def _simulate(self, scenario: Scenario, settings: Mapping[str, Any]) -> Trajectory:
        """Run the push; see the class docstring's checklist."""
