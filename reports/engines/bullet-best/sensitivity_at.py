"""The analytic outcome's sensitivity to s0 (:func:`pushpose.studies.compare.sensitivity`, the
scorecard's flag: central difference of +-step, threshold in deg per mm) at chosen samples.

Prints per sample d u_end / d s0 and d theta_end / d s0 (deg per mm), whether the contact-event
sequence changes within +-step, and the flag. No Bullet; seconds.

Run: .venv/bin/python reports/engines/bullet-best/sensitivity_at.py SWEEP:IDX[,IDX...] ...
     (SWEEP a bundled sweep's file stem, IDX 0-based sample indices)
"""

from __future__ import annotations

import sys

from pushpose.scenario import load_scenario
from pushpose.studies.compare import SENSITIVITY_THRESHOLD_DEG_PER_MM, sensitivity
from pushpose.studies.scorecard import bundled_sweeps


def main(argv: list[str]) -> None:
    paths = {p.stem: p for p in bundled_sweeps()}
    print(f"threshold {SENSITIVITY_THRESHOLD_DEG_PER_MM} deg/mm")
    for arg in argv:
        name, _, idx = arg.partition(":")
        if name not in paths or not idx:
            raise SystemExit(f"{arg}: want SWEEP:IDX[,IDX...] with SWEEP one of {sorted(paths)}")
        samples = list(load_scenario(paths[name]).samples())
        for i in map(int, idx.split(",")):
            sc = samples[i][1]
            r = sensitivity(sc)
            print(
                f"{name}[{i}] s0={sc.start.s0:.5f} du/ds0 {r.du_ds0_deg_per_mm:.3f} dtheta/ds0 "
                f"{r.dtheta_ds0_deg_per_mm:.3f} deg/mm events_change {r.events_change} "
                f"sensitive {r.sensitive}",
                flush=True,
            )


if __name__ == "__main__":
    main(sys.argv[1:])
