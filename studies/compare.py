"""Engine-against-analytic agreement metrics and the analytic model's sensitivity."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from pushpose.errors import BackendError
from pushpose.scenario import TOLERANCE_KEYS, Scenario

__all__ = [
    "DEFAULT_TOLERANCE",
    "SENSITIVITY_STEP_M",
    "SENSITIVITY_THRESHOLD_DEG_PER_MM",
    "TOLERANCE_METRIC",
    "Sensitivity",
    "agreement",
    "angle_gap_deg",
    "final_contact",
    "sensitivity",
    "tolerance_for",
]

#: Bounds used when a scenario's [tolerance] table does not give them. ``contact_mismatch``
#: bounds :func:`agreement`'s ``contact_mismatch_fraction``: 0.02 is two output rows of a
#: 101-row push, which lets an engine lose (or keep) contact one row before or after the
#: analytic model does, and no more.
DEFAULT_TOLERANCE = {
    "u_max_deg": 1.0,
    "theta_end_deg": 1.0,
    "position_end_m": 0.002,
    "contact_mismatch": 0.02,
}

#: metrics.csv column each tolerance bounds (``tolerance_KEY`` holds the bound).
TOLERANCE_METRIC = {
    "u_max_deg": "u_max_deg",
    "theta_end_deg": "theta_end_deg",
    "position_end_m": "position_end_m",
    "contact_mismatch": "contact_mismatch_fraction",
}

#: A sample is ``sensitive`` when its final contact moves by more than this per mm of s0:
#: an engine whose effective initial contact is off by 0.1 mm (about the penetration and
#: support-point resolution of the engines here) would then miss by over 0.5 deg through no
#: fault of its contact or friction model.
SENSITIVITY_THRESHOLD_DEG_PER_MM = 5.0
#: Half-width of the central difference in s0, m.
SENSITIVITY_STEP_M = 2e-4


def tolerance_for(scenario: Scenario, backend: str) -> dict[str, float]:
    """The agreement bounds for ``backend``: defaults, the [tolerance] table, its override."""
    tol = dict(DEFAULT_TOLERANCE)
    for key in TOLERANCE_KEYS:
        if key in scenario.tolerance:
            tol[key] = float(scenario.tolerance[key])
    override = scenario.tolerance.get(backend)
    if isinstance(override, Mapping):
        tol.update({k: float(v) for k, v in override.items()})
    return tol


def final_contact(traj: pd.DataFrame) -> float:
    """The last u while in contact (deg, or m for a line): the paper's "final contact"."""
    u = traj.loc[traj["contact"] != "none", "u"]
    return float(u.iloc[-1]) if len(u) else math.nan


def angle_gap_deg(a: float, b: float) -> float:
    """|a - b| for angles in degrees, modulo one turn: in [0, 180]."""
    return float(abs((a - b + 180.0) % 360.0 - 180.0))


def _aligned(ref: pd.DataFrame, eng: pd.DataFrame) -> pd.DataFrame:
    a = ref.assign(tk=np.round(ref["t"].to_numpy() * 1e6).astype(np.int64))
    b = eng.assign(tk=np.round(eng["t"].to_numpy() * 1e6).astype(np.int64))
    return a.merge(b, on="tk", suffixes=("_a", "_e"))


def agreement(ref: pd.DataFrame, eng: pd.DataFrame) -> dict[str, float]:
    """Compare an engine trajectory with the analytic one (contract CSV columns).

    On the rows both trajectories have (same ``t`` to 1 us): ``u_max_deg``/``u_rms_deg``
    over the rows where both are in contact; ``contact_mismatch_fraction``, the fraction of
    rows where exactly one of the two is in contact (0 to 1; u is not compared there, so
    this is what catches an engine that drops or keeps the object when the model does
    not); ``theta_end_deg`` (|dtheta| modulo 360 deg) and ``position_end_m`` at the last
    common row. Units: deg (m for a line finger's u), m. All NaN with no common row.
    """
    m = _aligned(ref, eng)
    if m.empty:
        return dict.fromkeys(
            ("u_max_deg", "u_rms_deg", "theta_end_deg", "position_end_m", "contact_mismatch_fraction"),
            math.nan,
        )
    in_a = (m["contact_a"] != "none").to_numpy()
    in_e = (m["contact_e"] != "none").to_numpy()
    both = in_a & in_e
    du = np.abs(m.loc[both, "u_e"].to_numpy() - m.loc[both, "u_a"].to_numpy())
    last = m.iloc[-1]
    return {
        "u_max_deg": float(du.max()) if du.size else math.nan,
        "u_rms_deg": float(np.sqrt(np.mean(du**2))) if du.size else math.nan,
        "theta_end_deg": angle_gap_deg(float(last["theta_e"]), float(last["theta_a"])),
        "position_end_m": float(math.hypot(last["x_e"] - last["x_a"], last["y_e"] - last["y_a"])),
        "contact_mismatch_fraction": float(np.mean(in_a != in_e)),
    }


@dataclass(frozen=True)
class Sensitivity:
    """d u_end / d s0 of the analytic model (deg per mm; m per mm for a line finger), the
    same for theta, whether the contact-event sequence changes within +-step, and the flag."""

    du_ds0_deg_per_mm: float
    dtheta_ds0_deg_per_mm: float
    events_change: bool
    sensitive: bool

    @property
    def value(self) -> float:
        return max(abs(self.du_ds0_deg_per_mm), abs(self.dtheta_ds0_deg_per_mm))


def sensitivity(
    scenario: Scenario,
    *,
    step: float = SENSITIVITY_STEP_M,
    threshold: float = SENSITIVITY_THRESHOLD_DEG_PER_MM,
    settings: Mapping[str, Any] | None = None,
) -> Sensitivity:
    """Measure the analytic outcome's sensitivity to s0 by a central difference of +-``step``.

    A failed neighbour push, or a change of the sequence of contact events between the two
    neighbours, also makes the sample sensitive.
    """
    from pushpose.analytic.backend import solution_to_trajectory
    from pushpose.analytic.model import build_model
    from pushpose.analytic.solve import solve_push
    from pushpose.geometry import make_object

    perimeter = make_object(scenario.object).perimeter
    ends = []
    kinds = []
    for sign in (-1.0, 1.0):
        s0 = (scenario.start.s0 + sign * step) % perimeter
        try:
            sol = solve_push(build_model(scenario, s0=s0), **dict(settings or {}))
        except (BackendError, ValueError):
            return Sensitivity(math.inf, math.inf, True, True)
        tr = solution_to_trajectory(sol)
        ends.append((final_contact(tr.to_dataframe()), tr.theta[-1], len(tr)))
        kinds.append(tuple(e.kind for e in tr.events))
    (u1, th1, n1), (u2, th2, n2) = ends
    du = (u2 - u1) / (2 * step * 1e3)
    dth = (th2 - th1) / (2 * step * 1e3)
    change = kinds[0] != kinds[1] or n1 != n2
    if not (math.isfinite(du) and math.isfinite(dth)):
        return Sensitivity(math.inf, math.inf, change, True)
    flag = change or max(abs(du), abs(dth)) > threshold
    return Sensitivity(float(du), float(dth), change, bool(flag))
