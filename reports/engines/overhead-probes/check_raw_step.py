"""Does Drake's raw step timer (the overhead's denominator) time the push's own steps?

``DrakeSimulator.raw_step_seconds`` times Drake's ``Simulator`` from the push's start (the
finger at a constant speed, the tangent frames placed once for the start). This runs the push
once, recording what each step's evaluation was given (the state, with the finger's velocity
for the step, and the tangent frames' poses), then times Drake's discrete update on exactly
those steps: the state and the frame poses set as the push set them, then
``EvalUniquePeriodicDiscreteUpdate``, nothing of the backend's per-step Python. If the two
per-step times agree, the denominator is the push's own stepping. Also the timer as it was
before (the frames not placed for the start: no finger contact in the timed steps). Minimum
of REPEATS each.

Run: .venv/bin/python reports/engines/overhead-probes/check_raw_step.py OUT.json REPEATS SCENARIO...
(each scenario at the probes' s0)
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path

from pushpose.engines.drake import backend as drake_backend
from pushpose.registry import get_backend
from pushpose.studies import scorecard as sc_mod


def recorded_steps(sc) -> list:
    """(state, wall frame pose, sphere frame pose) given to each step of one push."""
    sim = get_backend("drake")()
    settings = sim.settings_for(sc)
    pm, obj = drake_backend.model_for(sc, settings)
    run = drake_backend._PushRun(pm, sc, obj, settings)
    steps, evaluate = [], run.st.evaluate

    def recording(x=None):
        values = evaluate(x)  # places the frames, then evaluates
        tw = pm.tangent
        wall = sphere = None
        if tw is not None:
            wall = tw.wall_frame.GetPoseInParentFrame(run.st.pctx)
            if tw.finger_frame is not None:
                sphere = tw.finger_frame.GetPoseInParentFrame(run.st.pctx)
        steps.append((run.st.qv(), wall, sphere))
        return values

    run.st.evaluate = recording
    run.run()
    return pm, steps


def replay_seconds(pm, steps) -> float:
    st = drake_backend._Stepper(pm)
    tw = pm.tangent
    start = time.process_time()
    for x, wall, sphere in steps:
        st.set_qv(x)
        if wall is not None:
            tw.wall_frame.SetPoseInParentFrame(st.pctx, wall)
        if sphere is not None:
            tw.finger_frame.SetPoseInParentFrame(st.pctx, sphere)
        pm.plant.EvalUniquePeriodicDiscreteUpdate(st.pctx)
    return (time.process_time() - start) / len(steps)


def main(argv: list[str]) -> int:
    out, repeats, names = Path(argv[0]), int(argv[1]), argv[2:]
    cls = get_backend("drake")
    doc = {
        "command": " ".join([".venv/bin/python reports/engines/overhead-probes/check_raw_step.py", *argv]),
        "load_before": os.getloadavg(),
        "rows": [],
    }
    for name in names:
        sc = sc_mod.overhead_probe(name, sc_mod.OVERHEAD_PROBES[0][2])
        pm, steps = recorded_steps(sc)
        replay = min(replay_seconds(pm, steps) for _ in range(repeats))
        simulator = min(cls.raw_step_seconds(sc) for _ in range(repeats))
        # the timer as it was before this branch: the tangent frames left where the model
        # puts them (the +x vertex), so the finger does not touch the wall and the object rests
        placed = drake_backend._Stepper.place_tangent
        drake_backend._Stepper.place_tangent = lambda self, x=None: None
        try:
            unplaced = min(cls.raw_step_seconds(sc) for _ in range(repeats))
        finally:
            drake_backend._Stepper.place_tangent = placed
        row = {
            "scenario": name,
            "s0_m": float(sc.start.s0),
            "steps": len(steps),
            "replay_step_s": replay,
            "simulator_step_s": simulator,
            "simulator_over_replay": simulator / replay if replay > 0 else math.nan,
            "simulator_unplaced_step_s": unplaced,
            "simulator_unplaced_over_replay": unplaced / replay if replay > 0 else math.nan,
        }
        print(json.dumps(row), flush=True)
        doc["rows"].append(row)
    doc["load_after"] = os.getloadavg()
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps(doc, indent=1))
    tmp.replace(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
