"""Drake on every sample of scenario files at one recipe, for the candidate stiction tolerance.

Every sample of each FILE runs in this process: the analytic push, its sensitivity flag
(``pushpose.studies.compare.sensitivity``, the runner's exemption) and the Drake push at the
backend settings ``--set key=value`` with, optionally, the plant-wide stiction tolerance
``--stiction V`` (m/s; patched into the plant config as in ``probe.py``, one value per
process). One row per sample: max |du|, |dtheta_end| (deg), the contact mismatch
fraction, the sensitivity flag, the Drake push's CPU time (s) and the error if it failed;
then per file the worst and median max |du| over the non-sensitive samples that ran, the
worst over all samples, the failures and the summed Drake CPU time. Written atomically.

Run: .venv/bin/python reports/engines/drake-creep/sweep.py FILE [...] [--set k=v ...]
       [--stiction V] --json OUT.json
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from probe import _value, patch_config


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("files", nargs="+")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--stiction", type=float, default=None)
    ap.add_argument("--json", required=True)
    a = ap.parse_args(argv)
    patch_config(a.stiction, None)
    import pushpose
    from pushpose.studies.compare import agreement, sensitivity

    settings = {k: _value(v) for k, v in (s.split("=", 1) for s in a.set)}
    rows, files = [], []
    for path in a.files:
        sc0 = pushpose.load_scenario(path)
        backend = pushpose.make_backend("drake", **settings)
        if backend.unsupported(sc0) is not None:
            files.append({"file": path, "name": sc0.name, "unsupported": str(backend.unsupported(sc0))})
            continue
        values = list(sc0.sweep.values) if sc0.sweep else [None]
        mine = []
        for i, v in enumerate(values):
            sc = sc0 if v is None else sc0.replace_value(sc0.sweep.parameter, float(v))
            ref = pushpose.simulate(sc, "analytic").to_dataframe()
            row = {"scenario": sc0.name, "i": i, "sensitive": bool(sensitivity(sc).sensitive)}
            t0 = time.process_time()
            try:
                traj = backend.run(sc)
                err = agreement(ref, traj.to_dataframe())
                row |= {k: err[k] for k in ("u_max_deg", "theta_end_deg", "contact_mismatch_fraction")}
                row["error"] = ""
            except Exception as exc:  # a failed push is a row, never a skip
                row |= {"u_max_deg": math.nan, "theta_end_deg": math.nan, "error": str(exc)[:200]}
            row["cpu_s"] = time.process_time() - t0
            mine.append(row)
            print(
                f"{sc0.name:36s} {i:3d} u {row['u_max_deg']:.4f} sens {row['sensitive']} {row['error']}",
                flush=True,
            )
        ok = [r for r in mine if not r["error"]]
        gated = [r["u_max_deg"] for r in ok if not r["sensitive"]]
        files.append(
            {
                "file": path,
                "name": sc0.name,
                "samples": len(mine),
                "non_sensitive": sum(not r["sensitive"] for r in mine),
                "failed": [r["i"] for r in mine if r["error"]],
                "u_max_deg_worst": max(gated) if gated else None,
                "u_max_deg_worst_sample": max(
                    (r for r in ok if not r["sensitive"]), key=lambda r: r["u_max_deg"]
                )["i"]
                if gated
                else None,
                "u_max_deg_median": float(np.median(gated)) if gated else None,
                "u_max_deg_worst_all": max(r["u_max_deg"] for r in ok) if ok else None,
                "cpu_s": sum(r["cpu_s"] for r in mine),
            }
        )
        rows += mine
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    out = {
        "command": " ".join([".venv/bin/python", *sys.argv]),
        "commit": commit,
        "settings": settings,
        "stiction": a.stiction,
        "files": files,
        "rows": rows,
    }
    tmp = a.json + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(out, fh, indent=1)
    os.replace(tmp, a.json)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
