"""The metrics table: one row per sample and engine, failures with their message.

Rows are green when the sample agrees within tolerance, red when it does not (or failed),
grey when it is sensitive (not gated). A value beyond its tolerance is shown in bold red.
The error columns (u_max, u_rms, θ end, position end) are the engine against the analytic
push.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from pushpose.reports.base import Section
from pushpose.reports.data import ReportData, parse_events, value_axis
from pushpose.reports.html import esc, fmt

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
    "sensitivity (deg/mm)",
    "sensitive",
    "within tolerance",
    "events, engine (s)",
    "events, analytic (s)",
    "penetration (mm)",
    "tracking error (mm)",
    "wall time (ms)",
]


def _events_html(text: str) -> str:
    evs = parse_events(text)
    if not evs:
        return '<span class="muted">–</span>'
    return "<br>".join(f"{fmt(t, 4)} {esc(_kind(k))}" if math.isfinite(t) else esc(_kind(k)) for t, k in evs)


def _sensitive(r: Mapping[str, Any]) -> str:
    if not r["sensitive"]:
        return "no"
    why = " (events change)" if r.get("events_change") else ""
    return f"yes{why}" + ("" if r["gated"] else ", not gated")


def _kind(kind: str) -> str:
    return kind.replace("_to_", "→").replace("_", " ")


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
        return {"tables": tables}

    @staticmethod
    def _row(r: Mapping[str, Any], scale: float) -> tuple[str, str]:
        ok = r["status"] == "ok"
        cls = (
            "failed" if not ok else "sens" if not r["gated"] else "pass" if r["within_tolerance"] else "fail"
        )
        lead = [str(int(r["sample"])), fmt(r["value"], 4, scale), esc(r["backend"]), esc(r["status"])]
        tds = [f"<td>{x}</td>" for x in lead]
        if not ok:
            tds.append(
                f'<td class="err" colspan="{len(HEADER) - 4}">{esc(r["error"] or "failed (no message)")}</td>'
            )
            return cls, "".join(tds)

        def num(col: str, tol_col: str | None = None, s: float = 1.0) -> str:
            v = r[col]
            over = ""
            if tol_col is not None:
                t = float(r[tol_col])
                if math.isfinite(t) and math.isfinite(float(v)) and abs(float(v)) > t:
                    over = f' class="over" title="tolerance {fmt(t, scale=s)}"'
            return f"<td{over}>{fmt(v, scale=s)}</td>"

        tds += [
            num("u_max_deg", "tolerance_u_max_deg"),
            num("u_rms_deg"),
            num("theta_end_deg", "tolerance_theta_end_deg"),
            num("position_end_m", "tolerance_position_end_m", 1e3),
            num("sensitivity_deg_per_mm"),
            f"<td>{_sensitive(r)}</td>",
            f"<td>{'yes' if r['within_tolerance'] else '<b>no</b>'}</td>",
            f'<td class="ev">{_events_html(r["events"])}</td>',
            f'<td class="ev">{_events_html(r["analytic_events"])}</td>',
            num("penetration_max_m", s=1e3),
            num("tracking_error_max_m", s=1e3),
            num("wall_time_s", s=1e3),
        ]
        return cls, "".join(tds)

    def render(self, c: Mapping[str, Any]) -> str:
        if not c["tables"]:
            return '<p class="muted">No engine metrics.</p>'
        out = [
            '<p class="note">Green: within tolerance; red: outside tolerance or failed '
            "(with the error); grey: sensitive, not gated. Bold red values exceed their "
            "tolerance (hover for it). Errors are engine against analytic.</p>"
        ]
        for t in c["tables"]:
            label, scale = value_axis(t["parameter"], short=True)
            header = [h.format(value=label if t["parameter"] else "value") for h in HEADER]
            head = "".join(f"<th>{esc(h)}</th>" for h in header)
            body, last = [], None
            for r in t["rows"]:
                cls, tds = self._row(r, scale)
                if last is not None and r["sample"] != last:
                    cls += " next"
                last = r["sample"]
                body.append(f'<tr class="{cls}">{tds}</tr>')
            n_bad = sum(1 for r in t["rows"] if r["status"] != "ok")
            out.append(
                f"<details open><summary>{esc(t['scenario'])}: {len(t['rows'])} rows, "
                f'{n_bad} failed</summary><div class="scroll"><table><thead><tr>{head}'
                f"</tr></thead><tbody>{''.join(body)}</tbody></table></div></details>"
            )
        return "".join(out)
