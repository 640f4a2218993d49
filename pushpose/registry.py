"""Backends by name: built-ins as lazy ``"module:attr"`` strings plus entry-point plugins.

Nothing heavy is imported until a backend is asked for. Third-party backends register in
the entry-point group ``pushpose.backends``; a plugin that fails to import shows up in
:func:`list_backends` as unavailable, with its error, and never breaks ``import pushpose``.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any

from pushpose.errors import BackendUnavailable, ScenarioError

__all__ = ["BackendInfo", "backend_names", "get_backend", "list_backends", "make_backend", "register_backend"]

ENTRY_POINT_GROUP = "pushpose.backends"

_BUILTIN: dict[str, tuple[str, str]] = {
    # name: (target, install hint)
    "analytic": ("pushpose.analytic.backend:AnalyticSimulator", "pip install pushpose"),
    "pymunk": ("pushpose.engines.pymunk:PymunkSimulator", "pip install pymunk"),
    "mujoco": ("pushpose.engines.mujoco:MujocoSimulator", "pip install mujoco"),
}
#: Built-in backends behind an optional extra (origin "extra"): listed always, available
#: once their extra is installed, and not in the default set of ``pushpose run``.
_OPTIONAL: dict[str, tuple[str, str]] = {
    "bullet": ("pushpose.engines.bullet:BulletSimulator", "pip install 'pushpose[bullet]'"),
    "drake": ("pushpose.engines.drake.backend:DrakeSimulator", "pip install 'pushpose[drake]'"),
}
_EXTRA: dict[str, tuple[str, str]] = {}
_CACHE: dict[str, type] = {}


@dataclass
class BackendInfo:
    """What ``pushpose backends`` lists: availability, version, settings, or the error."""

    name: str
    target: str
    available: bool
    version: str = ""
    error: str = ""
    settings: list[dict[str, Any]] = field(default_factory=list)
    origin: str = "built-in"


def register_backend(name: str, target: str, install_hint: str = "") -> None:
    """Register a backend class under ``name`` as a ``"module:attr"`` string (lazy)."""
    _EXTRA[name] = (target, install_hint)
    _CACHE.pop(name, None)


def _entry_points() -> dict[str, tuple[str, str]]:
    found: dict[str, tuple[str, str]] = {}
    try:
        eps = metadata.entry_points(group=ENTRY_POINT_GROUP)
    except Exception:  # a broken distribution must not break pushpose
        return found
    for ep in eps:
        dist = getattr(ep, "dist", None)
        hint = f"pip install {dist.name}" if dist is not None else ""
        found.setdefault(ep.name, (ep.value, hint))
    return found


def _targets() -> dict[str, tuple[str, str, str]]:
    out = {n: (t, h, "built-in") for n, (t, h) in _BUILTIN.items()}
    out.update({n: (t, h, "extra") for n, (t, h) in _OPTIONAL.items()})
    for n, (t, h) in _entry_points().items():
        out.setdefault(n, (t, h, "plugin"))
    for n, (t, h) in _EXTRA.items():
        out[n] = (t, h, "registered")
    return out


def backend_names() -> list[str]:
    """Names of every known backend, available or not (scenario files are checked against
    these: an unknown ``[backends.NAME]`` table is refused at load)."""
    return sorted(_targets())


def get_backend(name: str) -> type:
    """The backend class registered as ``name``, imported on first use.

    Raises :class:`ScenarioError` for an unknown name and :class:`BackendUnavailable`
    (with the install hint) when its module cannot be imported.
    """
    if name in _CACHE:
        return _CACHE[name]
    targets = _targets()
    if name not in targets:
        raise ScenarioError(
            f"unknown backend '{name}' (known: {', '.join(sorted(targets))})", key="--backend"
        )
    target, hint, _ = targets[name]
    module_name, _, attr = target.partition(":")
    try:
        module = importlib.import_module(module_name)
        cls = getattr(module, attr)
    except Exception as exc:  # ImportError, or anything a broken plugin raises
        fix = f"; install it with: {hint}" if hint else ""
        raise BackendUnavailable(
            f"backend '{name}' is unavailable: {type(exc).__name__}: {exc}{fix}"
        ) from exc
    _CACHE[name] = cls
    return cls


def make_backend(name: str, **settings: Any):
    """An instance of backend ``name`` with constructor setting overrides."""
    return get_backend(name)(**settings)


def list_backends() -> list[BackendInfo]:
    """Every known backend with its availability, version, settings or import error."""
    infos = []
    for name, (target, _hint, origin) in sorted(_targets().items()):
        try:
            cls = get_backend(name)
        except BackendUnavailable as exc:
            infos.append(BackendInfo(name, target, False, error=str(exc), origin=origin))
            continue
        try:
            version = cls.version()
        except Exception as exc:
            infos.append(BackendInfo(name, target, False, error=f"version(): {exc}", origin=origin))
            continue
        settings = [
            {"name": s.name, "default": s.default, "unit": s.unit, "doc": s.doc}
            for s in getattr(cls, "settings", ())
        ]
        infos.append(BackendInfo(name, target, True, version=version, settings=settings, origin=origin))
    return infos
