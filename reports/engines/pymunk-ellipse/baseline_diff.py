"""Which gate baseline entries moved between two baseline.json files, and by how much.

Prints every entry whose u_max_deg moved by more than 1e-6 (before -> after, all four
metrics), then the largest change of any metric among the other entries, per backend.
Run: .venv/bin/python reports/engines/pymunk-ellipse/baseline_diff.py BEFORE.json AFTER.json
(before: ``git show 409e966:.ci/gate/baseline.json``).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def main() -> None:
    a = json.loads(Path(sys.argv[1]).read_text())
    b = json.loads(Path(sys.argv[2]).read_text())
    same = all(a[k] == b[k] for k in ("format", "drift", "floors"))
    print(f"format, drift and floors unchanged: {same} (drift {b['drift']}, floors {b['floors']})")
    ma, mb = a["metrics"], b["metrics"]
    print(
        f"entries: {len(ma)} before, {len(mb)} after; "
        f"added {sorted(set(mb) - set(ma))}, removed {sorted(set(ma) - set(mb))}"
    )
    rest: dict[str, float] = {}
    for k in sorted(set(ma) & set(mb)):
        if abs(ma[k]["u_max_deg"] - mb[k]["u_max_deg"]) > 1e-6:
            print(k, "  ".join(f"{m} {ma[k][m]:.4g} -> {mb[k][m]:.4g}" for m in ma[k]))
        else:
            be = k.rsplit("/", 1)[1]
            rest[be] = max([rest.get(be, 0.0)] + [abs(ma[k][m] - mb[k][m]) for m in ma[k]])
    print("largest change among the other entries, per backend:", {k: f"{v:.2g}" for k, v in rest.items()})


if __name__ == "__main__":
    main()
