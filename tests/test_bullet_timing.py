"""The Bullet raw step timer (``engines/bullet/timing.py``), the overhead's denominator.

Oracles: Bullet is deterministic and the push's read-out changes no state, so a replay of
the push's own steps with their drive ends on the push's state bit for bit (the same model
stepped through the same states) — after all the push's steps on its last row, after the
settling and the steps up to an output row on that row; a different model does not. The
push's ``meta["steps"]`` is the number of ``stepSimulation`` calls it makes, counted by
wrapping pybullet's. The overhead ratio, push CPU time over the replay's, is at least 1 up
to CPU timing noise (the push makes the replay's calls and more).
"""

from __future__ import annotations

import dataclasses
import math

import pytest

pb = pytest.importorskip("pybullet")

from conftest import SCENARIOS  # noqa: E402

from pushpose.engines.bullet import BulletSimulator  # noqa: E402
from pushpose.engines.bullet import stepping as stepping_mod  # noqa: E402
from pushpose.engines.bullet.timing import raw_step_seconds, replay  # noqa: E402
from pushpose.engines.timing import overhead  # noqa: E402
from pushpose.scenario import load_scenario  # noqa: E402

#: (recipe settings, scenario): the feet on two multibodies tied by gears (the default's 63
#: feet on the triangle), the feet on the ellipse, the box (the object a base, not joints)
CASES = [
    ({}, "figure5-triangle"),
    ({"support_points": 9, "support": "feet_z"}, "disc-ellipse"),
    ({"support": "box"}, "figure5-triangle"),
]


def _short(name: str, duration: float = 0.12, s0: float = 0.05):
    """The bundled ``name`` without its sweep, started at ``s0``, pushed ``duration`` s."""
    sc = load_scenario(SCENARIOS / f"{name}.toml")
    (seg,) = sc.motion
    sc = dataclasses.replace(sc, sweep=None, motion=(dataclasses.replace(seg, duration=duration),))
    return sc.replace_value("start.s0", s0)


def _pose(q):
    return (q[0], q[1], math.degrees(q[2]))  # as the push writes its rows


@pytest.mark.parametrize(("settings", "name"), CASES)
def test_replay_steps_the_push_model_through_the_push_states(settings, name, monkeypatch):
    sc = _short(name)
    sim = BulletSimulator(**settings)
    st = sim.settings_for(sc)
    bodies = []  # the push world's bodies, counted as its run starts
    run = stepping_mod.PushRun._run

    def counted(self, bm):
        bodies.append(pb.getNumBodies(physicsClientId=bm.cid))
        return run(self, bm)

    monkeypatch.setattr(stepping_mod.PushRun, "_run", counted)
    tr = sim._simulate(sc, st)
    r = replay(sc, st)
    assert (r.steps, r.settle_steps) == (tr.meta["steps"], tr.meta["settle_steps"])
    assert [r.bodies] == bodies
    assert _pose(r.pose) == tuple(tr.pose[-1])  # bit for bit
    # a shorter replay: the settling and the steps up to output row j end on row j
    j = 5
    per_row = (tr.meta["steps"] - tr.meta["settle_steps"]) // (len(tr.t) - 1)
    part = replay(sc, st, steps=tr.meta["settle_steps"] + j * per_row)
    assert _pose(part.pose) == tuple(tr.pose[j])
    assert part.bodies == r.bodies


def test_replay_of_another_model_does_not_end_on_the_push_state():
    # the check above can fail: the same push on other feet ends elsewhere
    sc = _short("figure5-triangle")
    sim = BulletSimulator(support_points=9)
    tr = sim._simulate(sc, sim.settings_for(sc))
    other = replay(sc, BulletSimulator(support_points=36).settings_for(sc))
    assert other.steps == tr.meta["steps"]
    assert _pose(other.pose) != tuple(tr.pose[-1])


def test_steps_count_every_step_simulation_the_push_makes(monkeypatch):
    sc = _short("figure5-triangle")
    sim = BulletSimulator(support_points=9)
    calls = []
    real = pb.stepSimulation

    def counted(*a, **k):
        calls.append(1)
        return real(*a, **k)

    monkeypatch.setattr(stepping_mod.pb, "stepSimulation", counted)
    tr = sim._simulate(sc, sim.settings_for(sc))
    settle = math.ceil(float(sim.settings_for(sc)["settle_time"]) / float(sim.settings_for(sc)["dt"]) - 1e-9)
    assert tr.meta["settle_steps"] == settle > 0
    assert tr.meta["steps"] == len(calls)


def test_short_replays_cover_the_settling_first():
    sc = _short("figure5-triangle")
    st = BulletSimulator(support="box").settings_for(sc)
    r = replay(sc, st, steps=20)  # fewer steps than the settling's
    assert (r.steps, r.settle_steps) == (20, 20)
    assert raw_step_seconds(sc, st, steps=20) > 0.0


def test_overhead_is_not_below_one_beyond_timing_noise():
    # oracle: the push makes every call the replay times (the same steps, with their drive)
    # plus the world's build, the read-out and the checks, so push CPU / (steps x raw step)
    # is at least 1 up to the noise of CPU timings on a shared machine (5-10 % a timing,
    # tests/test_scorecard.py); the old timer, which timed the first 300 steps only, gave
    # 0.83-0.97 on the scorecard's probes. The bound is the scorecard test's.
    sc = _short("disc-ellipse", duration=0.3)
    o = overhead("bullet", sc, settings={"support": "feet_z", "support_points": 9})
    assert o["overhead"] == pytest.approx(o["cpu_time_s"] / (o["steps"] * o["raw_step_s"]))
    assert o["overhead"] >= 0.75, o
