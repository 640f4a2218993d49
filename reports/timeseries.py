"""u(t) of every backend for a few chosen samples, and each engine's pose error over time.

The error is taken on the analytic push's time grid (the engine's trajectory interpolated
onto it): |Δu|, |Δθ| and the centroid distance. Event times (from ``samples.events``) are
ticks on the u(t) panel.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from pushpose.reports.base import Section
from pushpose.reports.data import REFERENCE, ReportData, parse_events
from pushpose.reports.html import fmt, render

__all__ = ["TimeSeriesSection"]


def _event_labels(events: list[tuple[float, str]], min_gap: float) -> list[tuple[float, str]]:
    """(time, label) per group of events less than ``min_gap`` s after the group's previous one,
    labelled at the group's first time with the kinds in order, one line each (rotated, the
    lines stand side by side left of the tick instead of running down into the curve)."""
    groups: list[tuple[float, float, list[str]]] = []
    for t, kind in sorted(events, key=lambda e: e[0]):
        name = kind.replace("_", " ")
        if groups and t - groups[-1][1] < min_gap:
            first, _, names = groups[-1]
            groups[-1] = (first, t, names if name in names else [*names, name])
        else:
            groups.append((t, t, [name]))
    return [(first, "\n".join(names)) for first, _, names in groups]


class TimeSeriesSection(Section):
    """Contact u(t) overlays and pose error against time for the chosen samples."""

    id = "time"
    title = "Contact and pose error over time"

    def get_context(self, data: ReportData) -> dict[str, Any]:
        items = []
        for ch in data.chosen:
            pushes, events, status = {}, {}, {}
            for b in data.backends:
                tr = data.trajectory(ch.scenario, ch.sample, b)
                if tr is not None:
                    pushes[b] = {"t": tr["t"].to_numpy(float), "u": tr["u"].to_numpy(float)}
                row = data.sample_row(ch.scenario, ch.sample, b)
                if row is not None:
                    events[b] = [e for e in parse_events(row["events"]) if math.isfinite(e[0])]
                    status[b] = (row["status"], row["error"])
            if not pushes:
                continue
            errors = {
                b: {k: e[k].to_numpy(float) for k in e.columns}
                for b, e in data.pose_errors(ch.scenario, ch.sample).items()
            }
            m = data.metrics
            mrows = m[(m["scenario"] == ch.scenario) & (m["sample"] == ch.sample)]
            tol = {
                r["backend"]: {
                    "u": float(r["tolerance_u_max_deg"]),
                    "theta": float(r["tolerance_theta_end_deg"]),
                    "pos_mm": 1e3 * float(r["tolerance_position_end_m"]),
                    "u_max": float(r["u_max_deg"]),
                }
                for _, r in mrows.iterrows()
            }
            items.append(
                {
                    "label": ch.label,
                    "role": ch.role,
                    "pushes": pushes,
                    "u_unit": data.u_unit(ch.scenario),
                    "events": events,
                    "status": status,
                    "errors": errors,
                    "tol": tol,
                    "sensitive": bool(mrows["sensitive"].any()),
                    "gated": bool(mrows["gated"].all()) if len(mrows) else True,
                }
            )
        return {"items": items, "backends": data.backends}

    def render(self, c: Mapping[str, Any]) -> str:
        if not c["items"]:
            return render("timeseries.html.j2", figures=[])
        from pushpose.reports.figures import backend_styles, figure, png_data_uri

        styles = backend_styles(c["backends"])
        out = []
        for it in c["items"]:
            fig, axes = figure(9.6, 4.9, nrows=2, ncols=2)
            ax_u, ax_du, ax_dth, ax_dp = axes[0, 0], axes[0, 1], axes[1, 0], axes[1, 1]
            for b, p in it["pushes"].items():
                st = styles[b]
                ax_u.plot(p["t"], p["u"], lw=1.8 if b == REFERENCE else 1.3, label=b, **st.line())
            ymin, ymax = ax_u.get_ylim()
            x0, x1 = ax_u.get_xlim()
            for b, evs in it["events"].items():
                st = styles.get(b)
                if st is None:
                    continue
                for t, _kind in evs:
                    ax_u.axvline(t, color=st.color, lw=0.7, ls=st.linestyle, alpha=0.6)
                if b == REFERENCE:
                    # events closer than a label's width share one label, a line per event
                    for t, text in _event_labels(evs, 0.035 * (x1 - x0)):
                        ax_u.annotate(
                            text,
                            (t, 1.0),
                            xycoords=("data", "axes fraction"),
                            xytext=(-2, -3),
                            textcoords="offset points",
                            rotation=90,
                            ha="right",
                            va="top",
                            fontsize=6.5,
                            color="0.3",
                        )
            failed = [b for b, (s, _) in it["status"].items() if s != "ok"]
            for b in failed:
                if b not in it["pushes"]:
                    ax_u.plot([], [], color=styles[b].color, ls="none", marker="x", label=f"{b} (failed)")
            ax_u.set_ylim(ymin, ymax)
            ax_u.set_xlabel("t (s)")
            ax_u.set_ylabel(f"u ({it['u_unit']})")
            ax_u.set_title("contact on the finger u(t); ticks: events")
            if ax_u.get_legend_handles_labels()[0]:
                ax_u.legend(loc="best")
            panels = (
                (ax_du, "du_deg", f"|Δu| ({it['u_unit']})", "u"),
                (ax_dth, "dtheta_deg", "|Δθ| (deg)", "theta"),
                (ax_dp, "dpos_mm", "centroid distance (mm)", "pos_mm"),
            )
            for ax, key, ylabel, tkey in panels:
                top, tols = 0.0, []
                for b, e in it["errors"].items():
                    st = styles[b]
                    ax.plot(e["t"], e[key], lw=1.2, label=b, **st.line())
                    finite = e[key][np.isfinite(e[key])]
                    top = max(top, float(finite.max()) if len(finite) else 0.0)
                    tol = it["tol"].get(b, {}).get(tkey, math.nan)
                    if math.isfinite(tol):
                        tols.append(tol)
                        ax.axhline(tol, color=st.color, lw=0.8, ls=(0, (6, 3)), alpha=0.7)
                ax.set_ylabel(ylabel)
                ax.set_xlabel("t (s)")
                if tols and top > 0 and min(tols) > 4 * top:
                    # tolerances far above the errors: zoom on the errors, say so
                    ax.set_ylim(0, 1.25 * top)
                    listed = ", ".join(fmt(t) for t in sorted(set(tols)))
                    ax.text(
                        0.99,
                        0.97,
                        f"tolerance {listed}: above the scale",
                        transform=ax.transAxes,
                        ha="right",
                        va="top",
                        fontsize=7,
                        color="0.35",
                    )
                else:
                    ax.set_ylim(bottom=0)
            ax_du.set_title("engine − analytic (thin dashed: tolerance)")
            if it["errors"]:
                ax_du.legend(loc="upper left")
            fig.suptitle(it["label"], fontsize=10)
            uri = png_data_uri(fig)
            out.append(
                {
                    "uri": uri,
                    "label": it["label"],
                    "u_max": [(b, t["u_max"]) for b, t in it["tol"].items()],
                    "failed": [(b, err) for b, (s, err) in it["status"].items() if s != "ok"],
                    "sensitive": it["sensitive"],
                    "gated": it["gated"],
                }
            )
        return render("timeseries.html.j2", figures=out)
