"""pymunk on ellipse scenarios at several ``ellipse_sides``: the gate's four metrics per sample.

For each scenario file and each sample of its sweep (all samples, sensitive ones flagged),
the analytic push and the pymunk push at ``dt`` = the backend default and the given
``ellipse_sides`` are compared with ``pushpose.studies.compare.agreement``. With
``--allow-finger-friction`` the backend's refusal of ellipse + ``contact.mu > 0`` is
bypassed (its ``unsupported`` is called with ``contact.mu`` read as 0 for that check only),
which is how the refusal itself is measured. One CSV row per (sides, scenario, sample):
u_max_deg, theta_end_deg, position_end_m, contact_mismatch_fraction, CPU s, status,
the first contact_lost event time of engine and model.

Run:
  .venv/bin/python reports/engines/pymunk-ellipse/measure_ellipse_sides.py OUT.csv SIDES[,SIDES..] \
      [--allow-finger-friction] [--settings JSON] SCENARIO.toml [SCENARIO.toml ...]
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import time
from pathlib import Path

from pushpose.errors import BackendError
from pushpose.registry import get_backend, make_backend
from pushpose.scenario import load_scenario
from pushpose.studies.compare import agreement, sensitivity


def _lost(tr) -> str:
    ts = [e.t for e in tr.events if e.kind == "contact_lost"]
    return f"{ts[0]:.3f}" if ts else ""


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("sides")
    ap.add_argument("files", nargs="+")
    ap.add_argument("--allow-finger-friction", action="store_true")
    ap.add_argument("--settings", default="{}")
    a = ap.parse_args()
    extra = json.loads(a.settings)
    cls = get_backend("pymunk")
    if a.allow_finger_friction:
        orig = cls.unsupported

        def unsupported(self, scenario):  # the refusal under measurement, bypassed
            sc = dataclasses.replace(scenario, contact=dataclasses.replace(scenario.contact, mu=0.0))
            return orig(self, sc)

        cls.unsupported = unsupported
    rows = []
    for sides in [int(x) for x in a.sides.split(",")]:
        for f in a.files:
            sc = load_scenario(Path(f))
            for i, (value, sample) in enumerate(sc.samples()):
                ref_tr = make_backend("analytic").run(sample)
                ref = ref_tr.to_dataframe()
                row = dict(
                    sides=sides,
                    settings=json.dumps(extra, sort_keys=True),
                    scenario=sc.name,
                    sample=i,
                    s0=value,
                    sensitive=sensitivity(sample).sensitive,
                    status="ok",
                    lost_model=_lost(ref_tr),
                    lost_engine="",
                )
                cpu0 = time.process_time()
                try:
                    tr = make_backend("pymunk", ellipse_sides=sides, **extra).run(sample)
                    m = agreement(ref, tr.to_dataframe())
                    row.update(
                        {
                            k: f"{m[k]:.5g}"
                            for k in (
                                "u_max_deg",
                                "theta_end_deg",
                                "position_end_m",
                                "contact_mismatch_fraction",
                            )
                        }
                    )
                    row["lost_engine"] = _lost(tr)
                except BackendError as exc:
                    row["status"] = f"{exc.kind}: {exc}".replace("\n", " ")
                row["cpu_s"] = f"{time.process_time() - cpu0:.3f}"
                rows.append(row)
                print(" ".join(f"{k}={v}" for k, v in row.items() if k != "settings"), flush=True)
    out = Path(a.out)
    fields = list(dict.fromkeys(k for r in rows for k in r))
    tmp = out.with_suffix(".tmp")
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    tmp.replace(out)


if __name__ == "__main__":
    main()
