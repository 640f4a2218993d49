"""``make docs-figures``: render the measured figures in the docs from committed results files.

A generated block in a Markdown file sits between two marker lines::

    <!-- figures:begin NAME -->
    ... (rewritten by this script; do not edit by hand)
    <!-- figures:end NAME -->

and NAME is a key of :data:`RENDERERS`, a function that reads one committed results file
(under ``reports/``) and returns the block's Markdown, naming the file, its commit and the
command that made it. ``--check`` rewrites nothing and exits 1 when a block differs from
what its results file gives (for CI). A block naming an unknown renderer, a missing
results file or an unclosed marker is a one-line error and exit 2; files are written
atomically.

Usage: ``python benchmarks/docs_figures.py [--check] [FILE.md ...]`` (default: README.md
and docs/*.md).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]

BEGIN = re.compile(r"^<!-- figures:begin (?P<name>[\w-]+) -->$")
END = "<!-- figures:end {name} -->"


class FiguresError(ValueError):
    """A marker or results file problem (one line)."""


def _load(rel: str) -> dict[str, Any]:
    path = ROOT / rel
    if not path.exists():
        raise FiguresError(f"{rel}: results file missing (run the command that makes it)")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise FiguresError(f"{rel}: not JSON ({exc})") from exc


def _time(seconds: float | None) -> str:
    if seconds is None or (isinstance(seconds, float) and math.isnan(seconds)):
        return "–"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.3g} us"
    if seconds < 1:
        return f"{seconds * 1e3:.3g} ms"
    if seconds < 600:
        return f"{seconds:.3g} s"
    return f"{seconds / 3600:.3g} h"


def _source(rel: str, data: dict[str, Any]) -> str:
    return f"From `{rel}` (commit `{data.get('commit', 'unknown')}`, command `{data.get('command', '?')}`)."


def render_bench(_: str) -> str:
    """The performance table from reports/bench/results.json (the latest bench run)."""
    rel = "reports/bench/results.json"
    data = _load(rel)
    machine = data.get("machine", {})
    lines = [
        _source(rel, data)
        + f" Machine: {machine.get('platform', '?')}, {machine.get('cpus', '?')} CPUs,"
        + f" started {data.get('started', '?')}"
        + (
            f", load average {machine['load_average'][0]:.1f} -> {machine['load_average'][1]:.1f}"
            if "load_average" in machine
            else ""
        )
        + ".",
        "",
        "| key | median | IQR | runs | min – max | paper (Sparcstation 20) | checked |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    paper = data.get("paper_s", {})
    for key, r in data["results"].items():
        extra = f"; peak memory {r['peak_memory_mb']:.0f} MB" if "peak_memory_mb" in r else ""
        lines.append(
            f"| `{key}` | {_time(r['median_s'])} | {_time(r.get('iqr_s'))} | {r['runs']} "
            f"| {_time(r['min_s'])} – {_time(r['max_s'])} | {_time(paper.get(key))} "
            f"| {r.get('check', '–')}{extra} |"
        )
    for key, value in data.get("ratios", {}).items():
        lines.append(f"| `{key}` (ratio of medians) | {value:.3g}x | | | | | |")
    return "\n".join(lines)


def render_table1(_: str) -> str:
    """Table 1's rows from reports/table1/table1.json (the committed full run)."""
    rel = "reports/table1/table1.json"
    data = _load(rel)
    lines = [
        _source(rel, data) + f" Seed {data['seed']}, whole run {data['wall_s']:.0f} s of wall time.",
        "",
        "| row | setting | tests | draws | rejected | successes | ratio | ambiguous | not found "
        "| numerical | paper ratio |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in data["rows"]:
        paper = r.get("paper_success_ratio")
        paper_s = "–" if paper is None else f"{100 * paper:.1f} %"
        lines.append(
            f"| {r['type']} | {r['setting']} | {r['tests']} | {r['draws']} | {r['rejected']} "
            f"| {r['successes']} | {100 * r['success_ratio']:.1f} % | {r['ambiguous']} "
            f"| {r['not_found']} | {r['numerical']} | {paper_s} |"
        )
    return "\n".join(lines)


def render_agreement(_: str) -> str:
    """Per-scenario agreement of each engine with the analytic model, from
    reports/agreement/summary.json (``benchmarks/agreement.py``)."""
    rel = "reports/agreement/summary.json"
    data = _load(rel)
    engines = data["engines"]
    head = " | ".join(f"{e}: worst / median u_max; worst theta_end; worst u_max of all" for e in engines)
    lines = [
        _source(rel, data),
        "",
        f"| scenario (samples, non-sensitive) | {head} |",
        "| --- |" + " --- |" * len(engines),
    ]
    for sc in data["scenarios"]:
        cells = []
        for e in engines:
            m = sc["engines"].get(e)
            if m is None:
                cells.append("(not run)")
                continue
            cells.append(
                f"{m['u_max_deg_worst']:.3g} / {m['u_max_deg_median']:.3g} deg; "
                f"{m['theta_end_deg_worst']:.3g} deg; all samples {m['u_max_deg_worst_all']:.3g} deg"
                + (f" ({m['failed']} failed: samples {m['failed_samples']})" if m.get("failed") else "")
            )
        lines.append(f"| {sc['name']} ({sc['samples']}, {sc['non_sensitive']}) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


#: Renderer name -> function(file it is rendered into) -> Markdown.
RENDERERS: dict[str, Callable[[str], str]] = {
    "bench": render_bench,
    "table1": render_table1,
    "agreement": render_agreement,
}


def render_file(path: Path) -> str:
    """The text of ``path`` with every generated block rewritten."""
    rel = str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)
    lines = path.read_text().split("\n")
    out: list[str] = []
    i = 0
    while i < len(lines):
        m = BEGIN.match(lines[i])
        out.append(lines[i])
        i += 1
        if not m:
            continue
        name = m["name"]
        if name not in RENDERERS:
            raise FiguresError(f"{rel}: unknown figures block '{name}' (known: {', '.join(RENDERERS)})")
        end = END.format(name=name)
        try:
            j = lines.index(end, i)
        except ValueError:
            raise FiguresError(f"{rel}: figures block '{name}' has no '{end}' line") from None
        out += RENDERERS[name](rel).split("\n")
        out.append(end)
        i = j + 1
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    from pushpose.atomic import atomic_write_text

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", type=Path, help="Markdown files (default: README.md, docs/*.md)")
    ap.add_argument("--check", action="store_true", help="exit 1 if a block is out of date; write nothing")
    args = ap.parse_args(argv)
    files = [f.resolve() for f in args.files] or [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    stale = []
    try:
        rendered = {f: render_file(f) for f in files}
    except (FiguresError, OSError, KeyError) as exc:
        print(f"docs-figures: {exc}", file=sys.stderr)
        return 2
    for f, text in rendered.items():
        if text != f.read_text():
            stale.append(f)
            if not args.check:
                atomic_write_text(f, text)
    for f in stale:
        print(f"{'stale' if args.check else 'rendered'}: {f.relative_to(ROOT)}")
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    sys.exit(main())
