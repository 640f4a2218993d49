"""Per-sides summary of measure_ellipse_sides.py CSVs: non-sensitive worst / median max |du|,
failures (sensitive or not), median CPU per push.

Run: .venv/bin/python reports/engines/pymunk-ellipse/summarize.py FILE.csv [FILE.csv ...]
"""

from __future__ import annotations

import sys

import pandas as pd


def main() -> None:
    for f in sys.argv[1:]:
        d = pd.read_csv(f)
        for (sides, scen), g in d.groupby(["sides", "scenario"]):
            ns = g[~g.sensitive]
            ok = ns[ns.status == "ok"]
            bad = g[g.status != "ok"]
            names = ", ".join(
                f"{s}{'s' if t else ''}" for s, t in zip(bad["sample"], bad.sensitive, strict=True)
            )
            print(
                f"{f}: {scen} sides {sides}: non-sensitive {len(ok)}/{len(ns)} ok, worst "
                f"{ok.u_max_deg.max():.4f} median {ok.u_max_deg.median():.4f} deg; failed "
                f"{len(bad)} ({names}); "
                f"CPU median {g.cpu_s.median():.3f} s"
            )


if __name__ == "__main__":
    main()
