"""Tests of the pymunk backend against closed forms and an independent ODE reference.

Oracles: the closed-form deceleration of a sliding body (mu g) and the friction torque of
a spinning square and disc (physics notes); the convex objective the implicit step
minimises; symmetry (a centroid push cannot turn the object, and needs exactly
m (a + mu g)); the prescribed finger path; and a high-accuracy DOP853 solution of the same
push with the same support points in maximal coordinates, written here independently of
the backend (its initial accelerations come from Gauss's principle, minimised by
Nelder-Mead).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize

import pushpose
from pushpose import BackendError, ScenarioError, parse_scenario
from pushpose.engines.pymunk import (
    ImplicitSupportFriction,
    PymunkSimulator,
    torque_bound,
)
from pushpose.engines.support import support_points
from pushpose.geometry import EllipseShape, PolygonShape, initial_pose, make_finger, make_object, rot
from pushpose.motion import FingerMotion
from pushpose.trajectory import CSV_COLUMNS

pytest.importorskip("pymunk")

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
MU, G, M = 0.3, 9.81, 0.1
SQUARE = [[-0.04, -0.04], [0.04, -0.04], [0.04, 0.04], [-0.04, 0.04]]
TRIANGLE = [[0.0, 0.0], [0.12, 0.0], [0.04, 0.09]]


def scenario(**tables) -> pushpose.Scenario:
    """A push of the Figure 5 triangle, with tables replaced by ``tables``."""
    data = {
        "name": "test",
        "object": {"shape": "polygon", "vertices": TRIANGLE, "mass": M},
        "finger": {"shape": "disc", "radius": 0.01},
        "plane": {"mu": MU},
        "start": {"s0": 0.05, "u0": 90.0},
        "motion": {"acceleration": [0.0, 0.2], "duration": 1.0},
    }
    data.update(tables)
    return parse_scenario(data)


def friction_for(shape, n: int) -> ImplicitSupportFriction:
    pts, w = support_points(shape, n)
    return ImplicitSupportFriction(pts, w, mass=M, moment=M * shape.gyration_sq, mu=MU, g=G)


@pytest.fixture(scope="module")
def figure5():
    sc = pushpose.load_scenario(SCENARIOS / "figure5-triangle.toml")
    return sc, PymunkSimulator().run(sc)


# ---------------------------------------------------------------------------------------
# The implicit friction step alone
# ---------------------------------------------------------------------------------------


def test_translation_decelerates_at_mu_g_and_stops_without_creep():
    tri = PolygonShape.from_listed(np.array(TRIANGLE))  # not symmetric: no help from symmetry
    fr = friction_for(tri, 64)
    dt = 1e-3
    v0 = np.array([0.3, -0.2, 0.0])
    speed0 = float(np.hypot(v0[0], v0[1]))
    V = v0.copy()
    speeds, spins = [], []
    for _ in range(250):
        V = fr.step(V, dt)
        speeds.append(math.hypot(V[0], V[1]))
        spins.append(V[2])
        if speeds[-1] > 0:  # direction kept exactly
            assert V[0] / speeds[-1] == pytest.approx(v0[0] / speed0, abs=1e-12)
    t = dt * np.arange(1, 251)
    exact = np.maximum(speed0 - MU * G * t, 0.0)
    # measured: 4e-16 m/s
    assert np.max(np.abs(np.array(speeds) - exact)) < 1e-12
    assert np.max(np.abs(spins)) < 1e-12
    # stops within the step where v0 - mu g t crosses 0, and then stays exactly at rest
    stop = int(np.argmax(np.array(speeds) == 0.0))
    assert abs(t[stop] - speed0 / (MU * G)) <= dt
    assert all(s == 0.0 for s in speeds[stop:])
    assert fr.step(np.zeros(3), dt).tolist() == [0.0, 0.0, 0.0]


def test_static_threshold_is_exact():
    """Below mu g dt a sliding body stops in one step, exactly; above it keeps sliding."""
    fr = friction_for(EllipseShape(a=0.05, b=0.03), 64)
    dt = 1e-3
    d = MU * G * dt
    assert fr.step(np.array([0.0, 0.999 * d, 0.0]), dt).tolist() == [0.0, 0.0, 0.0]
    V = fr.step(np.array([0.0, 1.001 * d, 0.0]), dt)
    # to within the solver's smoothing speed 1e-6 mu g dt (measured 5e-7 mu g dt)
    assert V[1] == pytest.approx(0.001 * d, abs=1e-6 * d)
    assert V[1] > 0
    assert fr.stats["stops"] == 1


@pytest.mark.parametrize(
    ("shape", "exact"),
    [
        (PolygonShape.from_listed(np.array(SQUARE)), 0.08 * (math.sqrt(2) + math.asinh(1)) / 6),
        (EllipseShape(a=0.05, b=0.05), 2 * 0.05 / 3),
    ],
    ids=["square", "disc"],
)
def test_spin_down_torque_converges_with_support_points(shape, exact):
    """Torque of uniform pressure about the centre: square a (sqrt 2 + asinh 1)/6, disc 2R/3."""
    dt, w0 = 1e-3, 3.0
    assert torque_bound(shape) == pytest.approx(exact, rel=1e-6)
    errors = []
    for n in (16, 64, 256, 1024):
        fr = friction_for(shape, n)
        V = fr.step(np.array([0.0, 0.0, w0]), dt)
        alpha = (w0 - V[2]) / dt
        alpha_exact = MU * G * exact / shape.gyration_sq
        errors.append(abs(alpha / alpha_exact - 1))
        assert abs(V[0]) < 1e-12 and abs(V[1]) < 1e-12  # symmetric: no force
    # measured (square): 3.8e-2, 1.0e-2, 2.6e-3, 6.5e-4, about 1/N
    assert errors[0] > errors[1] > errors[2] > errors[3]
    assert errors[3] < 2e-3
    assert errors[0] / errors[2] > 5


def test_spinning_square_stops_exactly():
    sq = PolygonShape.from_listed(np.array(SQUARE))
    fr = friction_for(sq, 256)
    dt, w0 = 1e-3, 1.0
    alpha = (w0 - fr.step(np.array([0.0, 0.0, w0]), dt)[2]) / dt
    V = np.array([0.0, 0.0, w0])
    history = []
    for _ in range(int(1.5 * w0 / alpha / dt)):
        V = fr.step(V, dt)
        history.append(V[2])
    history = np.array(history)
    stop = int(np.argmax(history == 0.0))
    assert history[stop - 1] > 0 and abs((stop + 1) * dt - w0 / alpha) <= dt
    assert np.all(history[stop:] == 0.0)
    assert np.all(np.diff(history[:stop]) == pytest.approx(-alpha * dt, rel=1e-9))


def test_step_minimises_the_convex_objective():
    """The returned V beats every nearby point of f, including near rest and near a kink."""
    rng = np.random.default_rng(7)
    tri = PolygonShape.from_listed(np.array(TRIANGLE))
    fr = friction_for(tri, 64)
    dt = 1e-3
    d = MU * G * dt
    cases = [rng.normal(size=3) * s for s in (0.1, 0.01, 3 * d, d, 0.3 * d) for _ in range(8)]
    # a rotation about a support point: that point is at rest (a kink of f)
    p = fr.points[5]
    cases.append(np.array([0.4 * p[1], -0.4 * p[0], 0.4]))
    for vstar in cases:
        vstar[2] *= 10.0  # rad/s scale
        V = fr.step(vstar, dt)
        f0 = fr.objective(V, vstar, dt)
        for h in (1e-4 * d, 1e-2 * d, d):
            for dirn in np.vstack([np.eye(3), -np.eye(3), rng.normal(size=(6, 3))]):
                dirn = dirn * np.array([1.0, 1.0, 10.0])
                assert fr.objective(V + h * dirn, vstar, dt) >= f0 - 1e-12 * f0 - 1e-22
    assert fr.stats["unconverged"] == 0


def test_constrained_step_satisfies_the_contact_row():
    """With a contact row the end velocity meets a.V = b, minimises f on that line, and the
    returned hand-on velocity differs from it by a positive multiplier along M^-1 a."""
    rng = np.random.default_rng(3)
    tri = PolygonShape.from_listed(np.array(TRIANGLE))
    fr = friction_for(tri, 64)
    dt = 5e-4
    mdiag = np.array([fr.mass, fr.mass, fr.moment])
    for _ in range(20):
        vstar = rng.normal(size=3) * np.array([0.02, 0.02, 0.3])
        a = np.array([*rng.normal(size=2), 0.0])
        a[:2] /= np.linalg.norm(a[:2])
        a[2] = rng.uniform(-0.05, 0.05)
        b = float(a @ vstar) + 0.01  # the finger pushes harder than the object moves
        hand_on = fr.step(vstar, dt, (a, b))
        V, lam = fr.last_end, fr.last_multiplier
        assert a @ V == pytest.approx(b, abs=1e-12)
        assert lam > 0
        np.testing.assert_allclose(V, hand_on + a * lam / mdiag, atol=1e-12)
        z = np.cross(a, rng.normal(size=3))
        f0 = fr.objective(V, vstar, dt)
        for h in (1e-6, 1e-4, 1e-2):
            assert fr.objective(V + h * z, vstar, dt) >= f0 - 1e-15
            assert fr.objective(V - h * z, vstar, dt) >= f0 - 1e-15
        # a row that does not bind leaves the free minimiser
        free = fr.step(vstar, dt)
        np.testing.assert_allclose(fr.step(vstar, dt, (a, float(a @ free) - 1.0)), free)


# ---------------------------------------------------------------------------------------
# Whole pushes
# ---------------------------------------------------------------------------------------


def test_centroid_push_is_pure_translation_with_exact_force():
    sc = scenario(
        object={"shape": "polygon", "vertices": SQUARE, "mass": 0.2},
        start={"s0": 0.04, "u0": 90.0},  # the middle of the bottom edge, under the centroid
    )
    tr = PymunkSimulator().run(sc)
    assert np.max(np.abs(tr.theta)) < 1e-9  # measured 1e-13 deg
    assert np.max(np.abs(tr.pose[:, 0])) < 1e-12
    assert set(tr.contact) == {"edge"}
    np.testing.assert_allclose(tr.u, 90.0, atol=1e-9)
    # a frictionless finger pushing a translating object: N = m (a + mu g); row 0 is the
    # mean over the first 10 ms, which includes the start from rest (measured 2e-4 off)
    np.testing.assert_allclose(tr.normal_force[1:], 0.2 * (0.2 + MU * G), rtol=1e-6)
    assert tr.normal_force[0] == pytest.approx(0.2 * (0.2 + MU * G), rel=2e-3)
    # the object keeps its distance to the finger: 4 cm half-width plus the finger radius
    np.testing.assert_allclose(tr.pose[:, 1] - tr.finger[:, 1], 0.05, atol=1e-7)


def test_separation_free_slide_and_recontact():
    """The finger brakes harder than mu g: the object slides free at exactly -mu g, stops
    exactly, and the finger catches it again; none of this is a failure."""
    sc = scenario(
        object={"shape": "polygon", "vertices": SQUARE, "mass": 0.2},
        start={"s0": 0.04, "u0": 90.0},
        motion={
            "segments": [
                {"duration": 0.4, "acceleration": [0.0, 0.3]},
                {"duration": 0.03, "acceleration": [0.0, -4.0]},
                {"duration": 0.57, "acceleration": [0.0, 0.5]},
            ]
        },
    )
    tr = PymunkSimulator().run(sc)
    kinds = [e.kind for e in tr.events]
    assert kinds == ["segment", "contact_lost", "segment", "at_rest", "recontact"]
    lost, rest, back = (tr.events_of(k)[0].t for k in ("contact_lost", "at_rest", "recontact"))
    assert 0.4 < lost < 0.41 and back > rest
    free = (tr.t > lost + 0.01) & (tr.t < rest - 0.01)
    assert free.sum() >= 2
    assert np.all(tr.contact[free] == "none") and np.all(np.isnan(tr.u[free]))
    accel = np.diff(tr.pose[:, 1], 2) / 0.01**2
    inner = free[1:-1] & free[:-2] & free[2:]
    np.testing.assert_allclose(accel[inner], -MU * G, rtol=1e-9)
    # at rest: the pose does not change at all until the finger is back
    still = (tr.t > rest + 0.001) & (tr.t < back)
    assert still.sum() >= 2 and np.all(tr.pose[still] == tr.pose[still][0])
    assert tr.contact[-1] == "edge"


def test_finger_tracks_the_prescribed_motion():
    sc = scenario(
        motion={
            "segments": [
                {"duration": 0.3, "acceleration": [0.1, 0.3]},
                {"duration": 0.2, "acceleration": [0.0, 0.0]},
                {"duration": 0.25, "acceleration": [-0.05, 0.4]},
            ]
        }
    )
    tr = PymunkSimulator().run(sc)
    assert tr.meta["tracking_error_max_m"] < 1e-4  # measured 0 (rounding)
    assert tr.meta["tracking_error_max_m"] < 1e-12
    motion = FingerMotion.from_segments(sc.motion)
    np.testing.assert_allclose(tr.finger, motion.position(tr.t), atol=1e-12)
    assert [e.t for e in tr.events_of("segment")] == pytest.approx([0.3, 0.5])


def test_rotating_the_whole_push_rotates_the_result():
    """Finger frame, push direction and object all turned by 30 deg: u (finger frame) is
    unchanged and theta is 30 deg more (measured to 2e-13 deg)."""
    base = PymunkSimulator().run(scenario(start={"s0": 0.03, "u0": 90.0}))
    a = 0.2 * np.array([-math.sin(math.radians(30)), math.cos(math.radians(30))])
    turned = PymunkSimulator().run(
        scenario(
            start={"s0": 0.03, "u0": 90.0},
            finger={"shape": "disc", "radius": 0.01, "angle": 30.0},
            motion={"acceleration": a.tolist(), "duration": 1.0},
        )
    )
    np.testing.assert_allclose(turned.u, base.u, atol=1e-8)
    np.testing.assert_allclose(turned.theta, base.theta + 30.0, atol=1e-8)
    np.testing.assert_allclose(turned.s, base.s, atol=1e-10)


def test_triangle_trajectory_format(figure5):
    sc, tr = figure5
    n = round(sc.duration / sc.output_dt) + 1
    assert len(tr) == n
    np.testing.assert_allclose(tr.t, np.arange(n) * sc.output_dt)
    assert tr.finger.shape == (n, 2) and tr.pose.shape == (n, 3)
    assert tr.u.shape == tr.s.shape == tr.contact.shape == tr.normal_force.shape == (n,)
    assert tuple(tr.to_dataframe().columns) == CSV_COLUMNS
    assert tr.backend == "pymunk" and tr.scenario == sc.name
    # row 0 is the initial state
    assert tr.u[0] == sc.start.u0 and tr.contact[0] == "edge" and tr.s[0] == sc.start.s0
    obj, finger = make_object(sc.object), make_finger(sc.finger)
    x0, y0, th0 = initial_pose(finger, obj, sc.start.s0, math.radians(sc.start.u0))
    np.testing.assert_allclose(tr.pose[0], [x0, y0, math.degrees(th0)], atol=1e-12)
    assert np.all(tr.finger[0] == 0.0)
    # a push from u0 = 90 deg into the bottom edge: contact all along, s on that edge
    assert set(tr.contact) == {"edge"}
    assert np.all((tr.s >= 0) & (tr.s < 0.12))
    assert np.all(np.abs(np.diff(tr.u)) < 5) and np.all(np.abs(np.diff(tr.theta)) < 5)
    # the contact normal is the edge's: u - theta stays 90 deg
    np.testing.assert_allclose(tr.u - tr.theta, 90.0, atol=1e-6)
    assert np.all(tr.normal_force > 0)
    meta = tr.meta
    assert meta["engine"] == "pymunk" and meta["engine_version"] == PymunkSimulator.version()
    assert meta["support_points"] == len(support_points(obj, 1024)[0])
    assert meta["settings"]["dt"] == PymunkSimulator.setting_defaults()["dt"]
    assert 0 <= meta["penetration_max_m"] < 1e-6
    assert meta["friction_solver"]["unconverged"] == 0
    assert meta["wall_time_s"] < 5.0  # measured 0.15 s


def test_registry_and_unsupported_fingers():
    assert pushpose.get_backend("pymunk") is PymunkSimulator
    line = scenario(
        object={"shape": "ellipse", "semi_axes": [0.05, 0.03]},
        finger={"shape": "line", "length": 0.1},
        start={"s0": 0.1, "u0": 0.0},
    )
    assert "disc" in PymunkSimulator().unsupported(line)
    with pytest.raises(ScenarioError, match="disc fingers only"):
        PymunkSimulator().run(line)
    with pytest.raises(ScenarioError, match="unknown setting"):
        PymunkSimulator(timestep=1e-3)
    with pytest.raises(ScenarioError, match="support"):
        PymunkSimulator(support="magic")


def test_vertex_contact_is_reported():
    """Pushed near its end, the bottom edge slides off the finger onto vertex 1."""
    tr = PymunkSimulator().run(scenario(start={"s0": 0.11, "u0": 90.0}))
    ev = tr.events_of("edge_to_vertex")
    assert ev and ev[0].detail == "edge 0 -> vertex 1"
    on_vertex = tr.contact == "vertex"
    assert on_vertex.any()
    np.testing.assert_allclose(tr.s[on_vertex], 0.12, atol=1e-6)  # s stays at the vertex


def test_ellipse_contact_is_smooth():
    sc = pushpose.load_scenario(SCENARIOS / "disc-ellipse.toml")
    tr = PymunkSimulator(support_points=256).run(sc)
    assert set(tr.contact) == {"smooth"}
    assert tr.u[0] == sc.start.u0 and not tr.events
    assert np.all(np.abs(np.diff(tr.u)) < 2)
    assert tr.meta["penetration_max_m"] < 1e-6


# ---------------------------------------------------------------------------------------
# Against an independent reference of the same support points
# ---------------------------------------------------------------------------------------


def reference_push(sc, n_points: int):
    """theta(t) (deg) of a disc pushing one polygon edge, same support points: maximal
    coordinates with a contact multiplier, DOP853 at rtol 1e-11."""
    obj, fin = make_object(sc.object), make_finger(sc.finger)
    motion = FingerMotion.from_segments(sc.motion)
    m, mu, g, r = sc.object.mass, sc.plane.mu, sc.plane.g, fin.radius
    inertia = m * obj.gyration_sq
    pts, w = support_points(obj, n_points)
    cw = w * mu * m * g
    x0, y0, th0 = initial_pose(fin, obj, sc.start.s0, math.radians(sc.start.u0))
    nb = obj.normals[obj.edge_of(sc.start.s0)]
    J = np.array([[0.0, -1.0], [1.0, 0.0]])

    def rhs(t, y):
        X, th, V, om = y[:2], y[2], y[3:5], y[5]
        c, cd, cdd = motion.position(t), motion.velocity(t), motion.acceleration(t)
        n = rot(th) @ nb
        rw = pts @ rot(th).T
        v = V + om * (rw @ J.T)
        vh = v / np.linalg.norm(v, axis=1)[:, None]
        A = np.zeros((4, 4))
        A[0, 0] = A[1, 1] = m
        A[2, 2] = inertia
        A[:2, 3] = n
        p = c - r * n - X
        A[2, 3] = p[0] * n[1] - p[1] * n[0]
        A[3, :3] = [-n[0], -n[1], (J @ n) @ (c - X)]
        b = np.array(
            [
                -(cw @ vh[:, 0]),
                -(cw @ vh[:, 1]),
                -(cw @ (rw[:, 0] * vh[:, 1] - rw[:, 1] * vh[:, 0])),
                om * om * (n @ (c - X)) - 2 * om * ((J @ n) @ (cd - V)) - n @ cdd,
            ]
        )
        z = np.linalg.solve(A, b)
        return [V[0], V[1], om, z[0], z[1], z[2]]

    # initial accelerations: Gauss's principle on the plane of the contact constraint
    n0 = rot(th0) @ nb
    row = np.array([-n0[0], -n0[1], (J @ n0) @ (-np.array([x0, y0]))])
    rhs0 = -n0 @ motion.acceleration(0.0)
    base = row * rhs0 / (row @ row)
    Z = np.linalg.svd(row[None, :])[2][1:].T
    rw0 = pts @ rot(th0).T

    def psi(y):
        acc = base + Z @ y
        a_pts = acc[:2] + acc[2] * (rw0 @ J.T)
        return 0.5 * (np.array([m, m, inertia]) * acc**2).sum() + cw @ np.linalg.norm(a_pts, axis=1)

    a0 = (
        base
        + Z
        @ minimize(
            psi, np.zeros(2), method="Nelder-Mead", options={"xatol": 1e-13, "fatol": 1e-18, "maxiter": 4000}
        ).x
    )
    d = 1e-7
    y0v = [
        x0 + 0.5 * a0[0] * d * d,
        y0 + 0.5 * a0[1] * d * d,
        th0 + 0.5 * a0[2] * d * d,
        a0[0] * d,
        a0[1] * d,
        a0[2] * d,
    ]
    t = np.arange(round(sc.duration / sc.output_dt) + 1) * sc.output_dt
    sol = solve_ivp(rhs, (d, sc.duration), y0v, method="DOP853", rtol=1e-11, atol=1e-14, dense_output=True)
    return np.degrees(sol.sol(np.clip(t, d, None))[2])


def test_matches_reference_with_first_order_convergence():
    sc = scenario(start={"s0": 0.08, "u0": 90.0})  # 2.7 cm off centre, turns 69 deg
    ref = reference_push(sc, 64)
    assert abs(ref[-1] - 68.57) < 0.05  # the reference itself
    err = {}
    for coupling, dt in (("contact", 1e-3), ("contact", 5e-4), ("none", 5e-4)):
        tr = PymunkSimulator(dt=dt, support_points=64, coupling=coupling).run(sc)
        assert set(tr.contact) == {"edge"}
        err[coupling, dt] = float(np.max(np.abs(tr.theta - ref)))
    # measured 0.0060, 0.0031 and 0.18 deg
    assert err["contact", 5e-4] < 0.01
    assert 1.6 < err["contact", 1e-3] / err["contact", 5e-4] < 2.4  # first order in dt
    assert err["none", 5e-4] > 10 * err["contact", 5e-4]  # the plain splitting is worse


def test_pivot_recipes_are_measurably_wrong():
    sc = scenario(start={"s0": 0.03, "u0": 90.0})
    implicit = PymunkSimulator(support_points=64).run(sc)
    pivots = PymunkSimulator(support="pivots", support_points=64).run(sc)
    gear = PymunkSimulator(support="pivot_gear").run(sc)
    # measured: implicit -66.8 deg; pivots -71.9 deg (5.2 deg off); pivot+gear 0 deg
    assert abs(pivots.theta[-1] - implicit.theta[-1]) > 1.0
    assert abs(implicit.theta[-1]) > 30 and np.max(np.abs(gear.theta)) < 1e-6


# ---------------------------------------------------------------------------------------
# Failure detection
# ---------------------------------------------------------------------------------------


def test_penetration_bound_raises():
    with pytest.raises(BackendError) as err:
        PymunkSimulator(max_penetration=1e-9).run(scenario())
    assert err.value.kind == "penetration" and err.value.t is not None


def test_ridiculous_time_step_raises():
    with pytest.raises(BackendError) as err:
        PymunkSimulator(dt=0.1).run(scenario(output={"dt": 0.1}))
    assert err.value.kind == "penetration"


def test_tunnelling_finger_raises_lost_contact():
    """A 1 cm thin triangle and a step in which the finger moves 10 cm."""
    sc = scenario(
        object={"shape": "polygon", "vertices": [[0.0, 0.0], [0.12, 0.0], [0.06, 0.01]]},
        start={"s0": 0.06, "u0": 90.0},
        motion={"acceleration": [0.0, 20.0], "duration": 1.0},
        output={"dt": 0.1},
    )
    with pytest.raises(BackendError) as err:
        PymunkSimulator(dt=0.1).run(sc)
    assert err.value.kind == "lost_contact"
