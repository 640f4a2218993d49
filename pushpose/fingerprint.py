"""One fingerprint for every cached result, and numba's cache folder chosen from the source.

A cached result is keyed by everything that can change it (:func:`fingerprint`):

* the hash of the installed package's source files (:func:`source_hash`), not its version
  string, so any edit of the code that computes results invalidates what it computed;
* the engine's name and version (:func:`engine_identity`);
* every effective setting, and the sample's scenario (:func:`scenario_identity`);
* whatever else the caller passes (the study, its parameters, a format number).

The source hash covers ``pushpose`` (core), ``pushpose.analytic``, ``pushpose.engines`` and
``pushpose.studies``: the code that produces results. ``pushpose.reports`` only draws results
and the bundled scenarios are data (a scenario enters a key by its content), so editing
them keeps the caches.

numba's on-disk cache checks only each compiled function's own file, so an edit in a file a
kernel calls into (``analytic/friction.py`` under ``analytic/integrator.py``) would leave
old machine code running. :func:`configure_numba_cache` (called when ``pushpose`` is
imported, before any module imports numba) points ``NUMBA_CACHE_DIR`` at a folder named by
the hash of the compiled code's sources, so an edit starts a fresh cache and nothing is
ever deleted by hand. Folders: ``$PUSHPOSE_CACHE`` (default ``~/.cache/pushpose``)
``/numba/HASH``.

This module imports only the standard library: it runs at ``import pushpose``.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import json
import math
import os
import sys
from collections.abc import Iterable, Mapping
from dataclasses import asdict, is_dataclass
from functools import cache
from pathlib import Path
from typing import Any

__all__ = [
    "RESULT_PACKAGES",
    "cache_root",
    "configure_numba_cache",
    "engine_identity",
    "fingerprint",
    "numba_cache_dir",
    "scenario_identity",
    "source_hash",
]

#: The subpackages whose source decides results (hashed into every key).
RESULT_PACKAGES = ("pushpose", "pushpose.analytic", "pushpose.engines", "pushpose.studies")
#: The subpackages holding numba-compiled code, and so everything it can call (a compiled
#: function calls only compiled functions): numba's cache folder is named by their hash.
COMPILED_PACKAGES = ("pushpose.analytic", "pushpose.engines")


def cache_root() -> Path:
    """The user cache folder: ``$PUSHPOSE_CACHE``, else ``~/.cache/pushpose``."""
    env = os.environ.get("PUSHPOSE_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "pushpose"


def _package_dir(name: str) -> Path:
    """The folder of (sub)package ``name`` as installed, found without importing it."""
    if name == "pushpose":
        return Path(__file__).resolve().parent
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        raise ImportError(f"package {name} is not installed")
    return Path(next(iter(spec.submodule_search_locations))).resolve()


def _hash_packages(names: Iterable[str], exclude: Iterable[str] = ("pushpose.reports",)) -> str:
    """SHA-256 of every ``.py`` file under the packages ``names`` (nested packages too),
    each named by its module path, leaving out the packages ``exclude``."""
    skip = []
    for name in exclude:
        with contextlib.suppress(ImportError):
            skip.append(_package_dir(name))
    files: dict[str, Path] = {}
    for name in names:
        root = _package_dir(name)
        for path in root.rglob("*.py"):
            if "__pycache__" in path.parts or any(path.is_relative_to(s) for s in skip):
                continue
            rel = path.relative_to(root).with_suffix("").parts
            files.setdefault(".".join((name, *rel)), path)
    h = hashlib.sha256()
    for module in sorted(files):
        data = files[module].read_bytes()
        h.update(f"{module}\0{len(data)}\0".encode())
        h.update(data)
    return h.hexdigest()


@cache
def source_hash() -> str:
    """SHA-256 (hex) of the source files of :data:`RESULT_PACKAGES`, by package-relative
    name and content (so two copies of the same code agree wherever they are installed)."""
    return _hash_packages(RESULT_PACKAGES)


@cache
def compiled_source_hash() -> str:
    """SHA-256 (hex) of the source files of :data:`COMPILED_PACKAGES`."""
    return _hash_packages(COMPILED_PACKAGES)


def numba_cache_dir() -> Path:
    """numba's cache folder for this source: ``cache_root()/numba/HASH16``."""
    return cache_root() / "numba" / compiled_source_hash()[:16]


def configure_numba_cache() -> Path:
    """Point numba's on-disk cache at :func:`numba_cache_dir` (before numba is imported,
    through ``NUMBA_CACHE_DIR``; if it already is, through its live config too)."""
    folder = numba_cache_dir()
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    if "numba" in sys.modules:  # imported first by someone else: set the live config too
        from numba.core import config

        config.CACHE_DIR = str(folder)
    return folder


def _canonical(x: Any) -> Any:
    """A JSON-able, order-independent form of ``x`` (dataclasses, mappings, sequences,
    numpy scalars and arrays, paths); floats keep every bit (``repr``)."""
    if is_dataclass(x) and not isinstance(x, type):
        return _canonical(asdict(x))
    if isinstance(x, Mapping):
        return {str(k): _canonical(v) for k, v in sorted(x.items(), key=lambda kv: str(kv[0]))}
    if isinstance(x, list | tuple):
        return [_canonical(v) for v in x]
    if isinstance(x, set | frozenset):
        return sorted(_canonical(v) for v in x)
    if isinstance(x, bool | int | str) or x is None:
        return x
    if isinstance(x, float):
        return repr(x) if not math.isfinite(x) else x
    if isinstance(x, Path):
        return str(x)
    if hasattr(x, "tolist"):  # numpy scalar or array
        return _canonical(x.tolist())
    raise TypeError(f"cannot fingerprint a {type(x).__name__}")


def fingerprint(kind: str, **parts: Any) -> str:
    """The cache key (24 hex digits) of a result of ``kind`` computed from ``parts``, with
    the source hash of the installed package always included."""
    payload = {"kind": kind, "source": source_hash(), "parts": _canonical(parts)}
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:24]


@cache
def _engine_version(name: str) -> str:
    from pushpose.registry import get_backend

    return str(get_backend(name).version())


def engine_identity(name: str) -> dict[str, str]:
    """``{"name": ..., "version": ...}`` of backend ``name`` (its engine's version)."""
    return {"name": name, "version": _engine_version(name)}


def scenario_identity(sc: Any) -> dict[str, Any]:
    """The scenario's content as a key part, for one push: its file path is left out (content
    counts), and so is its ``[sweep]`` (a sample carries its swept value in its own fields; the
    sweep it came from does not change its push, and a key stays O(1) in the sweep's size)."""
    return _canonical(asdict(sc) | {"source": None, "sweep": None})
