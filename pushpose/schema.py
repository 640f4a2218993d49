"""The columns of ``pushpose run``'s tables, defined once (runner writes them, the report
reads them): name -> default for a missing optional column (``None``: required).

Units: angles deg (u in m for a line finger), lengths m, times s.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["METRIC_COLUMNS", "REFERENCE", "SAMPLE_COLUMNS", "TRAJECTORY_COLUMNS"]

REFERENCE = "analytic"
"""Name of the reference backend in ``samples`` and ``trajectories``."""

#: samples.csv: one row per scenario, sample and backend (the analytic reference included).
SAMPLE_COLUMNS: dict[str, Any] = {
    "scenario": None,
    "sample": None,
    "backend": None,
    "parameter": "",
    "value": math.nan,
    "status": "ok",
    "error": "",
    "u_end_deg": math.nan,
    "theta_end_deg": math.nan,
    "wall_time_s": math.nan,
    "penetration_max_m": math.nan,
    "tracking_error_max_m": math.nan,
    "events": "",
}
#: metrics.csv: one row per scenario, sample and engine, in this order (the contract's
#: columns first).
METRIC_COLUMNS: dict[str, Any] = {
    "scenario": None,
    "sample": None,
    "backend": None,
    "u_max_deg": math.nan,
    "theta_end_deg": math.nan,
    "position_end_m": math.nan,
    "sensitive": False,
    "within_tolerance": False,
    "status": "ok",
    "error": "",
    "parameter": "",
    "value": math.nan,
    "recipe": "",
    "u_rms_deg": math.nan,
    "contact_mismatch_fraction": math.nan,
    "u_end_deg": math.nan,
    "analytic_u_end_deg": math.nan,
    "sensitivity_deg_per_mm": math.nan,
    "events_change": False,
    "tolerance_u_max_deg": math.nan,
    "tolerance_theta_end_deg": math.nan,
    "tolerance_position_end_m": math.nan,
    "tolerance_contact_mismatch": math.nan,
    "include_sensitive": False,
    "penetration_max_m": math.nan,
    "tracking_error_max_m": math.nan,
    "wall_time_s": math.nan,
    "events": "",
    "analytic_events": "",
}
#: data/trajectories.parquet: every trajectory, tidy.
TRAJECTORY_COLUMNS: dict[str, Any] = {
    "scenario": None,
    "sample": None,
    "backend": None,
    "t": None,
    "finger_x": math.nan,
    "finger_y": math.nan,
    "x": math.nan,
    "y": math.nan,
    "theta": math.nan,
    "u": math.nan,
    "s": math.nan,
    "contact": "none",
    "normal_force": math.nan,
}
