"""The MuJoCo backend's per-step glue changes nothing a push computes.

Oracles: the plain formulation each shortcut replaces (a full ``mj_step`` after the row's
``mj_forward``; a scan of the whole contact list; a freshly compiled model; the polygon's
numpy methods), against which the fast path must give the same numbers bit for bit.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

import pushpose
from pushpose.engines import mujoco as mb
from pushpose.engines.contact_rows import PolygonLookup
from pushpose.engines.mujoco import model as mm
from pushpose.engines.mujoco import stepping
from pushpose.engines.mujoco.timing import push_step_sizes
from pushpose.geometry import PolygonShape, make_finger, make_object
from pushpose.scenario import load_scenario
from pushpose.trajectory import output_grid

ROOT = Path(__file__).resolve().parents[1]


def triangle(s0: float) -> pushpose.Scenario:
    return load_scenario(ROOT / "scenarios" / "figure5-triangle.toml").replace_value("start.s0", s0)


def _same(a: pushpose.Trajectory, b: pushpose.Trajectory) -> None:
    for f in ("pose", "u", "s", "finger", "normal_force"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    assert list(a.contact) == list(b.contact)
    assert [(e.t, e.kind) for e in a.events] == [(e.t, e.kind) for e in b.events]


def _friction_push(s0: float = 0.12) -> pushpose.Scenario:
    return load_scenario(ROOT / "scenarios" / "figure5-triangle-finger-friction.toml").replace_value(
        "start.s0", s0
    )


def test_the_rows_forward_pass_serves_its_step_bit_for_bit(monkeypatch):
    # oracle: mj_step after the row's mj_forward (a second forward pass, then Euler)
    sc = _friction_push()
    sim = mb.MujocoSimulator(reference_check=False)
    fast = sim.run(sc)
    monkeypatch.setattr(mujoco, "mj_Euler", mujoco.mj_step)
    _same(fast, sim.run(sc))


@pytest.mark.parametrize("name", ["figure5-triangle-finger-friction", "ellipse-ellipse", "disc-ellipse"])
def test_finger_contacts_are_the_tail_of_the_contact_list(monkeypatch, name):
    # oracle: the finger-wall contacts found by a scan of the whole list, at every step
    sc = load_scenario(ROOT / "scenarios" / f"{name}.toml").replace_value("start.s0", 0.07)
    seen = []
    original = stepping.PushRun.step_contacts

    def checked(self, forces):
        out = original(self, forces)
        geoms = self.d.contact.geom[: self.d.ncon]
        full = int(((geoms == self.pm.finger_geom).any(axis=1)).sum())
        seen.append((out[0], full))
        return out

    monkeypatch.setattr(stepping.PushRun, "step_contacts", checked)
    mb.MujocoSimulator(reference_check=False).run(sc)
    counts = np.array(seen)
    np.testing.assert_array_equal(counts[:, 0], counts[:, 1])
    assert counts[:, 1].max() >= 1  # the push had finger contacts to find


def test_a_cached_model_pushes_as_a_freshly_compiled_one():
    # an output interval that is no whole number of dt (the push sets a shorter step on its
    # model) and finger friction (the push switches its friction time constant)
    sc = _friction_push(0.2)
    sim = mb.MujocoSimulator(reference_check=False, dt=0.0015)
    mm._MODELS.clear()
    fresh = sim.run(sc)
    assert len(mm._MODELS) == 1
    cached = next(iter(mm._MODELS.values())).model
    again = sim.run(sc)
    _same(fresh, again)
    assert cached.opt.timestep == 0.0015  # the pushes changed their copies only
    assert fresh.meta["dt_min_s"] == pytest.approx(0.01 / 7)


def test_the_model_cache_is_keyed_by_the_settings_and_bounded():
    mm._MODELS.clear()
    sc = triangle(0.05)

    def push(n: int) -> None:
        mb.MujocoSimulator(reference_check=False, support_points=n).run(sc)

    for n in (4, 9, 16, 25, 36):
        push(n)
    assert len(mm._MODELS) == mm.MODEL_CACHE_SIZE  # the first (N = 4) was dropped
    kept = dict(mm._MODELS)
    push(36)  # cached: no new model
    assert {k: id(v) for k, v in mm._MODELS.items()} == {k: id(v) for k, v in kept.items()}
    push(4)  # compiled again, the least recently used (N = 9) dropped
    assert len(mm._MODELS) == mm.MODEL_CACHE_SIZE
    assert len(set(mm._MODELS) - set(kept)) == 1


def test_the_raw_step_timer_steps_as_the_push_does():
    sc = triangle(0.05)
    traj = mb.MujocoSimulator(reference_check=False, dt=0.0015).run(sc)
    sizes = push_step_sizes(sc, 0.0015)
    assert sum(n for _, n in sizes) == traj.meta["steps"] - traj.meta["settle_steps"]
    assert min(h for h, _ in sizes) == traj.meta["dt_min_s"]


@pytest.mark.parametrize("seed", range(4))
def test_the_float_polygon_lookup_is_the_numpy_one(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 12))
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    shape = PolygonShape.from_listed(np.column_stack([np.cos(ang), np.sin(ang)]) * rng.uniform(0.02, 0.2))
    look = PolygonLookup(shape)
    pts = rng.normal(scale=0.1, size=(200, 2))
    pts[:20] = shape.vertices[rng.integers(0, n, 20)]  # on vertices, where edges tie
    for p in pts:
        s = float(shape.s_of_point(p))
        assert look.s_of_point(float(p[0]), float(p[1])) == s
        assert look.edge_of(s) == shape.edge_of(s)
        dist = np.linalg.norm(shape.vertices - p, axis=1)
        k, dk = look.nearest_vertex(float(p[0]), float(p[1]))
        assert (k, dk) == (int(np.argmin(dist)), float(dist.min()))


@pytest.mark.parametrize("dt", [1e-3, 0.0015, 0.004])
def test_the_batched_targets_are_the_row_by_row_ones_bit_for_bit(dt):
    # oracle: FingerMotion.position on each output interval's own step times, t_a + h k + h
    # (the last row: t_a + h of the interval before), as the loop computed them per row
    sc = _friction_push(0.2)
    obj, finger = make_object(sc.object, file=sc.source), make_finger(sc.finger)
    settings = mb.MujocoSimulator(reference_check=False, dt=dt).settings_for(sc)
    pm = mm.build_model(
        obj,
        settings,
        mass=sc.object.mass,
        plane_mu=sc.plane.mu,
        g=sc.plane.g,
        finger=finger,
        contact_mu=sc.contact.mu,
    )
    run = stepping.PushRun(pm, sc, obj, finger, settings)
    t_out = output_grid(sc.duration, sc.output_dt)
    plan, targets = run.plan_steps(t_out, dt)
    assert [(h, n) for h, n, _ in plan[:-1]] == push_step_sizes(sc, dt)  # as the raw timer steps
    h = dt
    for i, (h_i, n_sub, first) in enumerate(plan):
        t_a = float(t_out[i])
        if i == len(t_out) - 1:
            assert h_i == h and n_sub == 1
            expect = run.motion.position(t_a + h)[None, :]
        else:
            span = t_out[i + 1] - t_a
            n = max(1, int(np.ceil(span / dt - 1e-9)))
            h = span / n
            assert (h_i, n_sub) == (h, n)
            expect = run.motion.position(t_a + h * np.arange(n) + h)
        np.testing.assert_array_equal(np.array(targets[first : first + n_sub]), expect)
    assert len(targets) == plan[-1][2] + 1


def test_the_float_finger_velocity_is_numpys():
    # oracle: the loop's former numpy form, np.subtract(target, q, out=v); v /= h
    rng = np.random.default_rng(1)
    for _ in range(500):
        target, q = rng.normal(scale=0.1, size=2), rng.normal(scale=0.1, size=2)
        h = float(rng.uniform(1e-4, 2e-3))
        v = np.empty(2)
        np.subtract(target, q, out=v)
        v /= h
        (tx, ty), (qx, qy) = target.tolist(), q.tolist()
        assert [(tx - qx) / h, (ty - qy) / h] == v.tolist()


def test_the_raw_step_timer_times_every_step_the_push_counts(monkeypatch):
    # oracle: counted integrations. A MuJoCo step ends in one mj_Euler, inside mj_step or,
    # at an output row, after the row's own mj_forward (stepping.PushRun). The push's
    # meta["steps"] is every step it makes, the settling's included, and the raw timer makes
    # exactly as many (the overhead divides the push's CPU by steps x the raw step, so both
    # must count the same steps).
    sc = triangle(0.05)
    calls = {"n": 0}
    step, euler = mujoco.mj_step, mujoco.mj_Euler

    def counted_step(m, d):
        calls["n"] += 1
        step(m, d)

    def counted_euler(m, d):
        calls["n"] += 1
        euler(m, d)

    monkeypatch.setattr(mujoco, "mj_step", counted_step)
    monkeypatch.setattr(mujoco, "mj_Euler", counted_euler)
    traj = mb.MujocoSimulator(reference_check=False).run(sc)
    pushed, calls["n"] = calls["n"], 0
    assert traj.meta["steps"] == pushed
    assert traj.meta["settle_steps"] == 50  # settle_time 0.05 s at the default 1 ms
    mb.MujocoSimulator.raw_step_seconds(sc)
    assert calls["n"] == pushed
    calls["n"] = 0
    mb.MujocoSimulator.raw_step_seconds(sc, steps=80)
    assert calls["n"] == 80
