"""The report's inputs, normalised once, and the computations sections share.

Nothing here imports matplotlib or writes HTML: this is the "compute" half of the report.
:class:`ReportData` holds the four tables and the scenarios, fills optional columns that are
missing, and answers the questions several sections ask (which backends are engines, which
samples to draw, a trajectory by key, the error of an engine against the analytic push on a
common time grid).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import pandas as pd

from pushpose.schema import METRIC_COLUMNS, REFERENCE, SAMPLE_COLUMNS, TRAJECTORY_COLUMNS

__all__ = [
    "REFERENCE",
    "ChosenSample",
    "ReportData",
    "parse_events",
    "pose_error",
    "sample_scenario",
    "value_axis",
]

STRING_COLUMNS = (
    "scenario",
    "parameter",
    "backend",
    "status",
    "error",
    "events",
    "analytic_events",
    "contact",
    "recipe",
)
BOOL_COLUMNS = ("sensitive", "within_tolerance", "include_sensitive", "events_change")
#: optional extras: filled without a warning
QUIET_COLUMNS = ("include_sensitive", "events_change", "recipe", "u_end_deg", "analytic_u_end_deg")


def _normalise(df: pd.DataFrame | None, columns: Mapping[str, Any], what: str) -> pd.DataFrame:
    """A copy of ``df`` with every column of ``columns``; ``None`` defaults are required.

    Missing optional columns are filled with their default (and a warning names them);
    strings are NaN-free, booleans are bools and ``sample`` is int.
    """
    df = pd.DataFrame(columns=list(columns)) if df is None else df.copy()
    df = df.reset_index(drop=True)
    required = [c for c, d in columns.items() if d is None and c not in df.columns]
    if required and len(df):
        raise ValueError(f"report input '{what}' lacks the column(s) {', '.join(required)}")
    missing = [
        c for c, d in columns.items() if d is not None and c not in df.columns and c not in QUIET_COLUMNS
    ]
    if missing and len(df):
        warnings.warn(f"report input '{what}' lacks {', '.join(missing)}; left blank", stacklevel=3)
    for c, d in columns.items():
        if c not in df.columns:
            df[c] = pd.Series(dtype=object) if d is None else d
    for c in STRING_COLUMNS:
        if c in df.columns:
            df[c] = df[c].astype(object).where(df[c].notna(), "").astype(str)
    for c in BOOL_COLUMNS:
        if c in df.columns:
            df[c] = df[c].astype(object).where(df[c].notna(), False).astype(bool)
    if len(df):
        df["sample"] = df["sample"].astype(int)
    if "sensitive" in columns and "include_sensitive" in columns:
        # held to the gate as `pushpose regress` holds it: a failed push always, one that
        # ran unless it is sensitive and its scenario does not gate sensitive samples
        from pushpose.studies.regress import exempt_mask

        df["gated"] = ~exempt_mask(df).to_numpy(bool) if len(df) else pd.Series(dtype=bool)
    return df


def parse_events(text: str) -> list[tuple[float, str]]:
    """``"0.912:edge_to_vertex; 0.95:contact_lost"`` -> ``[(0.912, "edge_to_vertex"), ...]``.

    Items without a parsable time are kept with time NaN.
    """
    out: list[tuple[float, str]] = []
    for item in str(text or "").split(";"):
        item = item.strip()
        if not item:
            continue
        t, sep, kind = item.partition(":")
        try:
            out.append((float(t), kind.strip()) if sep else (math.nan, item))
        except ValueError:
            out.append((math.nan, item))
    return out


def value_axis(parameter: str, short: bool = False) -> tuple[str, float]:
    """Axis label and scale factor for a swept parameter (``start.s0`` is shown in cm)."""
    if parameter == "start.s0":
        return ("s0 (cm)" if short else "initial contact s0 (cm)"), 100.0
    if parameter == "start.u0":
        return ("u0 (deg)" if short else "initial contact u0 (deg)"), 1.0
    return parameter or "value", 1.0


def sample_scenario(scenario, parameter: str, value: float):
    """The scenario of one sample (the swept field replaced), or ``scenario`` itself."""
    if scenario is None or not parameter or value is None or not math.isfinite(value):
        return scenario
    try:
        return scenario.replace_value(parameter, float(value))
    except Exception:  # a parameter the scenario cannot vary: draw the base scenario
        return scenario


def _resample(t_src: np.ndarray, y_src: np.ndarray, t_dst: np.ndarray) -> np.ndarray:
    """``y_src(t_src)`` linearly interpolated at ``t_dst`` (``t_src`` increasing).

    NaN outside the source's time range, and between two source rows of which one is NaN
    (a lost contact stays lost); a destination time on a source row takes that row's value.
    """
    n = len(t_src)
    if n == 0:
        return np.full(len(t_dst), np.nan)
    i0 = np.clip(np.searchsorted(t_src, t_dst, side="right") - 1, 0, n - 1)
    i1 = np.minimum(i0 + 1, n - 1)
    t0, t1 = t_src[i0], t_src[i1]
    gap = t1 - t0
    w = np.clip((t_dst - t0) / np.where(gap > 0, gap, 1.0), 0.0, 1.0)
    w = np.where(gap > 0, w, 0.0)
    y0, y1 = y_src[i0], y_src[i1]
    with np.errstate(invalid="ignore"):
        out = np.where(w <= 1e-9, y0, np.where(w >= 1 - 1e-9, y1, y0 + w * (y1 - y0)))
    span = 1e-9 * max(1.0, abs(float(t_src[-1])))
    out[(t_dst < t_src[0] - span) | (t_dst > t_src[-1] + span)] = np.nan
    return out


def _angle_gap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| for angles in degrees, taken modulo 360 (so in [0, 180])."""
    return np.abs(np.mod(a - b + 180.0, 360.0) - 180.0)


