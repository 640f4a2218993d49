"""Engine error against the analytic sensitivity: is an engine's disagreement explained by
how sensitive the push is?

Per scenario, u_max_deg of every engine sample against the analytic model's
sensitivity_deg_per_mm (log-log), with each engine's u_max tolerance (horizontal) and the
sensitivity threshold (vertical). Samples right of the threshold are not gated.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from pushpose.reports.base import Section
from pushpose.reports.data import ReportData
from pushpose.reports.html import fmt, render

__all__ = ["SensitivitySection"]


class SensitivitySection(Section):
    """u_max against sensitivity, per engine, with the tolerance and threshold lines."""

    id = "sensitivity"
    title = "Engine error against analytic sensitivity"

    def get_context(self, data: ReportData) -> dict[str, Any]:
        plots = []
        threshold = data.provenance.get("sensitivity_threshold_deg_per_mm")
        threshold = float(threshold) if threshold is not None else math.nan
        for name in data.scenario_names:
            m = data.metrics[data.metrics["scenario"] == name]
            if not len(m):
                continue
            series = {}
            for b in data.engines:
                r = m[m["backend"] == b]
                if not len(r):
                    continue
                ok = (r["status"] == "ok").to_numpy()
                series[b] = {
                    "sens": np.abs(r["sensitivity_deg_per_mm"].to_numpy(float)),
                    "u_max": r["u_max_deg"].to_numpy(float),
                    "ok": ok,
                    "sensitive": r["sensitive"].to_numpy(bool),
                    "events_change": (
                        r["events_change"].fillna(False).to_numpy(bool)
                        if "events_change" in r
                        else np.zeros(len(r), bool)
                    ),
                    "within": r["within_tolerance"].to_numpy(bool),
                    "tol": sorted({float(x) for x in r["tolerance_u_max_deg"] if math.isfinite(float(x))}),
                    "failed": int((~ok).sum()),
                }
            plots.append({"scenario": name, "series": series})
        return {"plots": plots, "threshold": threshold, "backends": data.backends}

    def render(self, c: Mapping[str, Any]) -> str:
        if not c["plots"]:
            return render("sensitivity.html.j2", figures=[])
        from pushpose.reports.figures import backend_styles, figure, png_data_uri

        styles = backend_styles(c["backends"])
        thr = c["threshold"]
        out = []
        for p in c["plots"]:
            fig, ax = figure(9.0, 4.3)
            allx = np.concatenate([s["sens"][s["ok"]] for s in p["series"].values()] or [[]])
            ally = np.concatenate([s["u_max"][s["ok"]] for s in p["series"].values()] or [[]])
            pos_x = allx[np.isfinite(allx) & (allx > 0)]
            pos_y = ally[np.isfinite(ally) & (ally > 0)]
            floor_x = pos_x.min() / 3 if len(pos_x) else 1e-3
            floor_y = pos_y.min() / 3 if len(pos_y) else 1e-4
            notes = []
            for b, s in p["series"].items():
                st = styles[b]
                ok = s["ok"] & np.isfinite(s["u_max"]) & np.isfinite(s["sens"])
                x = np.maximum(s["sens"], floor_x)
                y = np.maximum(s["u_max"], floor_y)
                events = s["sensitive"] & s["events_change"]
                for mask, fill, lab in (
                    (ok & ~s["sensitive"], "full", b),
                    (ok & s["sensitive"] & ~events, "none", f"{b} (sensitive)"),
                    (ok & events, "left", f"{b} (sensitive: the contact events change)"),
                ):
                    if mask.any():
                        ax.plot(
                            x[mask],
                            y[mask],
                            ls="none",
                            marker=st.marker,
                            ms=5,
                            color=st.color,
                            mfc="none" if fill == "none" else st.color,
                            fillstyle="full" if fill == "none" else fill,
                            alpha=0.85,
                            label=lab,
                            zorder=st.zorder,
                        )
                n_events = int((ok & events & (s["sens"] <= thr)).sum()) if math.isfinite(thr) else 0
                if n_events:
                    notes.append(
                        f"{n_events} {b} sample(s) left of the threshold are sensitive because "
                        "the sequence of contact events changes within ±0.2 mm of s0"
                    )
                for tol in s["tol"]:
                    ax.axhline(tol, color=st.color, ls="--", lw=1.1, label=f"{b} tolerance {fmt(tol)}°")
                if s["failed"]:
                    notes.append(f"{s['failed']} failed {b} push(es) not shown")
            if math.isfinite(thr) and thr > 0:
                ax.axvline(thr, color="0.3", ls=":", lw=1.3, label=f"sensitivity threshold {fmt(thr)} deg/mm")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("analytic sensitivity |∂u_end/∂s0| (deg/mm)")
            ax.set_ylabel("engine u_max error (deg)")
            ax.set_title(f"{p['scenario']}: engine error against sensitivity")
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7.5)
            uri = png_data_uri(fig)
            out.append({"uri": uri, "scenario": p["scenario"], "notes": notes})
        return render("sensitivity.html.j2", figures=out)
