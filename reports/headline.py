"""The headline: per engine (named with its modelling recipe), how many samples agree within
tolerance; failures; violations; what was kept out of the gate and how bad it was.

The gate is the one ``pushpose regress`` applies (:mod:`pushpose.studies.regress`): every
failed push is a violation; a sample that ran is held to the scenario's tolerances unless it
is sensitive (its analytic final contact moves faster than the threshold with s0, or its
contact events change) and its scenario does not set ``tolerance.include_sensitive``: such a
sample is *exempt*, and its agreement is still reported. Worst and median u_max are given
over the gated samples that ran and, beside them, the worst over every sample that ran.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping
from typing import Any

import pandas as pd

from pushpose.reports.base import Section
from pushpose.reports.data import REFERENCE, ReportData, value_axis
from pushpose.reports.html import fmt, render

__all__ = ["HeadlineSection", "backend_summary", "exempt_samples", "failures", "gate_violations"]

SUMMARY_COLUMNS = [
    "backend",
    "recipe",
    "samples",
    "gate",
    "agree",
    "violations",
    "exempt",
    "exempt_outside",
    "failed",
    "u_max_worst_deg",
    "u_max_median_deg",
    "worst_sample",
    "u_max_worst_all_deg",
    "worst_sample_all",
    "contact_mismatch_worst",
    "contact_mismatch_worst_all",
    "wall_time_median_s",
]

#: (what, metric column, tolerance column, unit, scale) of every gated quantity.
QUANTITIES = (
    ("u_max", "u_max_deg", "tolerance_u_max_deg", "deg", 1.0),
    ("θ end", "theta_end_deg", "tolerance_theta_end_deg", "deg", 1.0),
    ("position end", "position_end_m", "tolerance_position_end_m", "mm", 1e3),
    ("contact mismatch", "contact_mismatch_fraction", "tolerance_contact_mismatch", "of rows", 1.0),
)


def _outside(r: Mapping[str, Any]) -> list[str]:
    """The gated quantities of a row that ran and exceed their bound, as text."""
    parts = []
    for what, col, tol, unit, scale in QUANTITIES:
        v, t = float(r[col]), float(r[tol])
        if math.isfinite(t) and not (v <= t):
            parts.append(f"{what} {fmt(v, scale=scale)} > {fmt(t, scale=scale)} {unit}")
    return parts


def _max(rows: pd.DataFrame, col: str) -> tuple[float, pd.Series | None]:
    v = rows[col].astype(float).dropna()
    return (float(v.max()), rows.loc[v.idxmax()]) if len(v) else (math.nan, None)


def backend_summary(
    metrics: pd.DataFrame, by: tuple[str, ...] = ("backend",), recipes: Mapping[str, str] | None = None
) -> pd.DataFrame:
    """Gate counts per group of ``metrics`` rows (columns :data:`SUMMARY_COLUMNS`, the
    group keys first); ``recipes`` maps a backend to its recipe (default: its name)."""
    rows = []
    for key, g in metrics.groupby(list(by), sort=False):
        key = key if isinstance(key, tuple) else (key,)
        keys = dict(zip(by, key, strict=True))
        ok = g["status"] == "ok"
        gate = g["gated"]
        agree = gate & ok & g["within_tolerance"]
        exempt = ~gate
        ran = g[ok]
        gated_ran = g[gate & ok]
        u = gated_ran["u_max_deg"].astype(float).dropna()
        worst_gated, worst_row = _max(gated_ran, "u_max_deg")
        worst_all, worst_all_row = _max(ran, "u_max_deg")
        backend = keys.get("backend", "")
        rows.append(
            {
                **keys,
                "recipe": (recipes or {}).get(backend, backend),
                "samples": len(g),
                "gate": int(gate.sum()),
                "agree": int(agree.sum()),
                "violations": int((gate & ~agree).sum()),
                "exempt": int(exempt.sum()),
                "exempt_outside": int((exempt & ~g["within_tolerance"]).sum()),
                "failed": int((~ok).sum()),
                "u_max_worst_deg": worst_gated,
                "u_max_median_deg": float(u.median()) if len(u) else math.nan,
                "worst_sample": _label(worst_row),
                "u_max_worst_all_deg": worst_all,
                "worst_sample_all": _label(worst_all_row),
                "contact_mismatch_worst": _max(gated_ran, "contact_mismatch_fraction")[0],
                "contact_mismatch_worst_all": _max(ran, "contact_mismatch_fraction")[0],
                "wall_time_median_s": float(g["wall_time_s"].astype(float).median()),
            }
        )
    cols = [*by, *[c for c in SUMMARY_COLUMNS if c not in by]]
    return pd.DataFrame(rows, columns=cols)


def _label(row: pd.Series | None) -> str:
    if row is None:
        return ""
    return f"{row['scenario']} #{int(row['sample'])}" + ("" if row["gated"] else " (exempt)")


def _where(row: Mapping[str, Any]) -> str:
    _, scale = value_axis(str(row.get("parameter", "")))
    v = row.get("value", math.nan)
    where = f"{row['scenario']} #{int(row['sample'])}"
    if row.get("parameter") and isinstance(v, float) and math.isfinite(v):
        short = "s0" if row["parameter"] == "start.s0" else row["parameter"]
        unit = " cm" if row["parameter"] == "start.s0" else ""
        where += f" ({short} = {v * scale:.4g}{unit})"
    return where


def failures(data: ReportData) -> list[dict[str, str]]:
    """Every failed push (the reference's too): where, backend, error."""
    seen, out = set(), []
    for df in (data.samples, data.metrics):
        for _, r in df[df["status"] != "ok"].iterrows():
            key = (r["scenario"], int(r["sample"]), r["backend"])
            if key in seen:
                continue
            seen.add(key)
            out.append(
                {
                    "where": _where(r),
                    "backend": r["backend"],
                    "error": r["error"] or "failed (no message)",
                    "scenario": r["scenario"],
                    "sample": int(r["sample"]),
                }
            )
    return out


def gate_violations(metrics: pd.DataFrame) -> list[dict[str, str]]:
    """Gated samples outside tolerance (or failed), with the quantities that are."""
    out = []
    bad = metrics[metrics["gated"] & ~((metrics["status"] == "ok") & metrics["within_tolerance"])]
    for _, r in bad.iterrows():
        if r["status"] != "ok":
            why = "failed: " + (r["error"] or "no message")
        else:
            why = "; ".join(_outside(r)) or "outside tolerance"
        out.append({"where": _where(r), "backend": r["backend"], "why": why})
    return out


def exempt_samples(metrics: pd.DataFrame) -> list[dict[str, Any]]:
    """Samples kept out of the gate: where, why, and whether (and how) they agree."""
    from pushpose.studies.regress import exempt_reason

    out = []
    for _, r in metrics[~metrics["gated"]].iterrows():
        kind, reason = exempt_reason(r)
        outside = _outside(r)
        out.append(
            {
                "where": _where(r),
                "backend": r["backend"],
                "kind": kind,
                "reason": reason,
                "agrees": not outside,
                "why": "; ".join(outside),
            }
        )
    return out


class HeadlineSection(Section):
    """Per-engine gate counts, the verdict, the failures, the violations, the exempt."""

    id = "headline"
    title = "Headline"
    max_listed = 60
    open_up_to = 12

    def get_context(self, data: ReportData) -> dict[str, Any]:
        from pushpose.studies.regress import EXEMPT_KINDS

        m = data.metrics
        overall = backend_summary(m, recipes=data.recipes)
        per_scenario = (
            backend_summary(m, ("scenario", "backend"), recipes=data.recipes)
            if m["scenario"].nunique() > 1
            else None
        )
        ref = data.samples[data.samples["backend"] == REFERENCE]
        exempt = exempt_samples(m)
        kinds = Counter(e["kind"] for e in exempt)
        return {
            "overall": overall,
            "per_scenario": per_scenario,
            "failures": failures(data),
            "violations": gate_violations(m),
            "exempt": exempt,
            "exempt_kinds": [(EXEMPT_KINDS[k], n) for k, n in kinds.items()],
            "samples": len(m),
            "gate": int(overall["gate"].sum()) if len(overall) else 0,
            "agree": int(overall["agree"].sum()) if len(overall) else 0,
            "reference_samples": len(ref),
            "reference_failed": int((ref["status"] != "ok").sum()),
            "threshold": data.provenance.get("sensitivity_threshold_deg_per_mm"),
        }

    # -- HTML ---------------------------------------------------------------------------

    def render(self, c: Mapping[str, Any]) -> str:
        def records(df: pd.DataFrame | None) -> list[dict[str, Any]]:
            return [] if df is None else df.to_dict("records")

        def listed(items: list[Any]) -> dict[str, Any]:
            return {
                "items": items[: self.max_listed],
                "more": max(len(items) - self.max_listed, 0),
                "total": len(items),
                "open": len(items) <= self.open_up_to,
            }

        return render(
            "headline.html.j2",
            c=c,
            overall=records(c["overall"]),
            per_scenario=records(c["per_scenario"]) if c["per_scenario"] is not None else None,
            failures=listed(c["failures"]),
            violations=listed(c["violations"]),
            exempt=listed(c["exempt"]),
            exempt_outside=sum(1 for e in c["exempt"] if not e["agrees"]),
        )

    # -- markdown -----------------------------------------------------------------------

    def markdown(self, c: Mapping[str, Any]) -> str:
        lines = ["## Headline", ""]
        df = c["overall"]
        if not len(df):
            lines.append("No engine results: only the reference ran.")
        else:
            verdict = "PASS" if c["gate"] == c["agree"] else "FAIL"
            lines.append(
                f"**{verdict}**: {c['agree']} of {c['gate']} gated engine pushes "
                f"(sample × engine) agree within tolerance ("
                + "; ".join(
                    f"{r['backend']}, {_md_safe(r['recipe'])}: {r['agree']} of {r['gate']}"
                    for _, r in df.iterrows()
                )
                + "); "
                f"{len(c['violations'])} gate violation(s), "
                f"{len(c['failures'])} failed push(es), "
                f"{len(c['exempt'])} of {c['samples']} exempt as sensitive"
                + (
                    " (" + "; ".join(f"{n}: {what}" for what, n in c["exempt_kinds"]) + ")"
                    if c["exempt_kinds"]
                    else ""
                )
                + "."
            )
            lines.append("")
            for _, r in df.iterrows():
                lines.append(
                    f"- {r['backend']} ({_md_safe(r['recipe'])}): {r['agree']}/{r['gate']} agree "
                    f"within tolerance ({r['exempt']} exempt, {r['exempt_outside']} of them "
                    f"outside tolerance), worst u_max {fmt(r['u_max_worst_deg'])} deg gated, "
                    f"{fmt(r['u_max_worst_all_deg'])} deg over all that ran, median "
                    f"{fmt(r['u_max_median_deg'])} deg, worst contact mismatch "
                    f"{fmt(r['contact_mismatch_worst'])} gated, "
                    f"{fmt(r['contact_mismatch_worst_all'])} over all, {r['failed']} failed"
                )
            lines += ["", "## Per backend", ""]
            lines += _md_table(df, ("backend",))
            if c["per_scenario"] is not None:
                lines += ["", "## Per scenario", ""]
                lines += _md_table(c["per_scenario"], ("scenario", "backend"))
        lines += ["", f"## Failures ({len(c['failures'])})", ""]
        lines += [f"- {f['backend']} {f['where']}: {_md_safe(f['error'])}" for f in c["failures"]] or [
            "None."
        ]
        lines += ["", f"## Gate violations ({len(c['violations'])})", ""]
        lines += [f"- {v['backend']} {v['where']}: {_md_safe(v['why'])}" for v in c["violations"]] or [
            "None."
        ]
        lines += ["", f"## Exempt from the gate ({len(c['exempt'])})", ""]
        lines += [
            f"- {e['backend']} {e['where']}: {_md_safe(e['reason'])}; "
            + ("within tolerance" if e["agrees"] else f"outside tolerance: {_md_safe(e['why'])}")
            for e in c["exempt"]
        ] or ["None."]
        return "\n".join(lines)


def _md_safe(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _md_table(df: pd.DataFrame, key_cols: tuple[str, ...]) -> list[str]:
    head = [
        *key_cols,
        "recipe",
        "samples",
        "gate",
        "agree",
        "violations",
        "exempt",
        "failed",
        "worst u_max gated (deg)",
        "median u_max gated (deg)",
        "worst u_max all (deg)",
        "worst contact mismatch gated",
        "worst contact mismatch all",
        "median wall time (ms)",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join(["---"] * len(head)) + "|"]
    for _, r in df.iterrows():
        cells = [
            *(_md_safe(r[k]) for k in key_cols),
            _md_safe(r["recipe"]),
            r["samples"],
            r["gate"],
            r["agree"],
            r["violations"],
            r["exempt"],
            r["failed"],
            fmt(r["u_max_worst_deg"]),
            fmt(r["u_max_median_deg"]),
            fmt(r["u_max_worst_all_deg"]),
            fmt(r["contact_mismatch_worst"]),
            fmt(r["contact_mismatch_worst_all"]),
            fmt(r["wall_time_median_s"], scale=1e3),
        ]
        lines.append("| " + " | ".join(str(x) for x in cells) + " |")
    return lines
