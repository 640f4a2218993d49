"""``pushpose.engines.timing.overhead`` once on the scorecard's first probe, per backend.

The Figure 5 triangle at s0 = 0.05 m (``scorecard.overhead_probe``), each backend at its
defaults; prints the figure, its pair range and count, and the median pair's times.

Usage: python reports/review-cleanups/overhead_once.py mujoco,pymunk
"""

import json
import sys

from pushpose.engines.timing import overhead
from pushpose.studies.scorecard import overhead_probe


def main() -> None:
    sc = overhead_probe("figure5-triangle", 0.05)
    for backend in sys.argv[1].split(","):
        o = overhead(backend, sc)
        keep = ("overhead", "overhead_min", "overhead_max", "pairs", "steps", "cpu_time_s", "wall_time_s")
        keep += ("raw_step_s", "first_cpu_s")
        print(backend, json.dumps({k: o[k] for k in keep}), flush=True)


if __name__ == "__main__":
    main()
