"""The comparison report: ``index.html`` (self-contained) and ``summary.md``.

A report is a list of sections (:class:`Section`: compute a context from the data, then
render it) run by a :class:`ReportBuilder`. :func:`build_report` is the one entry point the
CLI calls; adding a plot means adding a section, never touching the CLI.

matplotlib is imported only while a report is rendered (Agg canvas, no pyplot).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from pushpose.reports.animation import AnimationSection
from pushpose.reports.base import RenderedReport, ReportBuilder, Section
from pushpose.reports.data import REFERENCE, ChosenSample, ReportData
from pushpose.reports.headline import HeadlineSection
from pushpose.reports.metrics_table import MetricsTableSection
from pushpose.reports.provenance import ProvenanceSection
from pushpose.reports.sensitivity import SensitivitySection
from pushpose.reports.sweep import SweepSection
from pushpose.reports.timeseries import TimeSeriesSection
from pushpose.reports.topdown import TopDownSection

__all__ = [
    "DEFAULT_SECTIONS",
    "REFERENCE",
    "AnimationSection",
    "ChosenSample",
    "HeadlineSection",
    "MetricsTableSection",
    "ProvenanceSection",
    "RenderedReport",
    "ReportBuilder",
    "ReportData",
    "Section",
    "SensitivitySection",
    "SweepSection",
    "TimeSeriesSection",
    "TopDownSection",
    "build_report",
    "default_sections",
]


def default_sections() -> list[Section]:
    """Fresh instances of the standard sections, in report order."""
    return [cls() for cls in DEFAULT_SECTIONS]


DEFAULT_SECTIONS: list[type[Section]] = [
    HeadlineSection,
    SweepSection,
    TimeSeriesSection,
    SensitivitySection,
    TopDownSection,
    AnimationSection,
    MetricsTableSection,
    ProvenanceSection,
]
"""The standard section classes, in report order. Append yours to extend every report."""


def build_report(
    out_dir: str | Path,
    samples,
    metrics,
    trajectories,
    scenarios: Mapping[str, Any],
    provenance: Mapping[str, Any],
    *,
    sections: Sequence[Section] | None = None,
) -> None:
    """Write ``out_dir/index.html`` and ``out_dir/summary.md``, each atomically.

    ``samples``, ``metrics`` and ``trajectories`` are pandas DataFrames (columns as in
    :mod:`pushpose.reports.data`), ``scenarios`` maps scenario names to
    :class:`pushpose.Scenario`, ``provenance`` is a free-form dict. Every section renders in
    memory first: if any raises, the exception propagates and neither file is written or
    replaced. ``out_dir`` is created if needed. ``sections`` replaces the default list.
    """
    data = ReportData.from_inputs(samples, metrics, trajectories, scenarios, provenance)
    ReportBuilder(default_sections() if sections is None else sections).write(out_dir, data)
