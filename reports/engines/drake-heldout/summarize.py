"""Per-sweep before/after table of the nearest-feature polygon wall.

Before: ``reports/engines/drake-tangent/default-all.json`` (the defaults with one box per
edge, commit 5917083; ``bundled-worst.json`` reproduces its worst samples with ``walls =
"boxes"`` on this code to the printed digits). After: ``polygons-all.json`` (every sample of
every bundled polygon sweep at the new default). Sensitivity flags from
``reports/engines/drake-accuracy/default-polygons.json``. Held-out: ``heldout-polygons.json``
(both recipes, its own flags).

Run: .venv/bin/python reports/engines/drake-heldout/summarize.py > reports/engines/drake-heldout/summary.md
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
HERE = Path(__file__).resolve().parent


def _rows(path: Path) -> list[dict]:
    return json.loads(path.read_text())["rows"]


def main() -> int:
    sens = {
        (r["sweep"], r["i"]): r["sensitive"]
        for r in _rows(ROOT / "reports/engines/drake-accuracy/default-polygons.json")
    }
    before = {(r["sweep"], r["i"]): r for r in _rows(ROOT / "reports/engines/drake-tangent/default-all.json")}
    after = {(r["scenario"], r["i"]): r for r in _rows(HERE / "polygons-all.json")}
    print(
        "Made by `.venv/bin/python reports/engines/drake-heldout/summarize.py` "
        "(its docstring names the files).\n"
    )
    print("## Bundled polygon sweeps, every sample: per-edge boxes (before) / nearest-feature box (after)\n")
    print(
        "| sweep | non-sensitive | worst max abs du before / after (deg) | median before / after "
        "| worst of all samples before / after | samples changed by > 0.01 deg (non-sens.) "
        "| failed after |"
    )
    print("|---|---:|---|---|---|---|---:|")
    for sweep in dict.fromkeys(k[0] for k in after):
        keys = [k for k in after if k[0] == sweep]
        ns = [k for k in keys if sens.get(k) is False]
        b = [before[k]["u_max_deg"] for k in ns]
        a = [after[k]["u_max_deg"] for k in ns]
        ball = max(before[k]["u_max_deg"] for k in keys)
        aall = max(after[k]["u_max_deg"] for k in keys)
        moved = [
            (k[1], before[k]["u_max_deg"], after[k]["u_max_deg"])
            for k in ns
            if abs(after[k]["u_max_deg"] - before[k]["u_max_deg"]) > 0.01
        ]
        failed = sum(1 for k in keys if after[k]["error"])
        moved_s = "; ".join(f"{i}: {x:.3f} -> {y:.3f}" for i, x, y in moved) or "none"
        print(
            f"| {sweep} | {len(ns)} | {max(b):.3f} / {max(a):.3f} "
            f"| {statistics.median(b):.3f} / {statistics.median(a):.3f} "
            f"| {ball:.3f} / {aall:.3f} | {moved_s} | {failed} |"
        )
    print("\n## Held-out polygons (`.ci/gate/heldout-0[0-7]-polygon.toml`), both samples\n")
    print(
        "| scenario | sample | sensitive | boxes: max abs du, contact mismatch "
        "| nearest-feature: max abs du, contact mismatch |"
    )
    print("|---|---:|---|---|---|")
    ho = _rows(HERE / "heldout-polygons.json")
    for r in ho:
        if r["recipe"] != "default":
            continue
        b = next(
            x for x in ho if x["scenario"] == r["scenario"] and x["i"] == r["i"] and x["recipe"] == "boxes"
        )
        print(
            f"| {r['scenario']} | {r['i']} | {r['sensitive']} "
            f"| {b['u_max_deg']:.3f}, {b['contact_mismatch_fraction']:.3f} "
            f"| {r['u_max_deg']:.3f}, {r['contact_mismatch_fraction']:.3f} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
