"""The bundled scenario files (``*.toml`` beside this module), found as package resources.

The one place that resolves a bundled scenario's file; the studies and the CLI ask here.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["bundled_path", "bundled_paths"]


def bundled_path(name: str) -> Path:
    """The file of the bundled scenario ``name`` (a file name such as ``"hexagon.toml"``; no
    check that it exists). The package is installed as files (``package-dir``), so the path
    stays valid after the call."""
    return Path(str(resources.files(__name__).joinpath(name)))


def bundled_paths() -> list[Path]:
    """Every bundled scenario file (``*.toml``), sorted by file name."""
    entries = [e for e in resources.files(__name__).iterdir() if e.name.endswith(".toml")]
    return [Path(str(e)) for e in sorted(entries, key=lambda e: e.name)]
