"""u(t) of Drake against the analytic model on one sample of a scenario file, row by row.

Prints, at every output row where either is in contact (or every row with --all): t, the
analytic u, s and contact label, Drake's u, s, contact label, normal force, and du (deg), then
max |du| and where it is reached. Settings as ``--set key=value`` (Drake backend settings).

Run: .venv/bin/python reports/engines/drake-heldout/trace_push.py SCENARIO.toml SAMPLE
       [--set key=value ...] [--every K] [--csv OUT.csv]
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pandas as pd

import pushpose
from pushpose.studies.compare import agreement


def _value(text: str):
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def sample_scenario(path: str, sample: int):
    """The scenario of ``path`` at sweep sample ``sample``."""
    sc = pushpose.load_scenario(path)
    if sc.sweep is not None:
        sc = sc.replace_value(sc.sweep.parameter, float(sc.sweep.values[sample]))
    return sc


def compare(sc, settings: dict) -> tuple[pd.DataFrame, dict, dict]:
    """Rows of analytic (``_a``) and Drake (``_e``) side by side, the agreement metrics and
    Drake's meta."""
    ref = pushpose.simulate(sc, "analytic").to_dataframe()
    traj = pushpose.make_backend("drake", **settings).run(sc)
    eng = traj.to_dataframe()
    m = ref.merge(eng, on="t", suffixes=("_a", "_e"))
    m["du"] = m["u_e"] - m["u_a"]
    return m, agreement(ref, eng), dict(traj.meta)


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario")
    ap.add_argument("sample", type=int)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--every", type=int, default=5)
    ap.add_argument("--csv", default=None)
    a = ap.parse_args(argv)
    settings = {k: _value(v) for k, v in (s.split("=", 1) for s in a.set)}
    sc = sample_scenario(a.scenario, a.sample)
    m, err, meta = compare(sc, settings)
    print(f"# {sc.name} sample {a.sample} settings {settings}")
    print("# " + ", ".join(f"{k} {v:.6g}" for k, v in err.items()))
    print(f"# penetration_max_m {meta['penetration_max_m']:.3g}  support_points {meta['support_points']}")
    names = ("t", "u_a", "u_e", "du", "s_a", "s_e", "contact_a", "contact_e")
    names += ("normal_force_a", "normal_force_e")
    cols = [c for c in names if c in m]
    both = (m["contact_a"] != "none") & (m["contact_e"] != "none")
    k = int(np.argmax(np.where(both, np.abs(m["du"]), -1)))
    print(f"# max |du| {abs(m['du'][k]):.4f} deg at t = {m['t'][k]:.3f} s")
    sel = m.iloc[:: a.every]
    fmt = "{:.5g}".format
    with pd.option_context("display.width", 200, "display.max_rows", 1000, "display.float_format", fmt):
        print(sel[cols].to_string(index=False))
    if a.csv:
        m[cols].to_csv(a.csv, index=False)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
