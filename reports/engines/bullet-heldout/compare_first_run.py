"""Bullet on every held-out sample: the first run (a CSV of the gate's columns) against
``after/heldout-*-metrics.csv``; a Markdown table of u_max and theta_end (deg), the
sensitivity flag and whether the sample is within the gate's tolerances.

Run: .venv/bin/python reports/engines/bullet-heldout/compare_first_run.py FIRST_RUN.csv
     > reports/engines/bullet-heldout/after/heldout-summary.md
"""

import csv
import sys
from pathlib import Path


def rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


here = Path(__file__).resolve().parent
first = {(r["scenario"], r["sample"]): r for r in rows(sys.argv[1]) if r["backend"] == "bullet"}
print(
    "| scenario | sample | sensitive | u_max before | u_max after | theta_end before | "
    "theta_end after | within before | within after |"
)
print("|---|---:|---|---:|---:|---:|---:|---|---|")
for path in sorted(here.glob("after/heldout-*-metrics.csv")):
    for r in rows(path):
        b = first[(r["scenario"], r["sample"])]
        print(
            f"| {r['scenario']} | {r['sample']} | {r['sensitive']} | {float(b['u_max_deg']):.3f} | "
            f"{float(r['u_max_deg']):.3f} | {float(b['theta_end_deg']):.3f} | "
            f"{float(r['theta_end_deg']):.3f} | {b['within_tolerance']} | {r['within_tolerance']} |"
        )
