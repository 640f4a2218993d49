"""The section base and the builder that runs sections into ``index.html`` and ``summary.md``.

A report is a list of :class:`Section` objects. The builder computes every section's context
from the :class:`~pushpose.reports.data.ReportData`, renders it, and only when every section
has rendered writes the two files, each atomically: a failure anywhere leaves the previous
report (or none) in place, never a partial one.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pushpose.atomic import atomic_write_text
from pushpose.reports.data import ReportData
from pushpose.reports.html import page, render

__all__ = ["RenderedReport", "RenderedSection", "ReportBuilder", "Section"]


class Section:
    """One part of the report: compute a context from the data, then render it.

    The public :meth:`build` runs the two hooks; subclasses implement them. To add a section:

    1. Subclass and set ``id`` (the HTML anchor, unique in the report) and ``title`` (its
       heading, also the table-of-contents entry).
    2. Implement :meth:`get_context` ``(data) -> dict``: the numbers, tables and arrays the
       section shows, computed from the :class:`ReportData`. No matplotlib, no HTML here, so
       the context can be tested on its own.
    3. Implement :meth:`render` ``(context) -> str``: the section's body as HTML (without the
       heading), from a jinja2 template: :func:`pushpose.reports.html.render` renders one of
       the package's ``templates/`` with autoescape on (add yours there, or pass any HTML
       you escaped yourself). Draw figures with :mod:`pushpose.reports.figures` and embed
       them as data URIs.
    4. Optionally implement :meth:`markdown` ``(context) -> str``, the section's part of
       ``summary.md`` (empty: none).
    5. Add an instance to :data:`pushpose.reports.DEFAULT_SECTIONS`, or pass your list to
       :func:`pushpose.reports.build_report` (``sections=``). The CLI does not change.

    A section that has nothing to show (no sweep, no trajectories) renders a short note, so
    every report has the same headings.
    """

    id: str = ""
    title: str = ""

    def get_context(self, data: ReportData) -> dict[str, Any]:
        """Compute what the section shows (no drawing)."""
        return {}

    def render(self, context: Mapping[str, Any]) -> str:
        """The section's body as HTML."""
        raise NotImplementedError

    def markdown(self, context: Mapping[str, Any]) -> str:
        """The section's part of ``summary.md`` (markdown), or ``""``."""
        return ""

    def build(self, data: ReportData) -> RenderedSection:
        """Compute, then render: the section's HTML and markdown."""
        if not self.id or not self.title:
            raise TypeError(f"{type(self).__name__} must set 'id' and 'title'")
        t0 = time.perf_counter()
        context = self.get_context(data)
        body = self.render(context)
        md = self.markdown(context)
        return RenderedSection(self.id, self.title, body, md, time.perf_counter() - t0)


@dataclass(frozen=True)
class RenderedSection:
    id: str
    title: str
    html: str
    markdown: str
    seconds: float

    def to_html(self) -> str:
        """The section as HTML: its heading and its body."""
        return render("section.html.j2", s=self, body=_markup(self.html))


def _markup(html: str):
    from markupsafe import Markup

    return Markup(html)


@dataclass(frozen=True)
class RenderedReport:
    """The two documents of a report, in memory, and how long each section took (s)."""

    html: str
    markdown: str
    timings: Mapping[str, float] = field(default_factory=dict)


class ReportBuilder:
    """Runs sections over the data into one HTML page and one markdown summary."""

    def __init__(self, sections: Sequence[Section]):
        ids = [s.id for s in sections]
        dup = {i for i in ids if ids.count(i) > 1}
        if dup:
            raise ValueError(f"duplicate section ids: {', '.join(sorted(dup))}")
        self.sections = list(sections)

    def build(self, data: ReportData) -> RenderedReport:
        """Render every section (matplotlib styled for the report); nothing is written."""
        from pushpose.reports.figures import style

        t0 = time.perf_counter()
        with style():
            parts = [s.build(data) for s in self.sections]
        total = time.perf_counter() - t0
        title = "pushpose comparison: " + (", ".join(data.scenario_names) or "no scenarios")
        prov = data.provenance
        bits = [f"engines: {', '.join(data.engines) or 'none'} against the analytic model"]
        if prov.get("finished") or prov.get("started"):
            bits.append(f"run {prov.get('started', '?')} – {prov.get('finished', '?')}")
        bits.append(f"report built in {total:.1f} s")
        document = page(title, " · ".join(bits), [(p.id, p.title) for p in parts], parts)
        md = [f"# {title}", ""]
        if prov.get("command"):
            md += [f"Command: `{prov['command']}`", ""]
        if prov.get("started") or prov.get("finished"):
            md += [f"Run: {prov.get('started', '?')} – {prov.get('finished', '?')}", ""]
        for p in parts:
            if p.markdown.strip():
                md += [p.markdown.rstrip(), ""]
        timings = {p.id: p.seconds for p in parts}
        timings["total"] = total
        return RenderedReport(document, "\n".join(md), timings)

    def write(self, out_dir: str | Path, data: ReportData) -> RenderedReport:
        """Build, then write ``index.html`` and ``summary.md`` into ``out_dir`` atomically."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        report = self.build(data)
        atomic_write_text(out / "index.html", report.html)
        atomic_write_text(out / "summary.md", report.markdown)
        return report