def pose_error(reference: pd.DataFrame, engine: pd.DataFrame, *, u_is_angle: bool = True) -> pd.DataFrame:
    """Error of an engine trajectory against the reference on the reference's time grid.

    Returns columns ``t`` (s), ``du_deg`` = |Δu| (deg; m for a line finger, when
    ``u_is_angle`` is false), ``dtheta_deg`` = |Δθ| (deg) and ``dpos_mm``, the centroid
    distance (mm); NaN where either push has no value. Angle differences are taken modulo
    360°, so a trajectory unwrapped one turn differently is not an error.
    """
    t = reference["t"].to_numpy(float)
    te = engine["t"].to_numpy(float)

    def at(col: str) -> np.ndarray:
        return _resample(te, engine[col].to_numpy(float), t)

    u_ref = reference["u"].to_numpy(float)
    du = _angle_gap(at("u"), u_ref) if u_is_angle else np.abs(at("u") - u_ref)
    dth = _angle_gap(at("theta"), reference["theta"].to_numpy(float))
    dx = at("x") - reference["x"].to_numpy(float)
    dy = at("y") - reference["y"].to_numpy(float)
    return pd.DataFrame({"t": t, "du_deg": du, "dtheta_deg": dth, "dpos_mm": 1e3 * np.hypot(dx, dy)})


@dataclass(frozen=True)
class ChosenSample:
    """A sample the heavy sections draw; ``role`` says why it was chosen."""

    scenario: str
    sample: int
    role: str  # "worst", "median", "sensitive" or "only"
    parameter: str = ""
    value: float = math.nan

    @property
    def label(self) -> str:
        _, scale = value_axis(self.parameter)
        what = f"sample {self.sample}"
        if self.parameter and math.isfinite(self.value):
            short = "s0" if self.parameter == "start.s0" else self.parameter
            unit = " cm" if self.parameter == "start.s0" else ""
            what += f", {short} = {self.value * scale:.4g}{unit}"
        return f"{self.scenario} {what} ({ROLE_TEXT.get(self.role, self.role)})"


