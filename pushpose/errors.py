"""Typed errors shared by every part of pushpose.

The CLI maps them to exit codes: :class:`ScenarioError` (bad input) is exit 2,
:class:`BackendError` (a backend failed while running a valid scenario) is exit 1.
"""

from __future__ import annotations

__all__ = [
    "BackendError",
    "BackendUnavailable",
    "PushposeError",
    "ScenarioError",
]


class PushposeError(Exception):
    """Base class of all pushpose errors."""


class ScenarioError(PushposeError, ValueError):
    """A scenario file or command line is invalid.

    The message is one line naming the file, the key and the reason, for example
    ``triangle.toml: object.vertices: polygon is not convex``.
    """

    def __init__(self, reason: str, *, file: str | None = None, key: str | None = None):
        self.file = file
        self.key = key
        self.reason = reason
        parts = [p for p in (file, key) if p]
        super().__init__(": ".join([*parts, reason]))


class BackendUnavailable(PushposeError):
    """A backend is known by name but cannot be imported (missing package, broken plugin)."""


class BackendError(PushposeError, RuntimeError):
    """A backend failed on a valid scenario: it diverged, lost contact, or went unstable.

    ``kind`` is a short machine-readable tag (``"nan"``, ``"penetration"``, ``"lost_contact"``,
    ``"unstable"``, ``"numerical"``); ``t`` is the simulated time of the failure in seconds.
    """

    def __init__(self, message: str, *, kind: str = "numerical", t: float | None = None):
        self.kind = kind
        self.t = t
        super().__init__(message)
