"""``pushpose regress``: the agreement gate and the metric baseline.

Every sample is checked for ``status`` first: a push that failed (on the engine, or the
analytic reference it is compared with) fails the gate whatever else is true of it; a crash
is never a skip. A sample that ran is then held to its bounds (``u_max_deg``,
``theta_end_deg``, ``position_end_m`` and ``contact_mismatch_fraction``), unless it is
*exempt*: flagged ``sensitive`` (its analytic outcome moves faster with s0 than the engines'
start can be trusted, see :mod:`pushpose.studies.compare`) in a scenario that does not set
``tolerance.include_sensitive = true``. Exempt samples still have their agreement reported
(one ``EXEMPT`` line each, saying why and whether they agree), and the headline gives every
metric's worst over all samples that ran beside its worst over the gated ones.

A scenario and engine pair listed with ``--not-gated FILE`` (:mod:`pushpose.studies.not_gated`:
an engine measured to miss that scenario at its defaults) is run and reported (one ``NOT
GATED`` line per pair, its samples' agreement, counted in the summary) but its samples that
ran and are not exempt are not held to their bounds; a failed push there is still a failure,
and so is a metric grown beyond the baseline.

Against a stored baseline, a metric fails when it grows beyond ``old * (1 + drift) + floor``
(floors: 0.02 deg for angles, 20 um for positions, 0.01 for the contact mismatch, about one
output row in a hundred), so noise-level changes of tiny errors do not trip the gate.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from xml.sax.saxutils import escape, quoteattr

import pandas as pd

from pushpose.atomic import atomic_write_text
from pushpose.errors import ScenarioError
from pushpose.studies.not_gated import NotGated

__all__ = [
    "BASELINE_FLOORS",
    "EXEMPT_KINDS",
    "GATED",
    "Exempt",
    "Failure",
    "GateResult",
    "Ungated",
    "check_baseline",
    "check_gate",
    "exempt_mask",
    "exempt_reason",
    "load_metrics",
    "not_gated_mask",
    "read_baseline",
    "summary_lines",
    "write_junit",
]

#: Gated metric -> the metrics.csv column holding its bound.
GATED = {
    "u_max_deg": "tolerance_u_max_deg",
    "theta_end_deg": "tolerance_theta_end_deg",
    "position_end_m": "tolerance_position_end_m",
    "contact_mismatch_fraction": "tolerance_contact_mismatch",
}
BASELINE_FLOORS = {
    "u_max_deg": 0.02,
    "theta_end_deg": 0.02,
    "position_end_m": 2e-5,
    "contact_mismatch_fraction": 0.01,
}
_REQUIRED = ("scenario", "sample", "backend", "status", "sensitive", *GATED, *GATED.values())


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
    """metrics.csv of a finished run folder (or the file itself), with the gated columns."""
    f = path / "metrics.csv" if path.is_dir() else path
    if not f.exists():
        raise ScenarioError(
            "no metrics.csv here: give scenario files or a finished run folder", file=str(path)
        )
    try:
        df = pd.read_csv(f, keep_default_na=True)
    except Exception as exc:
        raise ScenarioError(f"unreadable metrics: {exc}", file=str(f)) from None
    missing = [c for c in _REQUIRED if c not in df.columns]
    if missing:
        raise ScenarioError(
            f"metrics lack the column(s) {', '.join(missing)} (an older pushpose made them: rerun)",
            file=str(f),
        )
    return df


def _key(row) -> str:
    return f"{row['scenario']}/{int(row['sample'])}/{row['backend']}"


def _where(row) -> str:
    return f"{row['scenario']}[{int(row['sample'])}] {row['backend']}"


def _flag(row: Mapping[str, Any], name: str) -> bool:
    v = row.get(name, False)
    return bool(v) if isinstance(v, bool | int) or (isinstance(v, float) and not math.isnan(v)) else False


def exempt_mask(metrics: pd.DataFrame) -> pd.Series:
    """Rows kept out of the gate: ran (status ok), sensitive, scenario not including them."""
    if not len(metrics):
        return pd.Series([], dtype=bool)
    sens = metrics["sensitive"].fillna(False).astype(bool)
    inc = (
        metrics["include_sensitive"].fillna(False).astype(bool)
        if "include_sensitive" in metrics.columns
        else pd.Series(False, index=metrics.index)
    )
    return (metrics["status"] == "ok") & sens & ~inc


def not_gated_mask(metrics: pd.DataFrame, pairs: Mapping[tuple[str, str], NotGated]) -> pd.Series:
    """Rows of a listed (scenario, backend) pair that ran and are not exempt."""
    if not len(metrics):
        return pd.Series([], dtype=bool)
    listed = pd.Series(
        [(sc, b) in pairs for sc, b in zip(metrics["scenario"], metrics["backend"], strict=True)],
        index=metrics.index,
    )
    return (metrics["status"] == "ok") & listed & ~exempt_mask(metrics)


def exempt_reason(row: Mapping[str, Any]) -> tuple[str, str]:
    """Why a sensitive sample is exempt: (kind, words), kind one of the keys of
    :data:`EXEMPT_KINDS`."""
    from pushpose.studies.compare import SENSITIVITY_STEP_M, SENSITIVITY_THRESHOLD_DEG_PER_MM

    step_mm = SENSITIVITY_STEP_M * 1e3
    value = row.get("sensitivity_deg_per_mm", math.nan)
    try:
        value = float(value)
    except (TypeError, ValueError):
        value = math.nan
    if math.isinf(value):
        return "neighbour", f"an analytic push {step_mm:g} mm away in s0 failed"
    if _flag(row, "events_change"):
        return "events", f"the contact events change within ±{step_mm:g} mm of s0"
    if math.isfinite(value):
        limit = SENSITIVITY_THRESHOLD_DEG_PER_MM
        return "fast", f"final contact moves {value:.3g} deg/mm with s0 (threshold {limit:g})"
    return "flagged", "flagged sensitive"


#: Exemption kinds, as the headline counts them.
EXEMPT_KINDS = {
    "events": "contact events change within the s0 step",
    "fast": "final contact moves faster than the threshold",
    "neighbour": "a neighbouring analytic push failed",
    "flagged": "flagged sensitive",
}


def _violations(row) -> list[tuple[str, float, float]]:
    out = []
    for m, tol_col in GATED.items():
        value, bound = float(row[m]), float(row[tol_col])
        if not (value <= bound):  # NaN fails too
            out.append((m, value, bound))
    return out


@dataclass(frozen=True)
class Worst:
    """A metric's largest value over a set of samples that ran, and where."""

    value: float
    where: str
    exempt: bool
    not_gated: bool = False

    def text(self) -> str:
        if not math.isfinite(self.value):
            return "–"
        tag = ", exempt" if self.exempt else ", not gated" if self.not_gated else ""
        return f"{self.value:.4g} ({self.where}{tag})"


