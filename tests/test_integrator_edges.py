"""Edge cases of the analytic integrator and the sensing scan, each with the failure it
guards against: a mode entered with a constraint already violated, an event log longer
than a fixed buffer, an event function that dips below zero inside one step, a sensing
root between the last scan point and a vertex, and a seeding delay of 0."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import BASE_TOML as BASE
from conftest import SCENARIOS

import pushpose
from pushpose.analytic.integrator import (
    EV_CONTACT_LOST,
    EV_EDGE_TO_VERTEX,
    EV_OFF_END,
    EV_REST,
    EV_VERTEX_TO_EDGE,
    integrate,
)
from pushpose.analytic.integrator.events import REST_SPEED
from pushpose.analytic.kernels import FORM_PAPER, FREE, FS_NONE, VERTEX, contact_dynamics
from pushpose.analytic.model import build_model
from pushpose.analytic.solve import solve_push
from pushpose.cli import main
from pushpose.geometry import PolygonShape
from pushpose.scenario import MotionSegment, ObjectSpec, StartSpec


def _triangle():
    sc = pushpose.load_scenario(SCENARIOS / "figure5-triangle.toml")
    return dataclasses.replace(sc, sweep=None)


def test_a_vertex_mode_that_needs_a_pulling_force_loses_contact_on_entry():
    """The finger pulls away (accelerating along -y faster than the plane's friction mu g
    decelerates the object) from a triangle resting on its vertex
    and moving the other way: keeping the vertex on the finger would need lambda < 0, so
    contact is lost the moment the vertex mode is entered (the same check runs after every
    mode switch). Before, the event value lambda <= 0 was never seen as a crossing and the
    whole push ran in the vertex mode with a pulling force."""
    sc = _triangle()
    sc = dataclasses.replace(sc, motion=(MotionSegment(duration=0.5, acceleration=(0.0, -6.0)),))
    shape = pushpose.geometry.make_object(sc.object)
    k = 1
    model = build_model(sc, s0=float(shape.S[k]))
    y0 = model.y0.copy()
    y0[4] = 0.05  # the object moves on, +y, away from the finger (at rest after 17 ms)
    f = np.zeros(8)
    lam = contact_dynamics(0.0, y0, VERTEX, k, FS_NONE, model.arrays, FORM_PAPER, f)[0]
    assert lam < 0.0  # the case: a pulling force
    grid = np.linspace(0.0, 0.01, 11)
    res = integrate(
        model.arrays, FORM_PAPER, y0, VERTEX, k, FS_NONE, 0.0, grid, 1e-8, 1e-10, 0.05, math.inf, 10000
    )
    assert res.status == 0
    assert res.events.kind[0] == EV_CONTACT_LOST and res.events.t[0] == 0.0
    assert res.events.mode_from[0] == VERTEX and res.events.mode_to[0] == FREE
    assert np.all(res.modes[: res.n_filled] == FREE)


def test_free_sliding_in_pure_translation_comes_to_rest_at_the_closed_form_time():
    """Without rotation the friction force is -mu g v/|v|: the object stops at t = |v0| / (mu g).
    Its speed steps over the rest threshold from one step to the next (friction reverses the
    motion in between), so the rest event is also the velocity turning against its
    direction; before, the integration chattered about v = 0 until its step limit."""
    sc = _triangle()
    model = build_model(sc)
    y0 = model.y0.copy()
    y0[3:6] = (0.0, 1e-3, 0.0)
    grid = np.linspace(0.0, 0.5, 11)
    res = integrate(
        model.arrays, FORM_PAPER, y0, FREE, -1, FS_NONE, 0.0, grid, 1e-8, 1e-10, 0.05, math.inf, 10000
    )
    assert res.status == 0
    assert list(res.events.kind) == [EV_REST]
    mug = sc.plane.mu * sc.plane.g
    # the speed falls linearly to the rest threshold; the step that straddles the stop sees
    # friction reverse, so its dense output is good to the error control (atol = 1e-10 m/s
    # on the velocity): the time to atol / (mu g)
    atol = 1e-10
    assert res.events.t[0] == pytest.approx((1e-3 - REST_SPEED) / mug, abs=atol / mug)
    # and the pose is the closed-form stopping distance v0^2 / (2 mu g)
    np.testing.assert_allclose(res.Y[-1, 1] - y0[1], 1e-6 / (2 * mug), rtol=1e-6)


def _many_sided(n: int, a: float, b: float) -> ObjectSpec:
    phi = 2 * np.pi * np.arange(n) / n
    return ObjectSpec(
        "polygon", vertices=tuple((float(a * np.cos(p)), float(b * np.sin(p))) for p in phi), mass=0.1
    )


def test_the_event_log_keeps_every_event_beyond_512():
    """A 2400-gon close to an ellipse, pushed off its axis, turns while the contact rolls
    over hundreds of vertices: two events per vertex. The log (a fixed 512 entries before,
    silently dropping the rest) keeps them all: every change of contact feature between
    output rows is matched by logged events, in time order, alternating edge and vertex."""
    sc = _triangle()
    sc = dataclasses.replace(
        sc,
        object=_many_sided(2400, 0.06, 0.03),
        start=StartSpec(s0=0.02, u0=90.0),
        motion=(MotionSegment(duration=2.0, acceleration=(0.0, 0.2)),),
    )
    sol = solve_push(build_model(sc), t_grid=np.linspace(0, 2.0, 401))
    kinds = np.asarray(sol.ev_kind)
    assert len(kinds) > 512
    assert np.all(np.diff(sol.ev_t) >= 0.0)
    contact = kinds[np.isin(kinds, (EV_EDGE_TO_VERTEX, EV_VERTEX_TO_EDGE))]
    assert np.all(contact[1:] != contact[:-1])  # edge -> vertex -> edge ...
    ev = sol.events
    assert np.all(ev.mode_to[:-1] == ev.mode_from[1:]) and np.all(ev.k_to[:-1] == ev.k_from[1:])


def test_a_line_end_reached_and_left_inside_one_step_is_caught():
    """The line finger moves sideways out and back (+x, -x, +x accelerations) while it
    pushes, so the contact runs along the line to an extreme at t = 0.5 s and returns. With
    the line's end 1 um inside that extreme, the contact is past the end for ~4 ms only, well
    inside one step: the step's two ends are on the line and only its stage points see the
    crossing (this case, measured: the check at step ends alone ran the push to its end).
    The push must stop at the line's end, where the reference integration (small steps, no
    end) first passes it."""
    from pushpose.analytic.kernels import seeded_state, start_from_rest

    sc = pushpose.load_scenario(SCENARIOS / "line-ellipse.toml")
    side = 0.4  # m/s^2 sideways
    sc = dataclasses.replace(
        sc,
        sweep=None,
        motion=(
            MotionSegment(0.25, (side, 0.2)),
            MotionSegment(0.5, (-side, 0.2)),
            MotionSegment(0.25, (side, 0.2)),
        ),
    )
    model = build_model(sc)
    grid = np.linspace(0.0, 1.0, 4001)
    ax, ay, wdot, _lam, _phi, fs0, _ = start_from_rest(model.y0, model.mode0, model.k0, model.arrays)
    y = seeded_state(model.y0, ax, ay, wdot, 1e-9)
    args = (model.arrays, FORM_PAPER, y, model.mode0, model.k0, fs0, 1e-9, grid)
    ref = integrate(*args, 1e-10, 1e-12, 1e-3, math.inf, 200000)
    u = ref.Y[1 : ref.n_filled, 6]
    j = int(np.argmin(u))
    assert 0.45 < grid[1 + j] < 0.55  # the extreme, mid-push
    half = abs(u[j]) - 1e-6
    past = np.flatnonzero(np.abs(u) > half)
    assert len(past) and grid[1 + past[-1]] - grid[1 + past[0]] < 0.01  # a short excursion
    res = integrate(*args, 1e-6, 1e-8, 0.05, half, 200000)
    assert res.status == 0 and len(res.events.kind) and res.events.kind[-1] == EV_OFF_END
    # where the contact first passes the end, to the reference's grid resolution
    assert abs(res.events.t[-1] - grid[1 + past[0]]) <= 2 * (grid[1] - grid[0])


def test_start_delay_zero_is_refused_in_one_line(tmp_path, capsys):
    """At t = 0 the object is at rest and its friction has no direction: a seeding delay of
    0 divided by zero in the friction kernel and printed a traceback."""
    path = tmp_path / "case.toml"
    path.write_text(BASE + "\n[backends.analytic]\nstart_delay = 0\n")
    code = main(["simulate", str(path), "--out", str(tmp_path / "o.csv")])
    err = capsys.readouterr().err
    assert code == 2 and "backends.analytic.start_delay" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o.csv").exists()
    with pytest.raises(ValueError, match="start_delay"):
        solve_push(build_model(_triangle()), start_delay=0.0)


def test_the_scan_brackets_a_root_between_its_last_point_and_a_vertex():
    """The true start lies between the last midpoint of an edge's scan cells and the edge's
    end vertex: the earlier grid (midpoints only) misses it, the grid up to the vertices
    finds it."""
    from pushpose.analytic.sensing import scan_grid, sense_model

    sc = _triangle()
    model = build_model(sc)
    shape = model.shape
    assert isinstance(shape, PolygonShape)
    s_grid, piece = scan_grid(model, to_vertices=False)
    k = 0
    last = s_grid[piece == k].max()
    s_true = 0.5 * (last + shape.S[k + 1])  # between the last cell midpoint and vertex 1
    truth = build_model(sc, s0=s_true)
    T = sc.duration
    sol = solve_push(truth, t_grid=np.array([0.0, T / 2, T]))
    contacts = [(T / 2, float(sol.Y[1, 6])), (T, float(sol.Y[2, 6]))]
    before = sense_model(model, contacts, scan_to_vertices=False)
    after = sense_model(model, contacts)
    assert not any(abs(r - s_true) < 1e-6 for r in before.roots)
    assert any(abs(r - s_true) < 1e-6 for r in after.roots)
