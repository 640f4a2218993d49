"""The scorecard's overhead figure (``pushpose.studies.scorecard._overhead``, the code the
scorecard runs: push CPU time / (steps x raw step CPU time), each the minimum of 2 runs) of
Bullet's scorecard recipes on both overhead probes, without the rest of the scorecard.

Run: nice -n 10 .venv/bin/python reports/engines/bullet-overhead/overhead.py OUT.json [RECIPE...]
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from pushpose.studies import scorecard as sc_mod


def main(argv: list[str]) -> int:
    out, names = Path(argv[0]), argv[1:]
    recipes = [r for r in sc_mod.recipes_for("bullet") if not names or r.name in names]
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    dirty = bool(
        subprocess.run(["git", "status", "--porcelain", "engines"], capture_output=True, text=True).stdout
    )
    doc = {"command": " ".join(["overhead.py", *argv]), "commit": commit, "engines_dirty": dirty, "rows": []}
    for r in recipes:
        for key, name, s0 in sc_mod.OVERHEAD_PROBES:
            o = sc_mod._overhead(r, sc_mod.overhead_probe(name, s0))
            doc["rows"].append({"recipe": r.name, "probe": key, **o})
            print(r.name, key, {k: o[k] for k in ("overhead", "cpu_s", "steps", "raw_step_s")}, flush=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1) + "\n")
    tmp.replace(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
