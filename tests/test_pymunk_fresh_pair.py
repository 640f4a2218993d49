"""pymunk's finger-object pair on a many-sided ellipse polygon: Chipmunk's cached vertices.

Chipmunk warm-starts GJK from the previous step's closest vertices, cached in 8 bits each
(``CACHED_VERTEX_LIMIT``). On a polygon of more than 256 sides that start is a wrong
vertex, and GJK can return a degenerate contact (normal (0, 0), distance 0): on the
disc-ellipse sweep's sample 12 with the 1024-gon the object stopped while the finger went
on and passed through it (reports/engines/pymunk-ellipse/README.md). The backend re-adds
the finger's shape before every step there, so every pair starts cold.

Oracle: the closed-form contact depth, (finger collision radius) - (distance from the
finger centre to the engine's polygon at the engine's pose), against the depth of pymunk's
arbiter on every step that has one. With the re-adding disabled the same push shows the
degenerate contact, so the check can fail.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pushpose.engines.pymunk.model as pm_model
import pushpose.engines.pymunk.stepping as pm_stepping
from pushpose.errors import BackendError
from pushpose.registry import make_backend
from pushpose.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def _distance_to_polygon(p: np.ndarray, verts: np.ndarray) -> float:
    """Distance (m) from the point p (2,) to the boundary of the polygon verts (n, 2)."""
    a, b = verts, np.roll(verts, -1, axis=0)
    e = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, e) / np.einsum("ij,ij->i", e, e), 0.0, 1.0)
    return float(np.min(np.hypot(*(a + t[:, None] * e - p).T)))


def _push_with_depths(monkeypatch, sample) -> tuple[list[tuple[float, float, float]], str | None]:
    """(arbiter depth, closed-form depth, |normal|) per step with an arbiter; the failure."""
    rows: list[tuple[float, float, float]] = []
    local_verts: dict[int, np.ndarray] = {}
    orig = pm_stepping.PushRun._velocity_callback

    def callback(self, body, gravity, damping, dt):
        orig(self, body, gravity, damping, dt)
        if self.geometry is None:
            return
        (nx, ny), _, depth = self.geometry
        local = local_verts.setdefault(id(self), np.array([tuple(v) for v in self.poly.get_vertices()]))
        c, s = np.cos(body.angle), np.sin(body.angle)
        world = local @ np.array([[c, s], [-s, c]]) + np.array(tuple(body.position))
        centre = np.array(tuple(self.fbody.position))
        closed = self.circle.radius - _distance_to_polygon(centre, world)
        rows.append((depth, closed, float(np.hypot(nx, ny))))

    monkeypatch.setattr(pm_stepping.PushRun, "_velocity_callback", callback)
    try:
        make_backend("pymunk").run(sample)
    except BackendError as exc:
        return rows, str(exc)
    return rows, None


@pytest.fixture(scope="module")
def sample12():
    sc = load_scenario(ROOT / "scenarios" / "disc-ellipse.toml")
    return [s for _, s in sc.samples()][12]


def test_default_polygon_is_beyond_chipmunks_cached_vertices():
    assert (
        make_backend("pymunk").settings_for(load_scenario(ROOT / "scenarios" / "disc-ellipse.toml"))[
            "ellipse_sides"
        ]
        > pm_model.CACHED_VERTEX_LIMIT
    )


def test_every_step_has_the_closed_form_contact_depth(monkeypatch, sample12):
    rows, failure = _push_with_depths(monkeypatch, sample12)
    assert failure is None
    depth = np.array(rows)
    assert len(depth) > 1000  # the finger touches on most of the 2000 steps
    # the arbiter's depth is the closed form to rounding (measured 2.4e-17 m)
    assert np.max(np.abs(depth[:, 0] - depth[:, 1])) < 1e-9
    assert np.min(depth[:, 2]) > 1 - 1e-9  # a unit normal on every step


def test_without_cold_starts_the_cached_vertices_break_the_contact(monkeypatch, sample12):
    monkeypatch.setattr(pm_model, "CACHED_VERTEX_LIMIT", 10**9)
    rows, failure = _push_with_depths(monkeypatch, sample12)
    depth = np.array(rows)
    degenerate = depth[:, 2] < 0.5
    assert degenerate.any()  # normal (0, 0): what made the object stop under the finger
    assert np.max(np.abs(depth[:, 0] - depth[:, 1])) > 1e-4
    assert failure is not None and "passed through" in failure