@dataclass(frozen=True)
class Exempt:
    """A sample kept out of the gate: where, why (kind and words), the bounds it exceeds
    as (metric, value, bound)."""

    where: str
    kind: str
    reason: str
    violations: list[tuple[str, float, float]]


@dataclass(frozen=True)
class Ungated:
    """A sample of a not-gated pair that ran: scenario, sample, backend, the pair's reason,
    the bounds it exceeds as (metric, value, bound)."""

    scenario: str
    sample: int
    backend: str
    reason: str
    violations: list[tuple[str, float, float]]


@dataclass
class GateResult:
    """What :func:`check_gate` found.

    ``gated``: samples held to the gate (every failed push, every sample that ran and is not
    exempt nor of a not-gated pair); ``exempt``: every exempt sample; ``ungated``: every
    sample of a not-gated pair that ran and is not exempt; ``worst_all`` / ``worst_gated``: per
    gated metric the worst over every sample that ran and over the gated ones that ran.
    """

    failures: list[Failure]
    gated: int
    exempt: list[Exempt]
    worst_all: dict[str, Worst] = field(default_factory=dict)
    worst_gated: dict[str, Worst] = field(default_factory=dict)
    total: int = 0
    ungated: list[Ungated] = field(default_factory=list)


def _worst(rows: pd.DataFrame, metric: str, exempt: pd.Series, ungated: pd.Series) -> Worst:
    v = rows[metric].astype(float)
    v = v[v.notna()]
    if not len(v):
        return Worst(math.nan, "", False)
    i = v.idxmax()
    return Worst(float(v[i]), _where(rows.loc[i]), bool(exempt[i]), bool(ungated[i]))