ROLE_TEXT = {
    "worst": "worst non-sensitive",
    "median": "median non-sensitive",
    "sensitive": "most sensitive",
    "only": "single sample",
    "first": "first sample",
}


@dataclass(frozen=True)
class ReportData:
    """Everything a report is made of. Build with :meth:`from_inputs`.

    ``samples``: one row per (scenario, sample, backend), the reference included;
    ``metrics``: one row per (scenario, sample, engine backend); ``trajectories``: tidy rows;
    ``scenarios``: name -> :class:`pushpose.Scenario`; ``provenance``: free-form dict.
    ``per_scenario`` caps how many samples the heavy sections draw per scenario.
    """

    samples: pd.DataFrame
    metrics: pd.DataFrame
    trajectories: pd.DataFrame
    scenarios: Mapping[str, Any]
    provenance: Mapping[str, Any] = field(default_factory=dict)
    per_scenario: int = 3

    @classmethod
    def from_inputs(cls, samples, metrics, trajectories, scenarios, provenance, **kwargs) -> ReportData:
        trajectories = _normalise(trajectories, TRAJECTORY_COLUMNS, "trajectories")
        if len(trajectories):
            trajectories = trajectories.sort_values(
                ["scenario", "sample", "backend", "t"], kind="stable"
            ).reset_index(drop=True)
        return cls(
            samples=_normalise(samples, SAMPLE_COLUMNS, "samples"),
            metrics=_normalise(metrics, METRIC_COLUMNS, "metrics"),
            trajectories=trajectories,
            scenarios=dict(scenarios or {}),
            provenance=dict(provenance or {}),
            **kwargs,
        )

    # -- names ------------------------------------------------------------------------

    @cached_property
    def scenario_names(self) -> list[str]:
        """Scenarios in order of first appearance (samples, then metrics, then the dict)."""
        names = list(dict.fromkeys([*self.samples["scenario"], *self.metrics["scenario"], *self.scenarios]))
        return names

    @cached_property
    def engines(self) -> list[str]:
        """Engine backends (every backend but the reference), in order of appearance."""
        seen = [*self.metrics["backend"], *self.samples["backend"], *self.trajectories["backend"].unique()]
        return [b for b in dict.fromkeys(seen) if b != REFERENCE]

    @cached_property
    def backends(self) -> list[str]:
        """The reference first, then the engines."""
        return [REFERENCE, *self.engines]

    @cached_property
    def recipes(self) -> dict[str, str]:
        """Engine -> the modelling recipe its pushes used (``metrics.recipe``; else the run's
        ``provenance["recipes"]``; else the engine's name). Several are joined by "; "."""
        known = self.provenance.get("recipes", {}) or {}
        out = {}
        for b in self.engines:
            names = [r for r in dict.fromkeys(self.metrics.loc[self.metrics["backend"] == b, "recipe"]) if r]
            out[b] = "; ".join(names) or str(known.get(b, b))
        return out

    # -- lookups ----------------------------------------------------------------------

    @cached_property
    def _trajectory_groups(self) -> dict[tuple[str, int, str], pd.DataFrame]:
        if not len(self.trajectories):
            return {}
        return {
            (str(k[0]), int(k[1]), str(k[2])): g.reset_index(drop=True)
            for k, g in self.trajectories.groupby(["scenario", "sample", "backend"], sort=False)
        }

    def trajectory(self, scenario: str, sample: int, backend: str) -> pd.DataFrame | None:
        """The rows of one push, sorted by t, or None when there are none."""
        g = self._trajectory_groups.get((scenario, int(sample), backend))
        return g if g is not None and len(g) else None

    def sample_row(self, scenario: str, sample: int, backend: str) -> pd.Series | None:
        s = self.samples
        hit = s[(s["scenario"] == scenario) & (s["sample"] == sample) & (s["backend"] == backend)]
        return hit.iloc[0] if len(hit) else None

    def sample_value(self, scenario: str, sample: int) -> tuple[str, float]:
        """(parameter, value) of a sample, from samples or metrics."""
        for df in (self.samples, self.metrics):
            hit = df[(df["scenario"] == scenario) & (df["sample"] == sample)]
            if len(hit):
                return str(hit["parameter"].iloc[0]), float(hit["value"].iloc[0])
        return "", math.nan

    def scenario_of_sample(self, scenario: str, sample: int):
        """The :class:`Scenario` of one sample (sweep applied), or None if unknown."""
        parameter, value = self.sample_value(scenario, sample)
        return sample_scenario(self.scenarios.get(scenario), parameter, value)

    def u_unit(self, scenario: str) -> str:
        """Unit of u on this scenario's finger: ``"m"`` for a line finger, else ``"deg"``."""
        sc = self.scenarios.get(scenario)
        return "m" if sc is not None and sc.finger.shape == "line" else "deg"

    def pose_errors(self, scenario: str, sample: int) -> dict[str, pd.DataFrame]:
        """backend -> :func:`pose_error` against the reference, for engines with a push."""
        ref = self.trajectory(scenario, sample, REFERENCE)
        if ref is None:
            return {}
        out = {}
        for b in self.engines:
            tr = self.trajectory(scenario, sample, b)
            if tr is not None:
                out[b] = pose_error(ref, tr, u_is_angle=self.u_unit(scenario) == "deg")
        return out

    # -- gate -------------------------------------------------------------------------

    @cached_property
    def per_sample(self) -> pd.DataFrame:
        """One row per (scenario, sample) from metrics: worst u_max over engines, whether
        any engine failed, the sensitivity and the sensitive flag."""
        m = self.metrics
        if not len(m):
            return pd.DataFrame(
                columns=[
                    "scenario",
                    "sample",
                    "parameter",
                    "value",
                    "u_max_worst",
                    "any_failed",
                    "sensitivity",
                    "sensitive",
                ]
            )
        ok = m["status"] == "ok"
        g = m.assign(u_ok=m["u_max_deg"].where(ok), failed=~ok).groupby(["scenario", "sample"], sort=False)
        return g.agg(
            parameter=("parameter", "first"),
            value=("value", "first"),
            u_max_worst=("u_ok", "max"),
            any_failed=("failed", "any"),
            sensitivity=("sensitivity_deg_per_mm", "max"),
            sensitive=("sensitive", "any"),
        ).reset_index()

    @cached_property
    def chosen(self) -> list[ChosenSample]:
        """The samples the heavy sections draw: per scenario the worst and the median
        non-sensitive one and the most sensitive one (at most ``per_scenario``)."""
        out: list[ChosenSample] = []
        for name in self.scenario_names:
            out.extend(self._choose(name))
        return out

    def _choose(self, name: str) -> list[ChosenSample]:
        ps = self.per_sample[self.per_sample["scenario"] == name]
        picks: list[tuple[int, str]] = []
        if len(ps):
            calm = ps[~ps["sensitive"] & ps["u_max_worst"].notna()].sort_values("u_max_worst", kind="stable")
            if len(calm):
                picks.append((int(calm["sample"].iloc[-1]), "worst"))
                if len(calm) > 1:
                    picks.append((int(calm["sample"].iloc[(len(calm) - 1) // 2]), "median"))
            touchy = ps[ps["sensitive"]].sort_values("sensitivity", kind="stable", na_position="first")
            if len(touchy):
                picks.append((int(touchy["sample"].iloc[-1]), "sensitive"))
        if not picks:
            s = self.samples[self.samples["scenario"] == name]["sample"]
            if len(s):
                picks.append((int(s.min()), "only" if s.nunique() == 1 else "first"))
        seen: set[int] = set()
        out = []
        for sample, role in picks:
            if sample in seen:
                continue
            seen.add(sample)
            parameter, value = self.sample_value(name, sample)
            out.append(ChosenSample(name, sample, role, parameter, value))
        return out[: self.per_scenario]
