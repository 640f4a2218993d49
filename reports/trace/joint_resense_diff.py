"""The friction studies' trace columns before and after a re-run of the joint trace sensing
with ``--reuse-ideal``: rows whose outcome changed, and the largest change of the answer
where it did not.

Run: .venv/bin/python reports/trace/joint_resense_diff.py REV STEM [STEM ...]
(REV: the commit of the earlier CSVs; STEM: mu, mu_pymunk_mujoco, ...)
"""

import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

HERE = Path(__file__).parent
KEY = ["backend", "s0", "mu", "sigma_deg", "rep"]
ANSWER = ["trace_s0", "trace_mu", "trace_ll", "trace_s0_std", "trace_mu_std"]


def old_csv(rev: str, stem: str) -> pd.DataFrame:
    text = subprocess.run(
        ["git", "show", f"{rev}:reports/trace/{stem}.csv"], capture_output=True, text=True, check=True
    ).stdout
    return pd.read_csv(io.StringIO(text))


def main(rev: str, stems: list[str]) -> None:
    pd.set_option("display.width", 220)
    for stem in stems:
        a, b = old_csv(rev, stem), pd.read_csv(HERE / f"{stem}.csv")
        assert len(a) == len(b) and np.allclose(a["s0"], b["s0"]) and np.allclose(a["mu"], b["mu"])
        ideal = [c for c in a.columns if c.startswith("ideal_")]
        same_ideal = all(a[c].equals(b[c]) for c in ideal)
        changed = a["trace_outcome"] != b["trace_outcome"]
        print(
            f"{stem}.csv: {len(a)} traces; ideal columns {'identical' if same_ideal else 'DIFFER'}; "
            f"trace outcome changed on {int(changed.sum())}"
        )
        if changed.any():
            cols = ["backend", "s0", "mu", "sigma_deg", "rep", "ideal_outcome"]
            t = a.loc[changed, cols].copy()
            t["before"] = a.loc[changed, "trace_outcome"]
            t["after"] = b.loc[changed, "trace_outcome"]
            t["s0_after"] = b.loc[changed, "trace_s0"]
            t["mu_after"] = b.loc[changed, "trace_mu"]
            print(t.to_string(index=False))
        keep = ~changed
        for c in ANSWER:
            x, y = a.loc[keep, c].to_numpy(float), b.loc[keep, c].to_numpy(float)
            both = np.isfinite(x) & np.isfinite(y)
            moved = int((np.isfinite(x) != np.isfinite(y)).sum())
            d = float(np.max(np.abs(x[both] - y[both]))) if both.any() else 0.0
            print(
                f"  {c}: largest change {d:.3g} where the outcome is the same;",
                f"finite on one side only: {moved}",
            )
        print()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
