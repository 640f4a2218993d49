"""The gate's documented exclusions: (scenario, engine backend) pairs run but not held to
their tolerance.

A pair is listed in a TOML file (``pushpose regress --not-gated FILE``)::

    [[not_gated]]
    scenario = "heldout-07-polygon"       # the scenario's name
    backend = "bullet"
    reason = "Bullet's default misses the held-out tolerance here (first run: ...)"

The samples of a listed pair still run, their agreement is printed on a ``NOT GATED`` line
each run (and counted in the summary), a push that fails is still a failure (a crash is
never a skip) and a metric that grows beyond the baseline still fails the gate: only the
pair's absolute tolerance is lifted. This is for an engine measured to miss a scenario at
its defaults, so it is gated against regressions without widening anyone's tolerance.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from pushpose.errors import ScenarioError

__all__ = ["NotGated", "load_not_gated"]

_KEYS = ("scenario", "backend", "reason")


@dataclass(frozen=True)
class NotGated:
    """One excluded pair: scenario name, backend name and the one-line reason."""

    scenario: str
    backend: str
    reason: str


def load_not_gated(path: Path) -> dict[tuple[str, str], NotGated]:
    """The pairs listed in ``path``, keyed by (scenario, backend).

    Bad input (unreadable file, a missing, unknown or empty key, a backend no registry knows,
    a pair listed twice) is a
    :class:`~pushpose.errors.ScenarioError` naming the file and key.
    """
    from pushpose.registry import backend_names

    file = str(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ScenarioError("no such file", file=file, key="--not-gated") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ScenarioError(f"unreadable: {exc}", file=file) from None
    extra = sorted(set(data) - {"not_gated"})
    if extra:
        raise ScenarioError("unknown table (only [[not_gated]] entries)", file=file, key=extra[0])
    entries = data.get("not_gated", [])
    if not isinstance(entries, list):
        raise ScenarioError("must be an array of tables ([[not_gated]])", file=file, key="not_gated")
    out: dict[tuple[str, str], NotGated] = {}
    for i, entry in enumerate(entries):
        where = f"not_gated[{i}]"
        if not isinstance(entry, dict):
            raise ScenarioError("must be a table", file=file, key=where)
        unknown = sorted(set(entry) - set(_KEYS))
        if unknown:
            raise ScenarioError("unknown key", file=file, key=f"{where}.{unknown[0]}")
        for k in _KEYS:
            v = entry.get(k)
            if not isinstance(v, str) or not v.strip():
                raise ScenarioError("missing or empty (a non-empty string)", file=file, key=f"{where}.{k}")
            if "\n" in v:
                raise ScenarioError("must be one line", file=file, key=f"{where}.{k}")
        if entry["backend"] not in backend_names():
            raise ScenarioError(
                f"unknown backend '{entry['backend']}' (known: {', '.join(backend_names())})",
                file=file,
                key=f"{where}.backend",
            )
        pair = (entry["scenario"], entry["backend"])
        if pair in out:
            raise ScenarioError(f"{pair[0]} on {pair[1]} is listed twice", file=file, key=where)
        out[pair] = NotGated(*pair, entry["reason"].strip())
    return out
