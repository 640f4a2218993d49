"""Agreement table of ``pushpose run`` output folders: per scenario and backend, over the
non-sensitive samples, the worst and median max |du|, the worst |dtheta_end| and the worst
end-position distance, with the failed samples counted.

Run: .venv/bin/python reports/engines/summarize_agreement.py RUN_DIR_OR_METRICS_CSV [...] > OUT.md
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd


def table(dirs: list[str]) -> str:
    frames = [pd.read_csv(Path(d) / "metrics.csv" if Path(d).is_dir() else Path(d)) for d in dirs]
    df = pd.concat(frames, ignore_index=True)
    lines = [
        "| scenario | backend | samples (non-sensitive) | failed | worst max abs du (deg) "
        "| median max abs du (deg) | worst abs dtheta_end (deg) | worst centroid distance (mm) "
        "| non-sensitive above 0.5 deg |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for (sc, be), g in df.groupby(["scenario", "backend"], sort=True):
        ok = g[g["status"] == "ok"]
        ns = ok[~ok["sensitive"].astype(bool)]
        lines.append(
            f"| {sc} | {be} | {len(g)} ({len(ns)}) | {int((g['status'] != 'ok').sum())} "
            f"| {ns['u_max_deg'].max():.3g} | {ns['u_max_deg'].median():.3g} "
            f"| {ns['theta_end_deg'].abs().max():.3g} | {1e3 * ns['position_end_m'].max():.3g} "
            f"| {int((ns['u_max_deg'] > 0.5).sum())} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.stdout.write(table(sys.argv[1:]))
