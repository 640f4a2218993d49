"""Figure 5 of the paper, per swept scenario: the final contact u against the swept value.

The analytic model is the solid reference line, each engine a set of markers; sensitive
samples sit on grey bands, failed pushes are crosses along the bottom. A lower panel shows
each engine's u_max error against the tolerance. For an s0 sweep on a polygon the vertices
are marked with dotted lines.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from pushpose.reports.base import Section
from pushpose.reports.data import REFERENCE, ReportData, value_axis
from pushpose.reports.html import render

__all__ = ["SweepSection"]


def _last_finite(v: np.ndarray) -> float:
    f = v[np.isfinite(v)]
    return float(f[-1]) if len(f) else math.nan


def _bands(values: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Intervals around the masked values reaching halfway to their neighbours."""
    order = np.argsort(values)
    v, m = values[order], mask[order]
    if len(v) == 0:
        return []
    mid = (v[1:] + v[:-1]) / 2
    step = float(np.median(np.diff(v))) if len(v) > 1 else 1.0
    lo = np.concatenate([[v[0] - step / 2], mid])
    hi = np.concatenate([mid, [v[-1] + step / 2]])
    return [(float(a), float(b)) for a, b, k in zip(lo, hi, m, strict=True) if k]


class SweepSection(Section):
    """Final contact u_end against the swept value, every backend, per swept scenario."""

    id = "sweep"
    title = "Final contact across the sweep"

    def get_context(self, data: ReportData) -> dict[str, Any]:
        plots = []
        for name in data.scenario_names:
            s = data.samples[data.samples["scenario"] == name]
            if not len(s) or s["sample"].nunique() < 2 or not (s["parameter"] != "").any():
                continue
            parameter = str(s.loc[s["parameter"] != "", "parameter"].iloc[0])
            label, scale = value_axis(parameter)
            curves = {}
            for b in data.backends:
                rows = s[s["backend"] == b].sort_values("sample")
                if not len(rows):
                    continue
                u = rows["u_end_deg"].to_numpy(float).copy()
                ok = (rows["status"] == "ok").to_numpy()
                # an ok push without a final contact (lost): its last contact
                for i in np.flatnonzero(ok & ~np.isfinite(u)):
                    tr = data.trajectory(name, int(rows["sample"].iloc[i]), b)
                    if tr is not None:
                        u[i] = _last_finite(tr["u"].to_numpy(float))
                curves[b] = {"x": rows["value"].to_numpy(float) * scale, "u": u, "ok": ok}
            m = data.metrics[data.metrics["scenario"] == name]
            per = data.per_sample[data.per_sample["scenario"] == name]
            xs = per["value"].to_numpy(float) * scale
            errors = {}
            for b in data.engines:
                r = m[m["backend"] == b].sort_values("sample")
                if len(r):
                    errors[b] = {
                        "x": r["value"].to_numpy(float) * scale,
                        "u_max": r["u_max_deg"].to_numpy(float),
                        "tol": float(r["tolerance_u_max_deg"].astype(float).median()),
                        "ok": (r["status"] == "ok").to_numpy(),
                    }
            vertices = []
            sc = data.scenarios.get(name)
            if parameter == "start.s0" and sc is not None and sc.object.shape == "polygon":
                from pushpose.geometry import make_object

                obj = make_object(sc.object, file=sc.source)
                vertices = [float(v) * scale for v in obj.S[:-1]]
                perimeter = obj.perimeter * scale
            else:
                perimeter = math.nan
            plots.append(
                {
                    "scenario": name,
                    "parameter": parameter,
                    "xlabel": label,
                    "curves": curves,
                    "errors": errors,
                    "bands": _bands(xs, per["sensitive"].to_numpy(bool)) if len(per) else [],
                    "vertices": vertices,
                    "perimeter": perimeter,
                    "n_sensitive": int(per["sensitive"].sum()) if len(per) else 0,
                    "u_unit": data.u_unit(name),
                }
            )
        return {"plots": plots, "backends": data.backends}

    def render(self, c: Mapping[str, Any]) -> str:
        if not c["plots"]:
            return render("sweep.html.j2", figures=[])
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch

        from pushpose.reports.figures import backend_styles, figure, png_data_uri

        styles = backend_styles(c["backends"])
        out = []
        for p in c["plots"]:
            fig, (ax, ax2) = figure(9.0, 5.6, nrows=2, sharex=True, gridspec_kw={"height_ratios": [3, 1.25]})
            for a in (ax, ax2):
                for lo, hi in p["bands"]:
                    a.axvspan(lo, hi, color="0.82", alpha=0.6, lw=0, zorder=0)
                for v in p["vertices"]:
                    a.axvline(v, color="0.45", lw=0.8, ls=":", zorder=1)
            engines = [b for b in p["curves"] if b != REFERENCE]
            for b, cv in p["curves"].items():
                st = styles[b]
                if b == REFERENCE:
                    u = np.where(cv["ok"], cv["u"], np.nan)
                    ax.plot(cv["x"], u, color=st.color, lw=1.6, label="analytic", zorder=3)
                else:
                    # hollow markers growing with the engine's rank, later (bigger) ones drawn
                    # beneath: where engines agree, each marker stays visible around the last
                    rank = engines.index(b)
                    ok = cv["ok"]
                    ax.plot(
                        cv["x"][ok],
                        cv["u"][ok],
                        ls="none",
                        marker=st.marker,
                        ms=4.2 + 2.2 * rank,
                        mfc="none",
                        mew=1.1,
                        color=st.color,
                        label=b,
                        zorder=10 - rank,
                    )
            handles, labels = ax.get_legend_handles_labels()
            if p["bands"]:
                handles.append(Patch(color="0.82", alpha=0.6))
                labels.append("sensitive")
            if any((~cv["ok"]).any() for cv in p["curves"].values()):
                handles.append(Line2D([], [], ls="none", marker="x", color="0.2", mew=1.6))
                labels.append("failed push (×, lower panel)")
            fig.legend(handles, labels, loc="outside upper center", ncols=min(len(labels), 6), frameon=False)
            ax.set_ylabel(f"final contact u_end ({p['u_unit']})")
            for b, e in p["errors"].items():
                st = styles[b]
                y = np.where(e["ok"], np.maximum(e["u_max"], 1e-4), np.nan)
                ax2.plot(e["x"], y, ls="-", lw=0.6, marker=st.marker, ms=3, color=st.color, alpha=0.9)
                if math.isfinite(e["tol"]):
                    ax2.axhline(e["tol"], color=st.color, ls="--", lw=1)
            for b, cv in p["curves"].items():
                bad = ~cv["ok"]
                if bad.any():
                    ax2.plot(
                        cv["x"][bad],
                        np.full(bad.sum(), 0.93),
                        ls="none",
                        marker="x",
                        ms=6,
                        mew=1.6,
                        color=styles[b].color,
                        zorder=6,
                        transform=ax2.get_xaxis_transform(),
                    )
            ax2.set_yscale("log")
            ax2.set_ylabel(f"u_max error ({p['u_unit']})")
            ax2.set_xlabel(p["xlabel"])
            if math.isfinite(p["perimeter"]):
                ax2.set_xlim(0, p["perimeter"])
            uri = png_data_uri(fig)
            out.append(
                {
                    "uri": uri,
                    "scenario": p["scenario"],
                    "parameter": p["parameter"],
                    "n_sensitive": p["n_sensitive"],
                    "vertices": bool(p["vertices"]),
                }
            )
        return render("sweep.html.j2", figures=out)
