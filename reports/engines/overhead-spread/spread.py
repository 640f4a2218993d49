"""How much one scorecard overhead figure moves between repeats: the scorecard's own
``_overhead`` (push CPU, minimum of 2, over steps x raw step CPU, minimum of 2) run R times
in one process for the named ENGINE@RECIPE on both probes, each side printed.

    .venv/bin/python reports/engines/overhead-spread/spread.py R ENGINE@RECIPE...
"""

from __future__ import annotations

import json
import os
import sys

from pushpose.studies.scorecard import _overhead, overhead_probe, recipes_for


def main(argv: list[str]) -> int:
    reps = int(argv[0])
    for spec in argv[1:]:
        engine, name = spec.split("@")
        recipe = next(r for r in recipes_for(engine) if r.name == name)
        for probe in ("figure5-triangle", "disc-ellipse"):
            sc = overhead_probe(probe, 0.05)
            for i in range(reps):
                o = _overhead(recipe, sc)
                row = {"recipe": spec, "probe": probe, "rep": i, "load": os.getloadavg()[0]}
                row |= {k: o.get(k) for k in ("overhead", "cpu_s", "steps", "raw_step_s")}
                print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
