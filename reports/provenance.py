"""Provenance: how the run was made (command, times, machine, packages, backend settings,
scenario files and their hashes) — whatever keys the provenance dict has."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from pushpose.reports.base import Section
from pushpose.reports.data import ReportData
from pushpose.reports.html import definition_list, esc, table

__all__ = ["ProvenanceSection", "render_value"]

ORDER = (
    "command",
    "started",
    "finished",
    "sensitivity_threshold_deg_per_mm",
    "machine",
    "packages",
    "backend_settings",
    "scenario_files",
)
TITLES = {
    "command": "Command",
    "started": "Started",
    "finished": "Finished",
    "sensitivity_threshold_deg_per_mm": "Sensitivity threshold (deg/mm)",
    "machine": "Machine",
    "packages": "Packages",
    "backend_settings": "Backend settings",
    "scenario_files": "Scenario files",
}


def render_value(value: Any, depth: int = 0) -> str:
    """Any JSON-like value as HTML: mappings as key/value tables, lists inline."""
    if isinstance(value, Mapping):
        if not value:
            return '<span class="muted">(empty)</span>'
        if depth >= 1 and all(not isinstance(v, Mapping | list | tuple) for v in value.values()):
            return ", ".join(f"<code>{esc(k)}</code> = {esc(v)}" for k, v in value.items())
        rows = [[esc(k), render_value(v, depth + 1)] for k, v in value.items()]
        return table(["key", "value"], rows, cls="kv", raw=True)
    if isinstance(value, list | tuple):
        return ", ".join(render_value(v, depth + 1) for v in value) or "–"
    if value is None:
        return '<span class="muted">–</span>'
    return esc(value)


def _scenario_files(files: Mapping[str, Any]) -> str:
    rows = []
    for name, info in files.items():
        if isinstance(info, Mapping):
            rows.append(
                [
                    esc(name),
                    f"<code>{esc(info.get('path', ''))}</code>",
                    f"<code>{esc(info.get('sha256', ''))}</code>",
                ]
            )
        else:
            rows.append([esc(name), esc(info), ""])
    html = table(["scenario", "path", "sha256"], rows, cls="kv", raw=True)
    return html.replace("<td><code>", '<td class="hash"><code>')


def _two_level(d: Mapping[str, Any], key_name: str) -> str:
    if not all(isinstance(v, Mapping) for v in d.values()):
        return render_value(d)
    rows = [[esc(k), render_value(v, 1)] for k, v in d.items()]
    return table([key_name, "settings"], rows, cls="kv", raw=True)


class ProvenanceSection(Section):
    """The provenance dict, known keys first in a fixed order, then any others."""

    id = "provenance"
    title = "Provenance"

    def get_context(self, data: ReportData) -> dict[str, Any]:
        prov = dict(data.provenance)
        keys: Sequence[str] = [k for k in ORDER if k in prov] + [k for k in prov if k not in ORDER]
        return {"items": [(k, prov[k]) for k in keys]}

    def render(self, c: Mapping[str, Any]) -> str:
        if not c["items"]:
            return '<p class="muted">No provenance was recorded.</p>'
        scalars, blocks, wide = {}, [], []
        for k, v in c["items"]:
            title = TITLES.get(k, k.replace("_", " ").capitalize())
            if k == "command":
                scalars[title] = f"<pre>{esc(v)}</pre>"
            elif k == "scenario_files" and isinstance(v, Mapping):
                wide.append(f"<h3>{esc(title)}</h3>{_scenario_files(v)}")
            elif k == "backend_settings" and isinstance(v, Mapping):
                wide.append(f"<h3>{esc(title)}</h3>{_two_level(v, 'backend')}")
            elif isinstance(v, Mapping):
                blocks.append(f"<h3>{esc(title)}</h3>{render_value(v)}")
            else:
                scalars[title] = render_value(v)
        head = definition_list(scalars) if scalars else ""
        grid = f'<div class="grid2">{"".join(f"<div>{b}</div>" for b in blocks)}</div>'
        return head + grid + "".join(f'<div class="wide">{w}</div>' for w in wide)
