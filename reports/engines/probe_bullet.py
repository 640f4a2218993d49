"""Bullet against the analytic model on chosen samples of a bundled sweep, at chosen settings.

Run: .venv/bin/python reports/engines/probe_bullet.py SCENARIO.toml SAMPLES [key=value ...]
(SAMPLES: comma-separated sweep indices). Prints one line per sample: max |du| (deg), the
row where it occurs, |dtheta_end| (deg), the process CPU time of the push (s), the steps.
The comparison is :func:`pushpose.studies.compare.agreement` (the one ``pushpose run`` uses).
"""

from __future__ import annotations

import ast
import sys
import time

import numpy as np

from pushpose.registry import make_backend
from pushpose.scenario import load_scenario
from pushpose.studies.compare import _aligned, agreement


def _value(text: str):
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def main(argv: list[str]) -> None:
    path, picks, *kv = argv
    settings = {k: _value(v) for k, v in (a.split("=", 1) for a in kv)}
    samples = list(load_scenario(path).samples())
    bullet = make_backend("bullet", **settings)
    analytic = make_backend("analytic")
    for idx in (int(i) for i in picks.split(",")):
        value, sc = samples[idx]
        ref = analytic.run(sc).to_dataframe()
        t0 = time.process_time()
        tr = bullet.run(sc)
        cpu = time.process_time() - t0
        eng = tr.to_dataframe()
        a = agreement(ref, eng)
        m = _aligned(ref, eng)
        both = ((m["contact_a"] != "none") & (m["contact_e"] != "none")).to_numpy()
        du = np.where(both, np.abs(m["u_e"].to_numpy() - m["u_a"].to_numpy()), 0.0)
        k = int(np.argmax(du))
        print(
            f"{path.split('/')[-1]}[{idx}] s0={value:.5f} {settings}: u_max {a['u_max_deg']:.3f} deg "
            f"at t={m['t_a'].iloc[k]:.2f} (second {np.sort(du)[-2]:.3f}), "
            f"theta_end {a['theta_end_deg']:.3f} deg, "
            f"mismatch {a['contact_mismatch_fraction']:.3f}, cpu {cpu:.2f} s, steps {tr.meta['steps']}, "
            f"N {tr.meta['support_points']}",
            flush=True,
        )


if __name__ == "__main__":
    main(sys.argv[1:])
