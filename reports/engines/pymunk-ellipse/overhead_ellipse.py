"""pymunk's overhead on an ellipse push: push CPU / (steps x raw step CPU), 128 and 1024 sides.

disc-ellipse sample 18, default dt and N; the push is the backend's ``_simulate``, the raw
step ``PymunkSimulator.raw_step_seconds`` over the push's own steps (with the cold-start
re-add where the push does it); minimum of REPEATS each, alternated in one process.
Run: .venv/bin/python reports/engines/pymunk-ellipse/overhead_ellipse.py 3
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from pushpose.registry import get_backend
from pushpose.scenario import load_scenario


def main() -> None:
    repeats = int(sys.argv[1])
    sample = [s for _, s in load_scenario(Path("scenarios/disc-ellipse.toml")).samples()][18]
    cls = get_backend("pymunk")
    print(f"load average {os.getloadavg()}")
    res: dict[int, list[float]] = {128: [], 1024: []}
    raw: dict[int, list[float]] = {128: [], 1024: []}
    steps = 0
    for _ in range(repeats):
        for sides in res:
            sim = cls(ellipse_sides=sides)
            c0 = time.process_time()
            tr = sim._simulate(sample, sim.settings_for(sample))
            res[sides].append(time.process_time() - c0)
            steps = int(tr.meta["steps"])
            raw[sides].append(cls.raw_step_seconds(sample, ellipse_sides=sides))
    for sides in res:
        push, r = min(res[sides]), min(raw[sides])
        print(
            f"{sides} sides: push {push:.3f} s, raw step {r * 1e6:.1f} us x {steps}, "
            f"overhead {push / (steps * r):.2f}"
        )


if __name__ == "__main__":
    main()
