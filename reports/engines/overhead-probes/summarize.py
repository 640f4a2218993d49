"""Before/after overhead table from ``measure.py`` files: per engine, recipe and probe, the
minimum push CPU time and the minimum raw step CPU time over every run of a side, and their
ratio with the push's steps; whether the two sides' pushes are bit-identical (the hashes).

Run: .venv/bin/python reports/engines/overhead-probes/summarize.py DIR [PREFIX...] > DIR/summary.md
(the files DIR/PREFIX-*.json of each side; default the prefixes before and after)
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def side(files: list[Path]) -> tuple[dict, list]:
    rows: dict = {}
    loads = []
    for f in files:
        doc = json.loads(f.read_text())
        loads += [doc["load_before"][0], doc["load_after"][0]]
        for r in doc["rows"]:
            if "note" in r:
                continue
            key = (r["engine"], r["recipe"], r["scenario"])
            cur = rows.setdefault(key, {"cpu": [], "raw": [], "steps": r["steps"], "hash": set()})
            cur["cpu"] += r["cpu_s_all"]
            cur["raw"] += r["raw_step_s_all"]
            cur["hash"].add(r["trajectory_sha256"])
    return rows, loads


def main(argv: list[str]) -> int:
    d, prefixes = Path(argv[0]), argv[1:] or ["before", "after"]
    sides = [side(sorted(d.glob(f"{p}-*.json"))) for p in prefixes]
    print(
        "Load average (1 min) during the runs: "
        + ", ".join(f"{p} {min(ld):.1f}-{max(ld):.1f}" for p, (_, ld) in zip(prefixes, sides, strict=True))
        + "."
    )
    print()
    print(
        "| engine | recipe | probe | steps | "
        + " | ".join(f"{p}: push CPU / raw step / overhead" for p in prefixes)
        + " | trajectory (the sides that ran it) |"
    )
    print("|---|---|---|---|" + "---|" * len(prefixes) + "---|")
    keys = sorted(set().union(*(rows.keys() for rows, _ in sides)))
    for key in keys:
        cells, hashes, steps = [], [], None
        for rows, _ in sides:
            r = rows.get(key)
            if r is None:
                cells.append("—")
                continue
            cpu, raw = min(r["cpu"]), min(r["raw"])
            steps = r["steps"]
            cells.append(f"{cpu:.3f} s / {raw * 1e6:.1f} µs / **{cpu / (r['steps'] * raw):.2f}×**")
            hashes.append(r["hash"])
        same = len(hashes) > 1 and all(h == hashes[0] and len(h) == 1 for h in hashes)
        print(
            f"| {key[0]} | {key[1]} | {key[2]} | {steps} | "
            + " | ".join(cells)
            + f" | {'bit-identical' if same else 'differs'} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
