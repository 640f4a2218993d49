"""Provenance: how the run was made (command, times, machine, packages, backend settings,
scenario files and their hashes) — whatever keys the provenance dict has."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from pushpose.reports.base import Section
from pushpose.reports.data import ReportData
from pushpose.reports.html import render

__all__ = ["ProvenanceSection"]

ORDER = (
    "command",
    "started",
    "finished",
    "sensitivity_threshold_deg_per_mm",
    "machine",
    "packages",
    "backend_settings",
    "recipes",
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
    "recipes": "Modelling recipes",
    "scenario_files": "Scenario files",
}


class ProvenanceSection(Section):
    """The provenance dict, known keys first in a fixed order, then any others."""

    id = "provenance"
    title = "Provenance"

    def get_context(self, data: ReportData) -> dict[str, Any]:
        prov = dict(data.provenance)
        keys: Sequence[str] = [k for k in ORDER if k in prov] + [k for k in prov if k not in ORDER]
        return {"items": [(k, prov[k]) for k in keys]}

    def render(self, c: Mapping[str, Any]) -> str:
        scalars, blocks, wide = [], [], []
        for k, v in c["items"]:
            title = TITLES.get(k, k.replace("_", " ").capitalize())
            if k == "command":
                scalars.append({"title": title, "kind": "pre", "value": v})
            elif k == "scenario_files" and isinstance(v, Mapping):
                wide.append({"title": title, "kind": "files", "value": v})
            elif k in ("backend_settings", "recipes") and isinstance(v, Mapping):
                wide.append({"title": title, "kind": "two_level", "value": v})
            elif isinstance(v, Mapping):
                blocks.append({"title": title, "value": v})
            else:
                scalars.append({"title": title, "kind": "value", "value": v})
        return render("provenance.html.j2", empty=not c["items"], scalars=scalars, blocks=blocks, wide=wide)
