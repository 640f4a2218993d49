"""Drake against the analytic model on chosen samples of scenario files (in-process).

Like ``reports/engines/drake-accuracy/measure.py`` but on any scenario file (the held-out
gate files are not bundled sweeps): every ``FILE[:I,J,...]`` (all samples without a list)
is run at the given settings for each ``--recipe NAME:key=value,key=value`` (``default`` is
always first, with no overrides), and one row per (file, sample, recipe) is written: max
|du|, |dtheta_end| (deg), the contact mismatch fraction, the analytic sensitivity flag, the
push's CPU time (s) and the error message if it failed.

Run: .venv/bin/python reports/engines/drake-heldout/measure.py FILE[:I,J] [...]
       [--recipe NAME:k=v,k=v ...] [--no-sens] --json OUT.json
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

import pushpose
from pushpose.studies.compare import agreement, sensitivity

sys.path.insert(0, str(Path(__file__).resolve().parent))
from trace_push import _value


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("files", nargs="+")
    ap.add_argument("--recipe", action="append", default=[])
    ap.add_argument("--no-sens", action="store_true")
    ap.add_argument("--json", required=True)
    a = ap.parse_args(argv)
    recipes = {"default": {}}
    for text in a.recipe:
        name, _, kv = text.partition(":")
        recipes[name] = {k: _value(v) for k, v in (p.split("=", 1) for p in kv.split(",") if p)}
    rows = []
    for spec in a.files:
        path, _, idx = spec.partition(":")
        sc0 = pushpose.load_scenario(path)
        values = list(sc0.sweep.values) if sc0.sweep else [None]
        samples = [int(i) for i in idx.split(",")] if idx else range(len(values))
        for i in samples:
            sc = sc0 if values[i] is None else sc0.replace_value(sc0.sweep.parameter, float(values[i]))
            ref = pushpose.simulate(sc, "analytic").to_dataframe()
            sens = None if a.no_sens else bool(sensitivity(sc).sensitive)
            for name, settings in recipes.items():
                t0 = time.process_time()
                row = {"scenario": sc0.name, "i": i, "recipe": name, "settings": settings, "sensitive": sens}
                try:
                    traj = pushpose.make_backend("drake", **settings).run(sc)
                    err = agreement(ref, traj.to_dataframe())
                    row |= {k: err[k] for k in ("u_max_deg", "theta_end_deg", "contact_mismatch_fraction")}
                    row |= {"error": ""}
                except Exception as exc:  # a failed push is a row, never a skip
                    row |= {"u_max_deg": math.nan, "theta_end_deg": math.nan, "error": str(exc)[:200]}
                row["cpu_s"] = time.process_time() - t0
                rows.append(row)
                print(
                    f"{sc0.name:36s} {i:3d} {name:10s} u {row['u_max_deg']:.4f} th {row['theta_end_deg']:.4f}"
                    f" sens {sens} {row['error']}",
                    flush=True,
                )
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    out = {"command": " ".join([".venv/bin/python", *sys.argv]), "commit": commit, "rows": rows}
    tmp = a.json + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(out, fh, indent=1)
    os.replace(tmp, a.json)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
