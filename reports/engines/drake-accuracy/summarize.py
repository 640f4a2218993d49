"""Markdown table of measure.py results: per sweep, samples, non-sensitive, failed, worst and
median max |du| (deg) over the non-sensitive samples, and the mean CPU time per push (s).

Run: .venv/bin/python reports/engines/drake-accuracy/summarize.py RESULT.json [...] > summary.md
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np


def table(paths: list[str]) -> str:
    lines = [
        "| results file | sweep | samples | non-sensitive | failed (non-sensitive) | worst max abs du (deg) "
        "| median max abs du (deg) | worst abs dtheta_end (deg) | CPU per push (s) |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for p in paths:
        doc = json.loads(Path(p).read_text())
        rows = doc["rows"]
        for sweep in dict.fromkeys(r["sweep"] for r in rows):
            part = [r for r in rows if r["sweep"] == sweep]
            ns = [r for r in part if r["sensitive"] is not True]
            ok = [r for r in ns if not r["error"] and not math.isnan(r["u_max_deg"])]
            du = [r["u_max_deg"] for r in ok]
            lines.append(
                f"| {Path(p).name} | {sweep} | {len(part)} | {len(ns)} | "
                f"{sum(1 for r in part if r['error'])} ({len(ns) - len(ok)}) | "
                f"{max(du):.3f} | {np.median(du):.3f} | {max(r['theta_end_deg'] for r in ok):.3f} | "
                f"{np.mean([r['cpu_s'] for r in part]):.2f} |"
            )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.stdout.write(table(sys.argv[1:]))
