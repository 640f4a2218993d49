"""The headline: per engine, how many samples agree within tolerance; failures; violations.

The gate counts the non-sensitive samples only (a sample whose analytic final contact moves
faster than the sensitivity threshold with s0 is not held to the tolerance, unless its
scenario sets ``tolerance.include_sensitive``), as ``pushpose regress`` does; a failed gated
sample is a gate violation. Worst and median u_max are over the gated samples that ran.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import pandas as pd

from pushpose.reports.base import Section
from pushpose.reports.data import REFERENCE, ReportData, value_axis
from pushpose.reports.html import esc, fmt, table

__all__ = ["HeadlineSection", "backend_summary", "failures", "gate_violations"]

SUMMARY_COLUMNS = [
    "backend",
    "samples",
    "gate",
    "agree",
    "violations",
    "sensitive",
    "failed",
    "u_max_worst_deg",
    "u_max_median_deg",
    "worst_sample",
    "wall_time_median_s",
]


def backend_summary(metrics: pd.DataFrame, by: tuple[str, ...] = ("backend",)) -> pd.DataFrame:
    """Gate counts per group of ``metrics`` rows (columns :data:`SUMMARY_COLUMNS`)."""
    rows = []
    for key, g in metrics.groupby(list(by), sort=False):
        key = key if isinstance(key, tuple) else (key,)
        ok = g["status"] == "ok"
        gate = g["gated"]
        agree = gate & ok & g["within_tolerance"]
        u = g.loc[gate & ok, "u_max_deg"].astype(float).dropna()
        worst = g.loc[u.idxmax()] if len(u) else None
        rows.append(
            {
                **dict(zip(by, key, strict=True)),
                "samples": len(g),
                "gate": int(gate.sum()),
                "agree": int(agree.sum()),
                "violations": int((gate & ~agree).sum()),
                "sensitive": int((g["sensitive"] & ~gate).sum()),
                "failed": int((~ok).sum()),
                "u_max_worst_deg": float(u.max()) if len(u) else math.nan,
                "u_max_median_deg": float(u.median()) if len(u) else math.nan,
                "worst_sample": (f"{worst['scenario']} #{int(worst['sample'])}" if worst is not None else ""),
                "wall_time_median_s": float(g["wall_time_s"].astype(float).median()),
            }
        )
    cols = [*by, *SUMMARY_COLUMNS[1:]]
    return pd.DataFrame(rows, columns=cols)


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
    """Non-sensitive samples outside tolerance (or failed), with the quantities that are."""
    out = []
    bad = metrics[metrics["gated"] & ~((metrics["status"] == "ok") & metrics["within_tolerance"])]
    for _, r in bad.iterrows():
        if r["status"] != "ok":
            why = "failed: " + (r["error"] or "no message")
        else:
            parts = []
            for what, col, tol, unit, scale in (
                ("u_max", "u_max_deg", "tolerance_u_max_deg", "deg", 1.0),
                ("θ end", "theta_end_deg", "tolerance_theta_end_deg", "deg", 1.0),
                ("position end", "position_end_m", "tolerance_position_end_m", "mm", 1e3),
            ):
                v, t = float(r[col]), float(r[tol])
                if math.isfinite(v) and math.isfinite(t) and abs(v) > t:
                    parts.append(f"{what} {fmt(v, scale=scale)} > {fmt(t, scale=scale)} {unit}")
            why = "; ".join(parts) or "outside tolerance"
        out.append({"where": _where(r), "backend": r["backend"], "why": why})
    return out


class HeadlineSection(Section):
    """Per-engine gate counts, the verdict, the failures and the gate violations."""

    id = "headline"
    title = "Headline"
    max_listed = 60
    open_up_to = 12

    def get_context(self, data: ReportData) -> dict[str, Any]:
        m = data.metrics
        overall = backend_summary(m)
        per_scenario = backend_summary(m, ("scenario", "backend")) if m["scenario"].nunique() > 1 else None
        ref = data.samples[data.samples["backend"] == REFERENCE]
        return {
            "overall": overall,
            "per_scenario": per_scenario,
            "failures": failures(data),
            "violations": gate_violations(m),
            "gate": int(overall["gate"].sum()) if len(overall) else 0,
            "agree": int(overall["agree"].sum()) if len(overall) else 0,
            "reference_samples": len(ref),
            "reference_failed": int((ref["status"] != "ok").sum()),
            "threshold": data.provenance.get("sensitivity_threshold_deg_per_mm"),
        }

    # -- HTML ---------------------------------------------------------------------------

    @staticmethod
    def _rows(df: pd.DataFrame, key_cols: tuple[str, ...]) -> tuple[list[list[str]], list[str]]:
        rows, classes = [], []
        for _, r in df.iterrows():
            state = "pass" if r["violations"] == 0 and r["failed"] == 0 else "fail"
            badge = f'<span class="badge {state}">{r["agree"]} / {r["gate"]}</span>'
            rows.append(
                [
                    *(esc(r[c]) for c in key_cols),
                    badge,
                    str(r["violations"]),
                    str(r["sensitive"]),
                    str(r["failed"]),
                    fmt(r["u_max_worst_deg"]),
                    fmt(r["u_max_median_deg"]),
                    esc(r["worst_sample"]),
                    fmt(r["wall_time_median_s"], scale=1e3),
                ]
            )
            classes.append("")
        return rows, classes

    def render(self, c: Mapping[str, Any]) -> str:
        out = []
        gate, agree = c["gate"], c["agree"]
        n_fail = len(c["failures"])
        if not len(c["overall"]):
            out.append('<p class="verdict">No engine results: only the reference ran.</p>')
        else:
            ok = gate == agree
            badge = f'<span class="badge {"pass" if ok else "fail"}">{"PASS" if ok else "FAIL"}</span>'
            out.append(
                f'<p class="verdict">{badge} {agree} of {gate} gated engine pushes (sample × '
                f"engine) agree with the analytic model within tolerance; "
                f"{len(c['violations'])} gate violation(s), {n_fail} failed push(es).</p>"
            )
        head = [
            "backend",
            "agree / gate",
            "violations",
            "sensitive (excluded)",
            "failed",
            "worst u_max (deg)",
            "median u_max (deg)",
            "worst sample",
            "median wall time (ms)",
        ]
        if len(c["overall"]):
            rows, cls = self._rows(c["overall"], ("backend",))
            out.append(
                '<div class="wide">' + table(head, rows, cls="head", row_classes=cls, raw=True) + "</div>"
            )
        if c["per_scenario"] is not None:
            rows, cls = self._rows(c["per_scenario"], ("scenario", "backend"))
            out.append("<h3>Per scenario</h3>")
            out.append(
                '<div class="wide">'
                + table(["scenario", *head], rows, cls="head", row_classes=cls, raw=True)
                + "</div>"
            )
        thr = c["threshold"]
        thr_text = f"above {fmt(thr)} deg/mm" if thr is not None else "as flagged"
        out.append(
            '<p class="note">Gate: the samples whose analytic sensitivity of the final contact '
            f"to s0 is not {thr_text} are held to the scenario's tolerances (u_max, θ at the "
            "end, centroid at the end, each against the analytic push); a failed push in the "
            "gate is a violation. Worst and median u_max are over the gate samples that ran. "
            f"Reference: {c['reference_samples']} analytic pushes, "
            f"{c['reference_failed']} failed.</p>"
        )
        out.append(
            self._issues(
                "Failures",
                [
                    f"<b>{esc(f['backend'])}</b> {esc(f['where'])}: <code>{esc(f['error'])}</code>"
                    for f in c["failures"]
                ],
            )
        )
        out.append(
            self._issues(
                "Gate violations",
                [f"<b>{esc(v['backend'])}</b> {esc(v['where'])}: {esc(v['why'])}" for v in c["violations"]],
            )
        )
        return "".join(out)

    def _issues(self, title: str, items: list[str]) -> str:
        if not items:
            return f'<h3>{esc(title)}</h3><p class="muted">None.</p>'
        shown = items[: self.max_listed]
        more = (
            f'<li class="muted">… and {len(items) - len(shown)} more (see the metrics table)</li>'
            if len(items) > len(shown)
            else ""
        )
        lis = "".join(f"<li>{i}</li>" for i in shown)
        opened = " open" if len(items) <= self.open_up_to else ""
        return (
            f"<details{opened}><summary>{esc(title)} ({len(items)})</summary>"
            f'<ul class="issues">{lis}{more}</ul></details>'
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
                f"(sample × engine) agree within tolerance; "
                f"{len(c['violations'])} gate violation(s), "
                f"{len(c['failures'])} failed push(es)."
            )
            lines.append("")
            for _, r in df.iterrows():
                lines.append(
                    f"- {r['backend']}: {r['agree']}/{r['gate']} agree within tolerance "
                    f"({r['sensitive']} sensitive excluded), worst u_max "
                    f"{fmt(r['u_max_worst_deg'])} deg, median {fmt(r['u_max_median_deg'])} "
                    f"deg, {r['failed']} failed"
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
        return "\n".join(lines)


def _md_safe(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _md_table(df: pd.DataFrame, key_cols: tuple[str, ...]) -> list[str]:
    head = [
        *key_cols,
        "samples",
        "gate",
        "agree",
        "violations",
        "sensitive (excluded)",
        "failed",
        "worst u_max (deg)",
        "median u_max (deg)",
        "median wall time (ms)",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join(["---"] * len(head)) + "|"]
    for _, r in df.iterrows():
        cells = [
            *(_md_safe(r[k]) for k in key_cols),
            r["samples"],
            r["gate"],
            r["agree"],
            r["violations"],
            r["sensitive"],
            r["failed"],
            fmt(r["u_max_worst_deg"]),
            fmt(r["u_max_median_deg"]),
            fmt(r["wall_time_median_s"], scale=1e3),
        ]
        lines.append("| " + " | ".join(str(x) for x in cells) + " |")
    return lines
