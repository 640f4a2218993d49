"""Alternate old (/work/main) and new (worktree) interpreters: pair.py ROUNDS REPS ENGINE:RECIPE:PROBE ...
Each round runs ovh.py once per interpreter (order alternating); prints per-run lines and a summary."""

import json
import statistics
import subprocess
import sys
from pathlib import Path

rounds, reps = int(sys.argv[1]), sys.argv[2]
cases = [c.split(":") for c in sys.argv[3:]]
exes = {"old": "/work/main/.venv/bin/python", "new": "/work/wt/pd-glue/.venv/bin/python"}
res = {}
for rnd in range(rounds):
    order = ["old", "new"] if rnd % 2 == 0 else ["new", "old"]
    for eng, rec, probe in cases:
        for side in order:
            out = subprocess.run(
                [exes[side], str(Path(__file__).with_name("ovh.py")), eng, rec, probe, reps],
                capture_output=True,
                text=True,
                timeout=900,
            )
            if out.returncode:
                print("FAIL", side, eng, rec, probe, out.stderr[-500:])
                continue
            d = json.loads(out.stdout.strip().splitlines()[-1])
            res.setdefault((eng, rec, probe, side), []).append(d)
            print(
                rnd,
                side,
                eng,
                rec,
                probe,
                f"push min {min(d['push']):.4f} s raw min {1e6 * min(d['raw']):.2f} us "
                f"ovh_min {d['ovh_min']:.3f} ovh_med {d['ovh_med']:.3f} load {d['load']:.2f}",
                flush=True,
            )
print("\nsummary (median over rounds of each run's figures; [min-max])")
for eng, rec, probe in cases:
    for side in ("old", "new"):
        ds = res.get((eng, rec, probe, side), [])
        if not ds:
            continue
        pm = [min(d["push"]) for d in ds]
        rw = [min(d["raw"]) * 1e6 for d in ds]
        om = [d["ovh_min"] for d in ds]
        od = [d["ovh_med"] for d in ds]
        ld = [d["load"] for d in ds]

        def f(v, n=3):
            return f"{statistics.median(v):.{n}f} [{min(v):.{n}f}-{max(v):.{n}f}]"

        print(
            f"{eng} {rec} {probe} {side}: push cpu {f(pm, 4)} s, raw step {f(rw, 2)} us, "
            f"overhead(min) {f(om)}, overhead(med) {f(od)}, steps {ds[0]['steps']}, "
            f"load {f(ld, 2)}, runs {len(ds)}"
        )
