"""Overheads on the scorecard's probes, with more repeats than the scorecard takes.

For each ``ENGINE[:RECIPE]`` (a scorecard recipe name, default ``default``) and each probe of
:data:`pushpose.studies.scorecard.OVERHEAD_PROBES`, calls the scorecard's own ``_overhead``
``REPEATS`` times (each call the minimum of ``OVERHEAD_REPEATS`` pushes and raw timings) and
keeps the minimum push CPU time and the minimum raw step CPU time over all of them: the
overhead is their ratio with the push's steps. CPU (process) time, so other processes enter
only through shared caches and clock; the load average is recorded before and after.

Also writes, per case, a SHA-256 of the push's trajectory (every array and meta['steps']) so
that two code versions' pushes can be compared bit for bit.

Run: .venv/bin/python reports/engines/overhead-probes/measure.py OUT.json REPEATS ENGINE[:RECIPE]...
     [--extra=SCENARIO]...
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

import pushpose
from pushpose.registry import get_backend
from pushpose.studies import scorecard as sc_mod


def trajectory_hash(traj) -> str:
    """SHA-256 over the trajectory's arrays (bytes, in a fixed order) and its step count."""
    h = hashlib.sha256()
    for name in ("t", "finger", "pose", "u", "s", "normal_force"):
        h.update(np.ascontiguousarray(getattr(traj, name), dtype=float).tobytes())
    h.update(np.asarray(traj.contact).astype(str).tobytes())
    for k in sorted(traj.extra):
        v = np.asarray(traj.extra[k])
        h.update(k.encode() + (v.astype(str) if v.dtype == object else v).tobytes())
    h.update(str(traj.meta.get("steps")).encode())
    return h.hexdigest()


def main(argv: list[str]) -> int:
    extra = [a.split("=", 1)[1] for a in argv if a.startswith("--extra=")]
    argv = [a for a in argv if not a.startswith("--extra=")]
    out, repeats, cases = Path(argv[0]), int(argv[1]), argv[2:]
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout
    dirty = bool(
        subprocess.run(
            ["git", "status", "--porcelain", "engines", "studies"], capture_output=True, text=True
        ).stdout.strip()
    )
    doc = {
        "command": " ".join([".venv/bin/python reports/engines/overhead-probes/measure.py", *argv]),
        "commit": commit.strip() + ("-dirty" if dirty else ""),
        "pushpose": str(Path(pushpose.__file__).parent),  # which code ran (the base tree or this one)
        "load_before": os.getloadavg(),
        "rows": [],
    }
    probes = {key: sc_mod.overhead_probe(name, s0) for key, name, s0 in sc_mod.OVERHEAD_PROBES}
    for name in extra:  # --extra=SCENARIO: one more probe, at the probes' s0
        probes[f"overhead_{name}"] = sc_mod.overhead_probe(name, sc_mod.OVERHEAD_PROBES[0][2])
    for case in cases:
        engine, _, recipe_name = case.partition(":")
        recipe = next(r for r in sc_mod.recipes_for(engine) if r.name == (recipe_name or "default"))
        for key, probe in probes.items():
            runs = [sc_mod._overhead(recipe, probe) for _ in range(repeats)]
            if runs[0].get("note"):  # not modelled, or failed: the reason instead of figures
                row = {"engine": engine, "recipe": recipe.name, "probe": key, "note": runs[0]["note"]}
                print(json.dumps(row), flush=True)
                doc["rows"].append(row)
                continue
            cpu = min(r["cpu_s"] for r in runs)
            raw = min(r["raw_step_s"] for r in runs)
            steps = runs[0]["steps"]
            cls = get_backend(engine)
            sim = cls(**dict(recipe.settings))
            traj = sim._simulate(probe, sim.settings_for(probe))
            row = {
                "engine": engine,
                "recipe": recipe.name,
                "probe": key,
                "scenario": probe.name,
                "s0_m": float(probe.start.s0),
                "steps": steps,
                "cpu_s": cpu,
                "raw_step_s": raw,
                "overhead": cpu / (steps * raw) if steps else math.nan,
                "cpu_s_all": [r["cpu_s"] for r in runs],
                "raw_step_s_all": [r["raw_step_s"] for r in runs],
                "trajectory_sha256": trajectory_hash(traj),
            }
            print(json.dumps({k: v for k, v in row.items() if not k.endswith("_all")}), flush=True)
            doc["rows"].append(row)
    doc["load_after"] = os.getloadavg()
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps(doc, indent=1))
    tmp.replace(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
