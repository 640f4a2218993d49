"""Per-sweep comparison of measure.py results files, on the same samples.

The sensitivity flag of each (sweep, sample) is taken from the first file that has it (a
run with ``--no-sens`` has none), so files measured without it are judged on the same
non-sensitive samples. Printed per sweep and file: non-sensitive samples, failed ones (with
the failure's first words), worst and median max |du| (deg), worst |dtheta_end| (deg) and the
mean CPU time per push (s), as a Markdown table.

Run: .venv/bin/python reports/engines/drake-tangent/compare.py FILE.json [FILE.json ...]
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np


def main(argv: list[str]) -> int:
    files = [("/".join(Path(p).parts[-2:]), json.loads(Path(p).read_text())["rows"]) for p in argv]
    sens: dict[tuple[str, int], bool] = {}
    for _, rows in files:
        for r in rows:
            if r["sensitive"] is not None:
                sens.setdefault((r["sweep"], r["i"]), bool(r["sensitive"]))
    sweeps = list(dict.fromkeys(r["sweep"] for _, rows in files for r in rows))
    print(
        "| sweep | file | non-sensitive | failed (non-sensitive) | worst max abs du (deg) "
        "| median max abs du (deg) | worst abs dtheta_end (deg) | CPU per push (s) |"
    )
    print("|---|---|---:|---|---:|---:|---:|---:|")
    for sweep in sweeps:
        for name, rows in files:
            part = [r for r in rows if r["sweep"] == sweep]
            if not part:
                continue
            ns = [r for r in part if not sens.get((sweep, r["i"]), False)]
            ok = [r for r in ns if not r["error"]]
            fails = [f"{r['i']}: {r['error'].split(':', 1)[1][:48].strip()}" for r in ns if r["error"]]
            du = [r["u_max_deg"] for r in ok]
            dth = [r["theta_end_deg"] for r in ok]
            worst = f"{max(du):.3f}" if du else "-"
            med = f"{np.median(du):.3f}" if du else "-"
            wth = f"{max(dth):.3f}" if dth else "-"
            cpu = np.mean([r["cpu_s"] for r in part])
            failed = f"{len(fails)}" + (f" ({'; '.join(fails)})" if fails else "")
            print(f"| {sweep} | {name} | {len(ns)} | {failed} | {worst} | {med} | {wth} | {cpu:.2f} |")
            if any(math.isnan(x) for x in du):
                raise SystemExit(f"{name}: a NaN error without a failure message")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
