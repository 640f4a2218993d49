"""The metrics table: one row per sample and engine, failures with their message.

Rows are green when the sample agrees within tolerance, red when it does not (or failed),
grey when it is exempt from the gate (sensitive, ran). A value beyond its tolerance is shown in bold red.
The error columns (u_max, u_rms, θ end, position end) are the engine against the analytic
push.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from pushpose.reports.base import Section
from pushpose.reports.data import ReportData, parse_events, value_axis
from pushpose.reports.html import fmt, render

__all__ = ["MetricsTableSection"]

HEADER = [
    "#",
    "{value}",
    "backend",
    "status",
    "u_max (deg)",
    "u_rms (deg)",
    "|Δθ| end (deg)",
    "Δpos end (mm)",
    "contact mismatch (of rows)",
    "sensitivity (deg/mm)",
    "sensitive",
    "within tolerance",
    "events, engine (s)",
    "events, analytic (s)",
    "penetration (mm)",
    "tracking error (mm)",
    "wall time (ms)",
]


def _events(text: str) -> list[str]:
    """An events column as lines ``"0.912 edge→vertex"`` (time dropped when unparsable)."""
    return [f"{fmt(t, 4)} {_kind(k)}" if math.isfinite(t) else _kind(k) for t, k in parse_events(text)]


def _sensitive(r: Mapping[str, Any]) -> str:
    if not r["sensitive"]:
        return "no"
    why = " (events change)" if r.get("events_change") else ""
    return f"yes{why}" + ("" if r["gated"] else ", exempt")


def _kind(kind: str) -> str:
    return kind.replace("_to_", "→").replace("_", " ")


def _row(r: Mapping[str, Any], scale: float) -> dict[str, Any]:
    """One table row for the template: its class, the leading cells, then either the
    error or the value cells (text, whether over its bound, the bound as text)."""
    ok = r["status"] == "ok"
    cls = "failed" if not ok else "sens" if not r["gated"] else "pass" if r["within_tolerance"] else "fail"
    lead = [str(int(r["sample"])), fmt(r["value"], 4, scale), r["backend"], r["status"]]
    if not ok:
        return {
            "cls": cls,
            "lead": lead,
            "error": r["error"] or "failed (no message)",
            "span": len(HEADER) - 4,
        }

    def num(col: str, tol_col: str | None = None, s: float = 1.0) -> dict[str, Any]:
        v = r[col]
        cell = {"kind": "num", "text": fmt(v, scale=s), "over": False, "bound": ""}
        if tol_col is not None:
            t = float(r[tol_col])
            if math.isfinite(t) and not (float(v) <= t):
                cell.update(over=True, bound=fmt(t, scale=s))
        return cell

    cells = [
        num("u_max_deg", "tolerance_u_max_deg"),
        num("u_rms_deg"),
        num("theta_end_deg", "tolerance_theta_end_deg"),
        num("position_end_m", "tolerance_position_end_m", 1e3),
        num("contact_mismatch_fraction", "tolerance_contact_mismatch"),
        num("sensitivity_deg_per_mm"),
        {"kind": "text", "text": _sensitive(r)},
        {"kind": "verdict", "ok": bool(r["within_tolerance"])},
        {"kind": "events", "lines": _events(r["events"])},
        {"kind": "events", "lines": _events(r["analytic_events"])},
        num("penetration_max_m", s=1e3),
        num("tracking_error_max_m", s=1e3),
        num("wall_time_s", s=1e3),
    ]
    return {"cls": cls, "lead": lead, "cells": cells}


class MetricsTableSection(Section):
    """Per scenario, a table of every (sample, engine) row of ``metrics``."""

    id = "metrics"
    title = "Metrics per sample"

    def get_context(self, data: ReportData) -> dict[str, Any]:
        order = {b: i for i, b in enumerate(data.backends)}
        tables = []
        for name in data.scenario_names:
            m = data.metrics[data.metrics["scenario"] == name]
            if not len(m):
                continue
            m = m.assign(_o=m["backend"].map(order)).sort_values(["sample", "_o"], kind="stable")
            parameter = next((p for p in m["parameter"] if p), "")
            tables.append(
                {"scenario": name, "parameter": parameter, "rows": m.drop(columns="_o").to_dict("records")}
            )
        return {"tables": tables, "recipes": data.recipes}

    def render(self, c: Mapping[str, Any]) -> str:
        tables = []
        for t in c["tables"]:
            label, scale = value_axis(t["parameter"], short=True)
            rows, last = [], None
            for r in t["rows"]:
                row = _row(r, scale)
                row["next"] = last is not None and r["sample"] != last
                last = r["sample"]
                rows.append(row)
            tables.append(
                {
                    "scenario": t["scenario"],
                    "header": [h.format(value=label if t["parameter"] else "value") for h in HEADER],
                    "rows": rows,
                    "failed": sum(1 for r in t["rows"] if r["status"] != "ok"),
                }
            )
        return render("metrics_table.html.j2", tables=tables, recipes=c["recipes"])
