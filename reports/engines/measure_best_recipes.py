"""Worst max |du| of an engine recipe on every non-sensitive sample of the bundled sweeps.

For each bundled sweep (``scenarios/*.toml`` with a ``[sweep]``) the engine models, every
sample the analytic model does not flag as sensitive (``pushpose.studies.compare.
sensitivity``, as ``pushpose run`` does) is pushed with the engine at the given settings and
compared with the analytic push (``agreement``: max |du| over the rows both are in contact).
Writes one CSV row per sample (u_max_deg, theta_end_deg, CPU seconds of the engine push,
status) and prints the per-sweep worst.

Run (one engine and recipe per call; SETTINGS is JSON):
  .venv/bin/python reports/engines/measure_best_recipes.py ENGINE SETTINGS OUT.csv [SWEEP,...]
"""

from __future__ import annotations

import csv
import json
import sys
import time
from pathlib import Path

from pushpose.errors import BackendError
from pushpose.registry import get_backend, make_backend
from pushpose.scenario import load_scenario
from pushpose.studies.compare import agreement, sensitivity


def main() -> None:
    engine, settings, out = sys.argv[1], json.loads(sys.argv[2]), Path(sys.argv[3])
    names = sys.argv[4].split(",") if len(sys.argv) > 4 else None
    files = sorted(Path("scenarios").glob("*.toml"))
    rows = []
    for f in files:
        sc = load_scenario(f)
        if sc.sweep is None or (names and sc.name not in names):
            continue
        if get_backend(engine)().unsupported(sc):
            continue
        worst = (0.0, -1)
        for i, (value, sample) in enumerate(sc.samples()):
            if sensitivity(sample).sensitive:
                continue
            ref = make_backend("analytic").run(sample).to_dataframe()
            row = {"engine": engine, "settings": json.dumps(settings, sort_keys=True), "scenario": sc.name}
            row.update(sample=i, s0=value, status="ok", u_max_deg="", theta_end_deg="")
            cpu0 = time.process_time()
            try:
                tr = make_backend(engine, **settings).run(sample)
                a = agreement(ref, tr.to_dataframe())
                row.update(u_max_deg=f"{a['u_max_deg']:.5f}", theta_end_deg=f"{a['theta_end_deg']:.5f}")
                worst = max(worst, (a["u_max_deg"], i))
            except BackendError as exc:
                row["status"] = f"{exc.kind}: {exc}"
            row["cpu_s"] = f"{time.process_time() - cpu0:.3f}"
            rows.append(row)
        print(f"{sc.name}: worst max|du| {worst[0]:.4f} deg at sample {worst[1]}", flush=True)
    tmp = out.with_suffix(".tmp")
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    tmp.replace(out)


if __name__ == "__main__":
    main()
