"""The immutable result of one push: :class:`Trajectory` and its :class:`Event` list."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pushpose.atomic import atomic_write_text

__all__ = ["CONTACT_MODES", "CSV_COLUMNS", "Event", "Trajectory", "output_grid"]

Array = NDArray[np.float64]

CONTACT_MODES = ("edge", "vertex", "smooth", "none")
CSV_COLUMNS = ("t", "finger_x", "finger_y", "x", "y", "theta", "u", "s", "contact", "normal_force")


@dataclass(frozen=True)
class Event:
    """A change of contact during a push.

    ``kind`` is one of ``edge_to_vertex``, ``vertex_to_edge``, ``contact_lost``,
    ``recontact``, ``off_finger_end``, ``at_rest``, ``segment``; ``t`` in s; ``detail`` free text
    (for example ``"edge 0 -> vertex 1"``).
    """

    t: float
    kind: str
    detail: str = ""


def output_grid(duration: float, dt: float) -> np.ndarray:
    """The contract's output times: 0, dt, 2 dt, ..., and ``duration`` itself as the last
    row even when it is not a whole number of dt (s)."""
    n = max(1, round(duration / dt))
    if abs(n * dt - duration) > 1e-9 * duration:
        grid = np.arange(0.0, duration, dt)
        return np.append(grid[grid < duration - 1e-12 * duration], duration)
    return np.linspace(0.0, duration, n + 1)


def _frozen(a: Any, dtype: Any = float) -> NDArray[Any]:
    arr = np.array(a, dtype=dtype)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One push sampled on the output grid (n rows).

    Arrays: ``t`` (n,) s, increasing from 0; ``finger`` (n, 2) finger origin, m; ``pose``
    (n, 3) object centroid x, y (m) and orientation theta (deg, continuous); ``u`` (n,)
    contact on the finger (deg, or m for a line; NaN once contact is lost); ``s`` (n,) contact
    on the object boundary in [0, perimeter), m (NaN without contact); ``contact`` (n,) one of
    :data:`CONTACT_MODES`; ``normal_force`` (n,) N. ``events`` are the contact changes,
    ``extra`` further per-row columns (n,) a backend reports (the analytic model's
    ``tangential_force`` in N and ``finger_contact`` "stick"/"slide"), and ``meta`` what the
    backend records (version, settings, wall time, penetration...).
    The arrays are read-only; the checks in ``__post_init__`` keep every trajectory sane.
    """

    t: Array
    finger: Array
    pose: Array
    u: Array
    s: Array
    contact: NDArray[Any]
    normal_force: Array
    backend: str
    scenario: str
    events: tuple[Event, ...] = ()
    meta: Mapping[str, Any] = field(default_factory=dict)
    extra: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(np.asarray(self.t))
        shapes = {
            "t": (n,),
            "finger": (n, 2),
            "pose": (n, 3),
            "u": (n,),
            "s": (n,),
            "contact": (n,),
            "normal_force": (n,),
        }
        for name, shape in shapes.items():
            arr = _frozen(getattr(self, name), dtype=object if name == "contact" else float)
            if arr.shape != shape:
                raise ValueError(f"Trajectory.{name} has shape {arr.shape}, expected {shape}")
            object.__setattr__(self, name, arr)
        if n == 0:
            raise ValueError("Trajectory needs at least one row")
        if np.any(np.diff(self.t) <= 0):
            raise ValueError("Trajectory.t must be strictly increasing")
        bad = set(self.contact) - set(CONTACT_MODES)
        if bad:
            raise ValueError(f"Trajectory.contact has unknown modes {sorted(bad)}")
        extra = {}
        for name, col in dict(self.extra).items():
            arr = np.array(col)
            if arr.shape != (n,) or name in CSV_COLUMNS:
                raise ValueError(f"Trajectory.extra[{name!r}] must be a new column of shape ({n},)")
            arr.setflags(write=False)
            extra[name] = arr
        object.__setattr__(self, "extra", MappingProxyType(extra))
        object.__setattr__(self, "events", tuple(self.events))
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))

    def __len__(self) -> int:
        return len(self.t)

    @property
    def theta(self) -> Array:
        """Orientation, deg (continuous)."""
        return self.pose[:, 2]

    @property
    def in_contact(self) -> NDArray[np.bool_]:
        return self.contact != "none"

    def columns(self) -> dict[str, NDArray[Any]]:
        """The contract's CSV columns in order (each (n,)), then the backend's extra columns."""
        return {
            "t": self.t,
            "finger_x": self.finger[:, 0],
            "finger_y": self.finger[:, 1],
            "x": self.pose[:, 0],
            "y": self.pose[:, 1],
            "theta": self.pose[:, 2],
            "u": self.u,
            "s": self.s,
            "contact": self.contact,
            "normal_force": self.normal_force,
            **dict(self.extra),
        }

    def to_dataframe(self):
        """The rows as a pandas DataFrame: :meth:`columns`, text columns as str."""
        import pandas as pd

        return pd.DataFrame(
            {k: (v.astype(str) if v.dtype == object else v) for k, v in self.columns().items()}
        )

    def to_csv(self, path: str | Path) -> None:
        """Write the contract's CSV atomically (the file appears whole or not at all).

        Written with the standard library (no pandas import on the command line's path):
        numbers with 12 significant digits, empty cells for NaN."""
        import csv
        import io

        columns = self.columns()

        def cell(v: Any) -> str:
            if isinstance(v, str):
                return v
            f = float(v)
            return "" if math.isnan(f) else f"{f:.12g}"

        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(columns)
        for i in range(len(self.t)):
            writer.writerow([cell(col[i]) for col in columns.values()])
        atomic_write_text(Path(path), buf.getvalue())

    def events_of(self, kind: str) -> list[Event]:
        return [e for e in self.events if e.kind == kind]

    def summary(self) -> dict[str, Any]:
        """A few end-of-push figures, for logs."""
        return {
            "backend": self.backend,
            "scenario": self.scenario,
            "t_end": float(self.t[-1]),
            "u_end": float(self.u[-1]) if math.isfinite(self.u[-1]) else None,
            "theta_end_deg": float(self.pose[-1, 2]),
            "events": [(e.t, e.kind) for e in self.events],
        }
