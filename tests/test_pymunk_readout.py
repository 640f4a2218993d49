"""The pymunk read-out's shortcuts give the numbers of the ways they replace.

Oracles: :meth:`EllipseShape.point` (the shape's own numpy Newton iteration) for
:class:`EllipsePoint`, bit for bit; and, on every step of a push, a second pass over the
finger body's arbiters after the solve (what the read-out did before it kept the arbiter the
velocity callback found) for the impulse the push reads, bit for bit. Each can fail: a stale
arbiter (one of another step) or a different Newton iteration changes the numbers.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pushpose.geometry import EllipseShape
from pushpose.registry import get_backend
from pushpose.scenario import load_scenario

pytest.importorskip("pymunk")

from pushpose.engines.pymunk.readout import EllipsePoint, arbiter_impulse
from pushpose.engines.pymunk.stepping import PushRun

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


@pytest.mark.parametrize("a, b", [(0.05, 0.03), (0.03, 0.05), (0.04, 0.04), (0.1, 0.01)])
def test_ellipse_point_is_the_shapes_point_bit_for_bit(a, b):
    shape = EllipseShape(a=a, b=b)
    look = EllipsePoint(shape)
    rng = np.random.default_rng(7)
    s_values = [0.0, 0.25 * shape.perimeter, 0.5 * shape.perimeter, *rng.uniform(0, shape.perimeter, 200)]
    for s in s_values:
        want = shape.point(float(s))
        assert look.point(float(s)) == (float(want[0]), float(want[1])), s


def _second_pass_impulse(run: PushRun) -> tuple[float, float] | None:
    out: list = []

    def collect(arbiter, finger_shape, found):
        a, b = arbiter.shapes
        if a is finger_shape or b is finger_shape:
            found.append(tuple(arbiter.total_impulse))

    run.fbody.each_arbiter(collect, run.circle, out)
    return out[0] if out else None


@pytest.mark.parametrize("name", ["figure5-triangle.toml", "disc-ellipse.toml"])
def test_kept_arbiter_gives_the_steps_impulse(name):
    """The arbiter the velocity callback keeps is the finger's, and after the step its total
    impulse is the one a fresh pass over the finger's arbiters reads, on every step."""
    sc = load_scenario(SCENARIOS / name)
    sample = [s for _, s in sc.samples()][len(sc.sweep.values) // 2]
    st = get_backend("pymunk")().settings_for(sample)
    run = PushRun(sample, st)
    path = run.P.tolist()
    compared = 0
    for k in range(1, min(run.n_steps, 400) + 1):
        run.k = k
        fx, fy = run.fbody.position
        run.fbody.velocity = ((path[k][0] - fx) / run.dt, (path[k][1] - fy) / run.dt)
        run.geometry = None
        run.step_space(run.dt)
        if run.geometry is None:
            continue
        assert arbiter_impulse(run.arbiter) == _second_pass_impulse(run), k
        compared += 1
    assert compared > 300  # the finger touches the object on (almost) every step
