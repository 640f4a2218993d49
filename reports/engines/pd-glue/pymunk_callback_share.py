"""How much of pymunk's raw step is the velocity callback (Python + the friction kernel)."""

import time

from pushpose.engines.pymunk import timing
from pushpose.engines.pymunk.friction import ImplicitSupportFriction
from pushpose.engines.pymunk.stepping import PushRun
from pushpose.registry import get_backend
from pushpose.studies.scorecard import overhead_probe

CALLBACK, SOLVE = PushRun._velocity_callback, ImplicitSupportFriction.step
ACC = [0.0, 0.0]


def timed_callback(self, *args):
    t0 = time.process_time()
    CALLBACK(self, *args)
    ACC[0] += time.process_time() - t0


def timed_solve(self, *args):
    t0 = time.process_time()
    out = SOLVE(self, *args)
    ACC[1] += time.process_time() - t0
    return out


for probe in ("figure5-triangle", "disc-ellipse"):
    sc = overhead_probe(probe, 0.05)
    st = get_backend("pymunk")().settings_for(sc)
    timing.raw_step_seconds(sc, st)
    raw = min(timing.raw_step_seconds(sc, st) for _ in range(3))
    ACC[:] = [0.0, 0.0]
    PushRun._velocity_callback, ImplicitSupportFriction.step = timed_callback, timed_solve
    instrumented = timing.raw_step_seconds(sc, st)
    PushRun._velocity_callback, ImplicitSupportFriction.step = CALLBACK, SOLVE
    n = PushRun(sc, st).n_steps
    print(
        f"{probe}: raw step {raw * 1e6:.1f} us; instrumented {instrumented * 1e6:.1f} us: "
        f"callback {ACC[0] / n * 1e6:.1f} us of which friction.step {ACC[1] / n * 1e6:.1f} us"
    )
