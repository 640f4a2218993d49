"""What the tangent walls cost: per step, and per push against the fixed wall boxes.

Per scenario (a bundled ellipse sweep at one sample):

* ``step_eval_s``: CPU time (s) of one Drake step evaluation (state written back, so the
  caches are invalidated as in a push; ``EvalUniquePeriodicDiscreteUpdate``) without
  re-posing; ``step_eval_tangent_s`` the same with ``place_tangent`` before it (the contact
  frame, one or two ``ChangeShape`` calls and what they invalidate); ``tangent_extra_s`` the
  difference. Means over ``STEPS`` steps of the model at the push's start, finger touching.
* ``overhead``: :func:`pushpose.engines.timing.overhead` for the default (``walls =
  "tangent"``) and for ``walls = "boxes"`` (push CPU time / (steps x raw step of Drake's own
  ``Simulator`` on the same model, which does not re-pose: the re-posing counts as
  overhead)).

CPU times by ``time.process_time``, the lower of two runs, on the shared 2-core machine.

Run: .venv/bin/python reports/engines/drake-tangent/measure_cost.py OUT.json
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import pushpose
from pushpose.engines.drake.backend import _Stepper, model_for, set_pose
from pushpose.engines.timing import overhead
from pushpose.geometry import initial_pose, make_finger

ROOT = Path(__file__).resolve().parents[3]
STEPS = 300
CASES = (("disc-ellipse", 4), ("ellipse-ellipse", 16))


def step_times(sc: pushpose.Scenario) -> tuple[float, float]:
    """(without, with re-posing) mean CPU s per step evaluation."""
    sim = pushpose.make_backend("drake")
    pm, obj = model_for(sc, sim.settings_for(sc))
    st = _Stepper(pm)
    finger = make_finger(sc.finger)
    x = st.qv()
    set_pose(pm, x, initial_pose(finger, obj, sc.start.s0, float(finger.u_internal(sc.start.u0))))
    st.set_qv(x)
    out = []
    for reposition in (False, True):
        best = float("inf")
        for _ in range(2):
            start = time.process_time()
            for _ in range(STEPS):
                st.set_qv(st.qv())
                if reposition:
                    st.place_tangent()
                pm.plant.EvalUniquePeriodicDiscreteUpdate(st.pctx)
            best = min(best, (time.process_time() - start) / STEPS)
        out.append(best)
    return out[0], out[1]


def main(argv: list[str]) -> int:
    result = {"command": " ".join(["measure_cost.py", *argv]), "cases": []}
    for name, i in CASES:
        sc = pushpose.load_scenario(ROOT / "scenarios" / f"{name}.toml")
        sc = sc.replace_value(sc.sweep.parameter, float(sc.sweep.values[i]))
        plain, tangent = step_times(sc)
        row = {
            "scenario": name,
            "sample": i,
            "step_eval_s": plain,
            "step_eval_tangent_s": tangent,
            "tangent_extra_s": tangent - plain,
        }
        for walls in ("tangent", "boxes"):
            runs = [overhead("drake", sc, settings={"walls": walls}) for _ in range(2)]
            row[f"overhead_{walls}"] = min(runs, key=lambda r: r["cpu_time_s"])
        print(json.dumps(row), flush=True)
        result["cases"].append(row)
    Path(argv[0]).write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