def check_gate(
    metrics: pd.DataFrame, not_gated: Mapping[tuple[str, str], NotGated] | None = None
) -> GateResult:
    """Check every sample: status first, then (unless exempt or of a ``not_gated`` pair) its
    bounds."""
    pairs = not_gated or {}
    failures: list[Failure] = []
    exempt_rows = exempt_mask(metrics)
    ungated_rows = not_gated_mask(metrics, pairs)
    exempt: list[Exempt] = []
    ungated: list[Ungated] = []
    gated = 0
    for i, row in metrics.iterrows():
        if row["status"] != "ok":
            gated += 1
            err = row.get("error")
            err = str(err).splitlines()[0] if isinstance(err, str) and err.strip() else "failed"
            failures.append(Failure(row["scenario"], int(row["sample"]), row["backend"], "status", err, "ok"))
            continue
        if exempt_rows[i]:
            exempt.append(Exempt(_where(row), *exempt_reason(row), _violations(row)))
            continue
        if ungated_rows[i]:
            sc, b = row["scenario"], row["backend"]
            ungated.append(Ungated(sc, int(row["sample"]), b, pairs[(sc, b)].reason, _violations(row)))
            continue
        gated += 1
        for m, value, bound in _violations(row):
            failures.append(Failure(row["scenario"], int(row["sample"]), row["backend"], m, value, bound))
    ran = metrics[metrics["status"] == "ok"] if len(metrics) else metrics
    in_gate = ran[~(exempt_rows | ungated_rows)[ran.index]] if len(ran) else ran
    result = GateResult(failures, gated, exempt, total=len(metrics), ungated=ungated)
    for m in GATED:
        result.worst_all[m] = _worst(ran, m, exempt_rows, ungated_rows)
        result.worst_gated[m] = _worst(in_gate, m, exempt_rows, ungated_rows)
    return result


def _verdict(violations: list[tuple[str, float, float]], sep: str = "; ") -> str:
    if not violations:
        return "within tolerance"
    return "outside tolerance: " + sep.join(f"{m} = {v:.6g} (bound {b:.6g})" for m, v, b in violations)


def _not_gated_lines(ungated: list[Ungated]) -> list[str]:
    """One ``NOT GATED scenario backend: reason; [i] verdict; ...`` line per pair."""
    pairs: dict[tuple[str, str], list[Ungated]] = {}
    for u in ungated:
        pairs.setdefault((u.scenario, u.backend), []).append(u)
    lines = []
    for (sc, b), samples in pairs.items():
        each = "; ".join(f"[{u.sample}] {_verdict(u.violations, sep=', ')}" for u in samples)
        cleared = (
            " (every sample within tolerance now: the exclusion can go)"
            if not any(u.violations for u in samples)
            else ""
        )
        lines.append(f"NOT GATED {sc} {b}: {samples[0].reason}; {each}{cleared}")
    return lines


def summary_lines(result: GateResult, failures: list[Failure]) -> list[str]:
    """The regress headline; its last line is
    ``gate: N passed, N failed, N exempt, N not gated``.

    ``failures`` are all failures (the gate's and the baseline's). Passed: gated samples
    without a failure; exempt: exempt samples without one (they ran and their agreement is
    reported, see the EXEMPT lines, but their bounds are not held; JUnit marks them skipped);
    not gated: samples of a not-gated pair without one (the NOT GATED lines).
    """
    lines = []
    for e in result.exempt:
        lines.append(f"EXEMPT {e.where}: sensitive, {e.reason}; {_verdict(e.violations)}")
    lines += _not_gated_lines(result.ungated)
    for m in GATED:
        lines.append(
            f"worst {m}: {result.worst_gated[m].text()} over the gated samples; "
            f"{result.worst_all[m].text()} over all that ran"
        )
    n = len(result.exempt)
    if n:
        why = Counter(e.kind for e in result.exempt)
        parts = [f"{c}: {EXEMPT_KINDS[k]}" for k, c in why.items()]
        outside = sum(1 for e in result.exempt if e.violations)
        lines.append(
            f"exempt: {n} of {result.total} samples are sensitive and ran ({'; '.join(parts)}); "
            f"{outside} of them outside tolerance"
        )
    else:
        lines.append(f"exempt: none of {result.total} samples")
    k = len(result.ungated)
    if k:
        n_pairs = len({(u.scenario, u.backend) for u in result.ungated})
        outside = sum(1 for u in result.ungated if u.violations)
        lines.append(
            f"not gated: {k} of {result.total} samples, in {n_pairs} listed scenario and engine "
            f"pair(s) (--not-gated), ran outside the tolerance check; {outside} of them outside "
            "tolerance; still held to the baseline"
        )
    bad_keys = {(f.scenario, f.sample, f.backend) for f in failures}
    exempt_keys = {e.where for e in result.exempt}
    ungated_keys = {(u.scenario, u.sample, u.backend) for u in result.ungated}
    n_bad = len(bad_keys)
    n_bad_exempt = len({f"{s}[{i}] {b}" for s, i, b in bad_keys} & exempt_keys)
    n_bad_ungated = len(bad_keys & ungated_keys)
    passed = result.gated - (n_bad - n_bad_exempt - n_bad_ungated)
    lines.append(
        f"gate: {passed} passed, {n_bad} failed, {n - n_bad_exempt} exempt, {k - n_bad_ungated} not gated"
    )
    return lines


