"""``pushpose.engines.timing.overhead``: the scorecard's paired method, on timings given by hand.

Oracle: the backend, the clock and the raw step timer are replaced by fakes whose times are
chosen here, so the pairs, their order and the median pair are known in advance; the
figures must be those of :func:`pair_overhead` on the pairs worked out by hand, and the
wall time that of the median pair's own push.
"""

from __future__ import annotations

import itertools
import types

import pytest

import pushpose.registry
from pushpose.engines import timing


def test_overhead_is_the_median_pair_of_interleaved_timings(monkeypatch):
    made = {}

    class FakeSim:
        pushes = 0

        def run(self, scenario):
            FakeSim.pushes += 1  # wall times 11, 12, ... s: which push a figure is from
            return types.SimpleNamespace(meta={"wall_time_s": 10.0 + FakeSim.pushes, "steps": 100})

    def make_backend(name, **settings):
        made.update(name=name, settings=settings)
        return FakeSim()

    # push CPU times in call order: the first push 5 s, then the pairs' pushes 1.5, 0.5, 3.6 s
    ticks = itertools.chain.from_iterable((0.0, t) for t in (5.0, 1.5, 0.5, 3.6))
    # raw step times in call order (s per step, x 100 steps): 1.0, 0.5, 3.0 s
    raw = iter([0.01, 0.005, 0.03])
    calls = []

    def raw_step_seconds(backend, scenario, *, steps, settings):
        calls.append(("raw", steps))
        return next(raw)

    monkeypatch.setattr(pushpose.registry, "make_backend", make_backend)
    monkeypatch.setattr(timing, "CLOCK", lambda: next(ticks))
    monkeypatch.setattr(timing, "raw_step_seconds", raw_step_seconds)

    o = timing.overhead("fake", "a scenario", settings={"dt": 1e-3})
    assert made == {"name": "fake", "settings": {"dt": 1e-3, "reference_check": False}}
    # pairs (push first, raw first, push first): (1.5, 1.0), (0.5, 0.5), (3.6, 3.0); 8.1 s
    # of CPU after three, over the 6 s budget, and odd: ratios 1.5, 1.0, 1.2, the median the third
    assert o["pairs"] == 3 and FakeSim.pushes == 4 and calls == [("raw", 100)] * 3
    assert o["pair_ratios"] == pytest.approx([1.5, 1.0, 1.2])
    assert o["overhead"] == pytest.approx(1.2)
    assert (o["overhead_min"], o["overhead_max"]) == pytest.approx((1.0, 1.5))
    assert o["cpu_time_s"] == pytest.approx(3.6) and o["raw_step_s"] == pytest.approx(0.03)
    assert o["overhead"] == pytest.approx(o["cpu_time_s"] / (o["steps"] * o["raw_step_s"]))
    assert o["wall_time_s"] == 14.0  # the fourth push's: the third pair's
    assert o["steps"] == 100 and o["first_cpu_s"] == 5.0
