"""Overhead per backend on the Figure 5 triangle, s0 = 0.05 m: push CPU time / (steps x raw step CPU time).

Run: .venv/bin/python reports/engines/measure_overhead.py mujoco,pymunk,bullet reports/engines/overhead.json
"""

import dataclasses
import json
import sys
from pathlib import Path

from pushpose.engines.timing import overhead
from pushpose.scenario import load_scenario

sc = load_scenario("scenarios/figure5-triangle.toml")
sc = dataclasses.replace(sc, start=dataclasses.replace(sc.start, s0=0.05), sweep=None)
out = {}
for b in sys.argv[1].split(","):
    overhead(b, sc)  # warm (numba, caches)
    rows = [overhead(b, sc) for _ in range(2)]
    out[b] = min(rows, key=lambda r: r["overhead"])
    print(b, json.dumps(out[b]), flush=True)
if len(sys.argv) > 2:
    Path(sys.argv[2]).write_text(json.dumps(out, indent=1))
