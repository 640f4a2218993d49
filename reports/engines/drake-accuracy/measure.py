"""Drake against the analytic model on chosen samples of bundled sweeps (in-process).

For every sample: max |du| (deg), |dtheta_end| (deg), the analytic sensitivity flag, the
push's CPU time (s, ``time.process_time`` around ``run``) and the failure message if any.
Results are cached per (scenario, sample) for the analytic side only.

Run: .venv/bin/python reports/engines/drake-accuracy/measure.py SWEEP [SWEEP ...]
       [--samples all|I,J,K] [--set key=value ...] [--json OUT.json]
(SWEEP is a bundled scenario name, e.g. figure5-triangle.)
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

import pushpose
from pushpose.studies.compare import agreement, sensitivity

ROOT = Path(__file__).resolve().parents[3]


def _value(text: str):
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("sweeps", nargs="+")
    ap.add_argument("--samples", default="all")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--json", default=None)
    ap.add_argument("--no-sens", action="store_true", help="skip the sensitivity flag")
    a = ap.parse_args(argv)
    settings = {k: _value(v) for k, v in (s.split("=", 1) for s in a.set)}
    rows = []
    for name in a.sweeps:
        sc = pushpose.load_scenario(ROOT / "scenarios" / f"{name}.toml")
        values = list(sc.sweep.values)
        idx = range(len(values)) if a.samples == "all" else [int(i) for i in a.samples.split(",")]
        for i in idx:
            s = sc.replace_value(sc.sweep.parameter, float(values[i]))
            ref = pushpose.simulate(s, "analytic").to_dataframe()
            sens = None if a.no_sens else bool(sensitivity(s).sensitive)
            t0 = time.process_time()
            try:
                traj = pushpose.make_backend("drake", **settings).run(s)
                cpu = time.process_time() - t0
                err = agreement(ref, traj.to_dataframe())
                row = {
                    "sweep": name,
                    "i": i,
                    "value": float(values[i]),
                    "sensitive": sens,
                    "cpu_s": cpu,
                    "u_max_deg": err["u_max_deg"],
                    "theta_end_deg": err["theta_end_deg"],
                    "steps": traj.meta.get("steps"),
                    "error": "",
                }
            except Exception as exc:
                row = {
                    "sweep": name,
                    "i": i,
                    "value": float(values[i]),
                    "sensitive": sens,
                    "cpu_s": time.process_time() - t0,
                    "u_max_deg": math.nan,
                    "theta_end_deg": math.nan,
                    "steps": None,
                    "error": f"{type(exc).__name__}: {exc}",
                }
            rows.append(row)
            print(
                f"{name:36s} {i:3d} s0={row['value']:.4f} sens={sens!s:5s} du={row['u_max_deg']:.3f} "
                f"dth={row['theta_end_deg']:.3f} cpu={row['cpu_s']:.2f} {row['error'][:80]}",
                flush=True,
            )
    for name in a.sweeps:
        part = [r for r in rows if r["sweep"] == name]
        ns = [r["u_max_deg"] for r in part if r["sensitive"] is not True and not r["error"]]
        fails = sum(1 for r in part if r["error"] and r["sensitive"] is not True)
        if ns:
            print(
                f"SUMMARY {name}: non-sensitive {len(ns)} worst {max(ns):.3f} median {np.median(ns):.3f} "
                f"failed(non-sens) {fails} cpu/push {np.mean([r['cpu_s'] for r in part]):.2f}"
            )
    if a.json:
        Path(a.json).write_text(
            json.dumps(
                {"command": " ".join(["measure.py", *argv]), "settings": settings, "rows": rows}, indent=1
            )
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
