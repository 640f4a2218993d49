"""The earlier defaults' agreement (agreement-bullet-radon metrics) on the even samples of a sweep,
for comparison with a run of the derived half sweep (sample k there is bundled sample 2 k).

Run: .venv/bin/python reports/engines/agreement-bullet-63/old_on_even.py SCENARIO_NAME
"""

import sys

import pandas as pd

old = pd.read_csv("reports/engines/agreement-bullet-radon/three-sweeps-metrics.csv")
g = old[(old.scenario == sys.argv[1]) & (old.status == "ok")]
for label, part in (("all samples", g), ("even samples", g[g["sample"] % 2 == 0])):
    ns = part[~part.sensitive.astype(bool)]
    print(
        f"{sys.argv[1]} earlier defaults, {label}: {len(part)} ({len(ns)} non-sensitive), worst "
        f"{ns.u_max_deg.max():.3f}, median {ns.u_max_deg.median():.3f} deg, "
        f"{(ns.u_max_deg > 0.5).sum()} above 0.5"
    )