def baseline_payload(metrics: pd.DataFrame, drift: float) -> dict:
    entries = {}
    for _, row in metrics.iterrows():
        if row["status"] == "ok":
            entries[_key(row)] = {m: float(row[m]) for m in GATED}
    return {"format": 2, "drift": drift, "floors": BASELINE_FLOORS, "metrics": entries}


def read_baseline(baseline: Path) -> dict[str, dict[str, float]]:
    """The ``metrics`` of a baseline JSON file: sample key -> {metric: value}.

    Refuses (ScenarioError naming the file, and the key where one is at fault) a missing or
    unreadable file, and one whose ``metrics`` is not a table of tables of numbers, so the
    gate says so before it runs anything."""
    file = str(baseline)
    try:
        stored = json.loads(baseline.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError("no such baseline (record one with --update-baseline)", file=file) from None
    except (OSError, ValueError) as exc:  # ValueError: not JSON, or not UTF-8
        reason = getattr(exc, "strerror", None) or str(exc).splitlines()[0]
        raise ScenarioError(f"unreadable baseline: {reason}", file=file) from None
    if not isinstance(stored, dict) or "metrics" not in stored:
        raise ScenarioError("not a baseline: no 'metrics' table", file=file, key="metrics")
    entries = stored["metrics"]
    if not isinstance(entries, dict):
        raise ScenarioError(f"must be a table, got {type(entries).__name__}", file=file, key="metrics")
    for sample, values in entries.items():
        if not isinstance(values, dict):
            raise ScenarioError("must be a table of metrics", file=file, key=f"metrics.{sample}")
        for m, v in values.items():
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise ScenarioError(f"must be a number, got {v!r}", file=file, key=f"metrics.{sample}.{m}")
    return entries


def check_baseline(metrics: pd.DataFrame, baseline: Path, drift: float) -> tuple[list[Failure], list[str]]:
    """Metrics that grew beyond the baseline's allowance; notes for large improvements.

    A metric the baseline does not hold (recorded before the metric existed) is not
    compared; a sample it does not hold is new and is not compared either.
    """
    entries = read_baseline(baseline)
    failures, notes = [], []
    for _, row in metrics.iterrows():
        old = entries.get(_key(row))
        if old is None or row["status"] != "ok":
            continue
        for m in GATED:
            if m not in old:
                continue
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


def write_junit(
    path: Path,
    metrics: pd.DataFrame,
    failures: list[Failure],
    not_gated: Mapping[tuple[str, str], NotGated] | None = None,
) -> None:
    """JUnit XML: one test case per sample and engine backend; exempt samples and those of a
    ``not_gated`` pair are skipped with their reason and agreement; failures are failures."""
    pairs = not_gated or {}
    by_key: dict[str, list[Failure]] = {}
    for f in failures:
        by_key.setdefault(f"{f.scenario}/{f.sample}/{f.backend}", []).append(f)
    exempt_rows = exempt_mask(metrics)
    ungated_rows = not_gated_mask(metrics, pairs)
    cases = []
    n_skip = 0
    for i, row in metrics.iterrows():
        key = _key(row)
        name = quoteattr(f"{row['scenario']}[{int(row['sample'])}] {row['backend']}")
        body = ""
        if key in by_key:
            msg = "; ".join(f.line() for f in by_key[key])
            body = f"<failure message={quoteattr(msg)}>{escape(msg)}</failure>"
        elif exempt_rows[i]:
            bad = _violations(row)
            agrees = "outside tolerance" if bad else "within tolerance"
            msg = f"exempt, sensitive: {exempt_reason(row)[1]}; {agrees}"
            body = f"<skipped message={quoteattr(msg)}/>"
            n_skip += 1
        elif ungated_rows[i]:
            reason = pairs[(row["scenario"], row["backend"])].reason
            msg = f"not gated: {reason}; {_verdict(_violations(row), sep=', ')}"
            body = f"<skipped message={quoteattr(msg)}/>"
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
