"""``pushpose regress``: the agreement gate and the metric baseline.

A sample fails the gate when its run failed or any metric exceeds its bound. Samples
flagged ``sensitive`` are reported but kept out of the gate unless their scenario sets
``tolerance.include_sensitive = true``. Against a stored baseline, a metric fails when it
grows beyond ``old * (1 + drift) + floor`` (floors: 0.02 deg for angles, 20 um for
positions), so noise-level changes of tiny errors do not trip the gate.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

import pandas as pd

from pushpose.atomic import atomic_write_text
from pushpose.errors import ScenarioError

__all__ = ["BASELINE_FLOORS", "Failure", "check_baseline", "check_gate", "load_metrics", "write_junit"]

GATED = ("u_max_deg", "theta_end_deg", "position_end_m")
BASELINE_FLOORS = {"u_max_deg": 0.02, "theta_end_deg": 0.02, "position_end_m": 2e-5}


@dataclass(frozen=True)
class Failure:
    """One gate violation: which sample, which metric, its value and its bound."""

    scenario: str
    sample: int
    backend: str
    metric: str
    value: float | str
    bound: float | str

    def line(self) -> str:
        v = f"{self.value:.6g}" if isinstance(self.value, float) else self.value
        b = f"{self.bound:.6g}" if isinstance(self.bound, float) else self.bound
        return f"FAIL {self.scenario}[{self.sample}] {self.backend}: {self.metric} = {v} (bound {b})"


def load_metrics(path: Path) -> pd.DataFrame:
    """metrics.csv of a finished run folder (or the file itself)."""
    f = path / "metrics.csv" if path.is_dir() else path
    if not f.exists():
        raise ScenarioError(
            "no metrics.csv here: give scenario files or a finished run folder", file=str(path)
        )
    try:
        return pd.read_csv(f, keep_default_na=True)
    except Exception as exc:
        raise ScenarioError(f"unreadable metrics: {exc}", file=str(f)) from None


def _key(row) -> str:
    return f"{row['scenario']}/{int(row['sample'])}/{row['backend']}"


def check_gate(metrics: pd.DataFrame) -> tuple[list[Failure], int, int]:
    """(failures, gated sample count, sensitive samples skipped)."""
    failures: list[Failure] = []
    gated = skipped = 0
    for _, row in metrics.iterrows():
        if bool(row["sensitive"]) and not bool(row.get("include_sensitive", False)):
            skipped += 1
            continue
        gated += 1
        if row["status"] != "ok":
            err = str(row.get("error", "")).splitlines()[0] if isinstance(row.get("error"), str) else "failed"
            failures.append(Failure(row["scenario"], int(row["sample"]), row["backend"], "status", err, "ok"))
            continue
        for m in GATED:
            value = float(row[m])
            bound = float(row[f"tolerance_{m}"])
            if not (value <= bound):  # NaN fails too
                failures.append(Failure(row["scenario"], int(row["sample"]), row["backend"], m, value, bound))
    return failures, gated, skipped


def baseline_payload(metrics: pd.DataFrame, drift: float) -> dict:
    entries = {}
    for _, row in metrics.iterrows():
        if row["status"] == "ok":
            entries[_key(row)] = {m: float(row[m]) for m in GATED}
    return {"format": 1, "drift": drift, "floors": BASELINE_FLOORS, "metrics": entries}


def check_baseline(metrics: pd.DataFrame, baseline: Path, drift: float) -> tuple[list[Failure], list[str]]:
    """Metrics that grew beyond the baseline's allowance; notes for large improvements."""
    try:
        stored = json.loads(baseline.read_text())
        entries = stored["metrics"]
    except FileNotFoundError:
        raise ScenarioError(
            "no such baseline (record one with --update-baseline)", file=str(baseline)
        ) from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ScenarioError(f"unreadable baseline: {exc}", file=str(baseline)) from None
    failures, notes = [], []
    for _, row in metrics.iterrows():
        old = entries.get(_key(row))
        if old is None or row["status"] != "ok":
            continue
        for m in GATED:
            new, ref = float(row[m]), float(old[m])
            allowed = ref * (1 + drift) + BASELINE_FLOORS[m]
            if not (new <= allowed):
                failures.append(
                    Failure(row["scenario"], int(row["sample"]), row["backend"], f"{m} drift", new, allowed)
                )
            elif math.isfinite(ref) and new < ref / (1 + drift) - BASELINE_FLOORS[m]:
                notes.append(
                    f"note {_key(row)}: {m} improved {ref:.4g} -> {new:.4g}; consider --update-baseline"
                )
    return failures, notes


def write_junit(path: Path, metrics: pd.DataFrame, failures: list[Failure]) -> None:
    """JUnit XML: one test case per sample and engine backend."""
    by_key: dict[str, list[Failure]] = {}
    for f in failures:
        by_key.setdefault(f"{f.scenario}/{f.sample}/{f.backend}", []).append(f)
    cases = []
    n_skip = 0
    for _, row in metrics.iterrows():
        key = _key(row)
        name = quoteattr(f"{row['scenario']}[{int(row['sample'])}] {row['backend']}")
        body = ""
        if key in by_key:
            msg = "; ".join(f.line() for f in by_key[key])
            body = f"<failure message={quoteattr(msg)}>{escape(msg)}</failure>"
        elif bool(row["sensitive"]) and not bool(row.get("include_sensitive", False)):
            body = '<skipped message="sensitive sample, kept out of the gate"/>'
            n_skip += 1
        cases.append(f'  <testcase classname="pushpose.studies.regress" name={name}>{body}</testcase>')
    n_fail = len(by_key)
    xml = (
        '<?xml version="1.0" encoding="utf-8"?>\n'
        f'<testsuite name="pushpose-regress" tests="{len(cases)}" failures="{n_fail}" skipped="{n_skip}">\n'
        + "\n".join(cases)
        + "\n</testsuite>\n"
    )
    atomic_write_text(path, xml)
