"""Tests of the MuJoCo backend against closed forms and an independent rigid-body model.

Oracles:
* uniform-pressure Coulomb friction: a sliding object decelerates at mu g along its velocity;
  a square of side a spinning about its centre feels the torque mu m g a (sqrt 2 + asinh 1)/6;
* each foot's time-averaged load is its weight m g w_i;
* a reduced-coordinate model of a disc pushing one polygon edge (rigid contact, exact
  Coulomb friction at given points), integrated with scipy, written here independently of
  the backend;
* geometry: the contact point read from u on the disc and from s on the object coincide.
The naive recipes ("spheres", pyramidal cones) are run too, to show the failures they are
kept to demonstrate.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pushpose
from pushpose.engines import mujoco as mb
from pushpose.errors import BackendError, ScenarioError
from pushpose.geometry import PolygonShape, initial_pose, make_finger, make_object, rot
from pushpose.motion import FingerMotion
from pushpose.trajectory import output_grid

ROOT = Path(__file__).resolve().parents[1]
TRIANGLE = ROOT / "scenarios" / "figure5-triangle.toml"
MU, G, MASS = 0.3, 9.81, 0.1
J = np.array([[0.0, -1.0], [1.0, 0.0]])
SQUARE_SIDE = 0.1
SQUARE = PolygonShape.from_listed(
    np.array([[0.0, 0.0], [SQUARE_SIDE, 0.0], [SQUARE_SIDE, SQUARE_SIDE], [0.0, SQUARE_SIDE]])
)


def triangle(s0: float = 0.03) -> pushpose.Scenario:
    return pushpose.load_scenario(TRIANGLE).replace_value("start.s0", s0)


def scenario_from(text: str) -> pushpose.Scenario:
    return pushpose.parse_scenario(tomllib.loads(text))


def settled(shape, **settings):
    pm = mb.build_model(shape, settings, mass=MASS, plane_mu=MU, g=G)
    d = mujoco.MjData(pm.model)
    mb.settle(pm, d, 0.05)
    return pm, d


# ---------------------------------------------------------------------------------------
# An independent oracle: a disc pushing one edge, reduced coordinates q = (theta, sigma)
# ---------------------------------------------------------------------------------------


def edge_push_reference(sc, points, weights, eps=1e-7):
    """u (deg) on the scenario's output grid for a disc that stays on the edge holding s0.

    The disc centre in the body frame is w = e0 + sigma t + r n, the centroid
    x = c_f(t) - R(theta) w; d'Alembert with a frictionless contact gives
    (A^T A + eta^2 e1 e1^T) q'' = A^T (F - c_f'' - h) + e1 tau per unit mass, with friction
    F, tau the Coulomb sums over the support points (slip speed regularised below eps).
    Returns (t, u_deg, sigma_ok).
    """
    obj = make_object(sc.object)
    finger = make_finger(sc.finger)
    r = finger.radius
    motion = FingerMotion.from_segments(sc.motion)
    mu_g = sc.plane.mu * sc.plane.g
    k = obj.edge_of(sc.start.s0)
    e0, tv, nv = obj.vertices[k], obj.tangents[k], obj.normals[k]
    length = obj.S[k + 1] - obj.S[k]
    _, _, th0 = initial_pose(finger, obj, sc.start.s0, math.radians(sc.start.u0))
    eta2 = obj.gyration_sq

    def rhs(t, y):
        th, sg, dth, dsg = y
        R = rot(th)
        w = e0 + sg * tv + r * nv
        A = np.column_stack([-R @ J @ w, -R @ tv])
        xd = motion.velocity(t) + A @ np.array([dth, dsg])
        P = points @ R.T
        v = xd + dth * (P @ J.T)
        vh = v / np.sqrt((v**2).sum(1) + eps**2)[:, None]
        F = -mu_g * (weights @ vh)
        tau = -mu_g * (weights @ (P[:, 0] * vh[:, 1] - P[:, 1] * vh[:, 0]))
        h = dth**2 * (R @ w) - 2 * dth * dsg * (R @ J @ tv)
        M = A.T @ A + np.diag([eta2, 0.0])
        qdd = np.linalg.solve(M, A.T @ (F - motion.acceleration(t) - h) + np.array([tau, 0.0]))
        return [dth, dsg, qdd[0], qdd[1]]

    t_out = output_grid(sc.duration, sc.output_dt)
    sol = solve_ivp(
        rhs,
        (0.0, sc.duration),
        [th0, sc.start.s0 - obj.S[k], 0.0, 0.0],
        method="Radau",
        t_eval=t_out,
        rtol=1e-8,
        atol=1e-11,
    )
    assert sol.success
    # on a fixed edge the disc's contact direction is -R(theta) n: u = u0 + theta - theta0
    u = sc.start.u0 + np.degrees(sol.y[0] - th0)
    ok = bool(np.all((sol.y[1] > 0) & (sol.y[1] < length)))
    return t_out, u, ok


@pytest.fixture(scope="module")
def triangle_run():
    """The Figure 5 triangle, s0 = 3 cm (the object turns 67 deg), at default settings."""
    sc = triangle(0.03)
    return sc, mb.MujocoSimulator().run(sc)


@pytest.fixture(scope="module")
def fine_reference():
    """The same push in the edge model with a fine quadrature (2028 points): 'exact'."""
    sc = triangle(0.03)
    from pushpose.engines.support import support_points

    pts, wts = support_points(make_object(sc.object), 2000)
    _t, u, ok = edge_push_reference(sc, pts, wts)
    assert ok  # the contact stays on edge 0 over the whole push
    return u


# ---------------------------------------------------------------------------------------
# The backend as the harness sees it
# ---------------------------------------------------------------------------------------


def test_registry_loads_the_backend_and_reports_mujoco_version():
    cls = pushpose.get_backend("mujoco")
    assert cls is mb.MujocoSimulator
    assert cls.version() == mujoco.__version__
    names = {s.name for s in cls.settings}
    assert {
        "dt",
        "support_points",
        "support",
        "cone",
        "impratio",
        "support_solref",
        "iterations",
        "max_penetration",
    } <= names
    for s in cls.settings:
        assert s.doc and isinstance(s.unit, str)


def test_line_fingers_are_refused_with_a_reason():
    sc = pushpose.load_scenario(ROOT / "scenarios" / "line-ellipse.toml")
    sim = mb.MujocoSimulator()
    assert sim.unsupported(sc) == "the mujoco backend models disc and ellipse fingers only"
    assert sim.unsupported(triangle()) is None
    with pytest.raises(ScenarioError, match="disc and ellipse fingers only"):
        sim.run(sc)


def test_ellipse_finger_touches_with_opposite_normals():
    """Ellipse finger on an ellipse (the paper's Table 1 pair): at every row the finger's
    normal at the reported u is opposite the object's at the reported s (measured
    0.01 deg), and u starts at u0 (parametric angle)."""
    sc = pushpose.load_scenario(ROOT / "scenarios" / "ellipse-ellipse.toml")
    assert mb.MujocoSimulator().unsupported(sc) is None
    tr = mb.MujocoSimulator(support_points=64).run(sc)
    obj, finger = make_object(sc.object), make_finger(sc.finger)
    assert tr.u[0] == sc.start.u0 and np.all(tr.contact == "smooth")
    worst = 0.0
    for i in range(len(tr)):
        nf = finger.normal(math.radians(tr.u[i]))
        no = rot(math.radians(tr.pose[i, 2])) @ obj.normal(tr.s[i])
        worst = max(worst, abs(math.degrees(math.atan2(nf[0] * no[1] - nf[1] * no[0], -(nf @ no)))))
    assert worst < 0.05
    assert abs(tr.u[-1] - tr.u[0]) > 5  # the contact moves on the finger


def test_trajectory_rows_columns_and_initial_row(triangle_run):
    sc, tr = triangle_run
    n = round(sc.duration / sc.output_dt) + 1
    assert len(tr) == n
    assert np.allclose(tr.t, np.arange(n) * sc.output_dt)
    assert tr.finger.shape == (n, 2) and tr.pose.shape == (n, 3)
    assert list(tr.to_dataframe().columns) == list(pushpose.trajectory.CSV_COLUMNS)
    assert tr.u[0] == sc.start.u0 and tr.s[0] == sc.start.s0
    assert tr.contact[0] == "edge"
    x0, y0, th0 = initial_pose(
        make_finger(sc.finger), make_object(sc.object), sc.start.s0, math.radians(sc.start.u0)
    )
    assert np.allclose(tr.pose[0], [x0, y0, math.degrees(th0)], atol=1e-12)
    assert np.all(tr.contact == "edge")  # this push stays on edge 0
    assert np.all(np.isfinite(tr.u)) and np.all((tr.s >= 0) & (tr.s < 0.12))
    assert np.all(tr.normal_force[1:] >= 0) and np.mean(tr.normal_force[1:]) > 0.1
    assert tr.backend == "mujoco" and tr.scenario == sc.name
    meta = tr.meta
    assert meta["engine"] == "mujoco" and meta["engine_version"] == mujoco.__version__
    from pushpose.engines.support import support_points

    assert meta["support_points"] == len(support_points(make_object(sc.object), 256)[1])
    assert meta["wall_time_s"] > 0


def test_finger_tracks_the_prescribed_motion(triangle_run):
    sc, tr = triangle_run
    motion = FingerMotion.from_segments(sc.motion)
    assert tr.meta["tracking_error_max_m"] < 1e-4
    assert np.max(np.abs(tr.finger - motion.position(tr.t))) < 1e-4
    # the contact is stiff: penetration stays microns (17 um in the notes' recipe)
    assert 0 < tr.meta["penetration_max_m"] < 5e-5


def test_contact_readout_belongs_to_the_rows_own_pose(triangle_run):
    """u and s are read from contacts at the row's own state, not one step earlier.

    On an edge the disc's contact direction is the edge's inward normal, so u follows
    from theta alone: they agree to 2e-5 deg. Contacts one step stale (positions read
    after mj_step without a fresh mj_forward) put u off by v dt / r, about 1 deg at the
    end of this push. The point at u on the disc and the point at s on the object must
    also coincide, up to the penetration.
    """
    sc, tr = triangle_run
    obj = make_object(sc.object)
    r = sc.finger.radius
    u_geom = []
    for i in range(len(tr)):
        n = rot(math.radians(tr.pose[i, 2])) @ obj.normals[obj.edge_of(tr.s[i])]
        u_geom.append(math.degrees(math.atan2(-n[1], -n[0])))
    u_geom = np.array(u_geom)
    u_geom += 360.0 * np.round((tr.u - u_geom) / 360.0)
    assert np.max(np.abs(tr.u - u_geom)) < 0.01
    u = np.radians(tr.u)
    on_finger = tr.finger + r * np.stack([np.cos(u), np.sin(u)], axis=1)
    on_object = np.array(
        [tr.pose[i, :2] + rot(math.radians(tr.pose[i, 2])) @ obj.point(tr.s[i]) for i in range(len(tr))]
    )
    gap = np.linalg.norm(on_finger - on_object, axis=1)
    assert np.max(gap) < 2 * tr.meta["penetration_max_m"] + 1e-6


def test_triangle_push_agrees_with_the_rigid_edge_model(triangle_run, fine_reference):
    """Figure 5 triangle, s0 = 3 cm: engine against the independent edge model.

    Against the same 243 support points the engine is within 0.04 deg (measured 0.03);
    against the fine quadrature the discretisation error adds about 0.1 deg (measured
    0.11), inside the scenario's 0.5 deg tolerance.
    """
    sc, tr = triangle_run
    pm = mb.build_model(make_object(sc.object), {})
    _, u_same, ok = edge_push_reference(sc, pm.points, pm.weights)
    assert ok
    assert np.max(np.abs(tr.u - u_same)) < 0.1
    assert np.max(np.abs(tr.u - fine_reference)) < 0.3
    assert abs(tr.u[-1] - tr.u[0]) > 60  # a push that turns the object a lot


def test_naive_spheres_recipe_is_far_off_on_the_triangle(fine_reference):
    """All support spheres rigid on one body: the object barely turns (about 65 deg off)."""
    tr = mb.MujocoSimulator(support="spheres", support_points=64).run(triangle(0.03))
    assert np.max(np.abs(tr.u - fine_reference)) > 20


def test_rotating_the_finger_frame_only_shifts_u():
    """finger.angle = 30 deg with u0 = 60 deg is the same push, u read 30 deg lower."""
    sim = mb.MujocoSimulator(support_points=64)
    sc = triangle(0.05)
    a = sim.run(sc)
    b = sim.run(sc.replace_value("finger.angle", 30.0).replace_value("start.u0", 60.0))
    assert np.max(np.abs(b.u + 30.0 - a.u)) < 1e-9
    assert np.max(np.abs(b.pose - a.pose)) < 1e-9


@pytest.mark.parametrize("walls", ["ellipsoid", "mesh"])
def test_ellipse_contact_normal_is_the_ellipses(walls):
    """Disc on an ellipse: the contact direction on the disc is the ellipse's inward normal
    at the reported s. The ellipsoid walls (default) keep it to 1e-5 deg; the 128-gon prism
    is off by up to 0.9 deg, as each facet has a single normal."""
    sc = pushpose.load_scenario(ROOT / "scenarios" / "disc-ellipse.toml")
    obj = make_object(sc.object)
    tr = mb.MujocoSimulator(support_points=64, ellipse_walls=walls).run(sc)
    assert np.all(tr.contact == "smooth")
    u_geom = []
    for i in range(len(tr)):
        n = rot(math.radians(tr.pose[i, 2])) @ obj.normal(tr.s[i])
        u_geom.append(math.degrees(math.atan2(-n[1], -n[0])))
    u_geom = np.array(u_geom)
    u_geom += 360.0 * np.round((tr.u - u_geom) / 360.0)
    err = np.max(np.abs(tr.u - u_geom))
    if walls == "ellipsoid":
        assert err < 0.01
    else:
        assert err > 0.3


def test_a_push_through_the_centroid_of_a_square_is_a_pure_translation():
    text = """
name = "square-centre"
[object]
shape = "polygon"
vertices = [[0.0, 0.0], [0.1, 0.0], [0.1, 0.1], [0.0, 0.1]]
[finger]
shape = "disc"
radius = 0.01
[plane]
mu = 0.3
[start]
s0 = %r
u0 = 90.0
[motion]
acceleration = [0.0, 0.2]
duration = 0.6
"""
    sim = mb.MujocoSimulator(support_points=64)
    tr = sim.run(scenario_from(text % 0.05))
    assert np.max(np.abs(tr.theta)) < 1e-6
    assert np.max(np.abs(tr.pose[:, 0] - tr.pose[0, 0])) < 1e-9
    assert np.max(np.abs(tr.u - 90.0)) < 1e-6
    # it moves with the finger, one half side plus the radius ahead of it
    assert np.allclose(tr.pose[:, 1] - tr.finger[:, 1], 0.06, atol=2e-5)
    # the same push 1 cm off centre turns the square: the test above can fail
    off = sim.run(scenario_from(text % 0.04))
    assert np.max(np.abs(off.theta)) > 1.0


# ---------------------------------------------------------------------------------------
# Support friction against closed forms
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("angle_deg", [0.0, 45.0])
def test_a_sliding_object_decelerates_at_mu_g(angle_deg):
    """Stopping time of a square launched at 0.2 m/s: v0 / (mu g) to 3 % (measured 0.1 %).

    The feet hop together while sliding, so the load swings +-35 % over 10 ms; the
    deceleration averaged over the slide is what must be right. The path stays straight.
    """
    pm, d = settled(SQUARE, support_points=64)
    od, oq = pm.obj_dof, pm.obj_qpos
    v0, a = 0.2, math.radians(angle_deg)
    start = d.qpos[oq : oq + 2].copy()
    d.qvel[od : od + 2] = (v0 * math.cos(a), v0 * math.sin(a))
    steps = 0
    while math.hypot(*d.qvel[od : od + 2]) > 1e-3 * v0 and steps < 1000:
        mujoco.mj_step(pm.model, d)
        steps += 1
    t_stop = steps * pm.model.opt.timestep
    assert t_stop == pytest.approx(v0 / (MU * G), rel=0.03)
    moved = d.qpos[oq : oq + 2] - start
    assert abs(math.degrees(math.atan2(moved[1], moved[0])) - angle_deg) < 1e-6
    assert abs(d.qpos[oq + 2]) < 1e-9


def test_pyramidal_cones_are_anisotropic():
    """The pyramidal cone's friction depends on the sliding direction (the notes' 0.707)."""
    times = []
    for angle in (0.0, 45.0):
        pm, d = settled(SQUARE, support_points=16, cone="pyramidal")
        od = pm.obj_dof
        d.qvel[od : od + 2] = (0.2 * math.cos(math.radians(angle)), 0.2 * math.sin(math.radians(angle)))
        steps = 0
        while math.hypot(*d.qvel[od : od + 2]) > 2e-4 and steps < 1000:
            mujoco.mj_step(pm.model, d)
            steps += 1
        times.append(steps)
    assert times[1] / times[0] > 1.2  # elliptic: equal within 3 %, see above


def spin_deceleration(**settings):
    """Angular deceleration (rad/s^2) of the square spun at 4 rad/s, and its model."""
    pm, d = settled(SQUARE, **settings)
    od = pm.obj_dof
    d.qvel[od + 2] = 4.0
    h = pm.model.opt.timestep
    w = [4.0]
    for _ in range(round(0.05 / h)):
        mujoco.mj_step(pm.model, d)
        w.append(d.qvel[od + 2])
    w = np.array(w)
    t = np.arange(len(w)) * h
    sel = (w > 0.5) & (t > 0.003)
    return -np.polyfit(t[sel], w[sel], 1)[0], pm


def test_spinning_square_feels_the_closed_form_torque_and_converges_in_n():
    """alpha = mu g a (sqrt 2 + asinh 1)/6 / (a^2/6); error shrinks with N for "feet".

    Measured |alpha/exact - 1|: 3.7 % (N = 16), 0.8 % (64), 0.25 % (256); the engine is
    within 0.5 % of the same points' discrete torque, the rest is the quadrature.
    """
    a = SQUARE_SIDE
    exact = MU * G * a * (math.sqrt(2) + math.asinh(1)) / 6 / (a * a / 6)
    errors = []
    for n in (16, 64, 256):
        alpha, pm = spin_deceleration(support_points=n)
        discrete = MU * G * (pm.weights @ np.linalg.norm(pm.points, axis=1)) / SQUARE.gyration_sq
        assert alpha == pytest.approx(discrete, rel=0.01)
        errors.append(abs(alpha / exact - 1))
    assert errors[0] > errors[1] > errors[2]
    assert errors[0] < 0.05 and errors[2] < 0.006


def test_naive_spheres_recipe_overestimates_the_spin_torque():
    """Spheres rigid on one body: the solver loads the fast outer spheres, torque +55 %."""
    alpha, pm = spin_deceleration(support="spheres", support_points=64)
    discrete = MU * G * (pm.weights @ np.linalg.norm(pm.points, axis=1)) / SQUARE.gyration_sq
    assert alpha / discrete > 1.3


def mean_foot_loads(support: str, duration: float) -> np.ndarray:
    """Time-averaged support loads / (m g w_i) with the square held spinning at 2 rad/s."""
    pm, d = settled(SQUARE, support_points=64, support=support)
    od = pm.obj_dof
    steps = round(duration / pm.model.opt.timestep)
    total = np.zeros(pm.n_support)
    for _ in range(steps):
        d.qvel[od : od + 3] = (0.0, 0.0, 2.0)
        mujoco.mj_step(pm.model, d)
        total += mb.support_normal_forces(pm, d)
    return total / steps / (MASS * G * pm.weights)


def test_feet_carry_their_own_weight_on_average():
    """Each foot's mean load is its weight: measured within 0.4 % over 0.5 s of spinning."""
    load = mean_foot_loads("feet", 0.5)
    assert np.all(np.abs(load - 1) < 0.02)
    # the rigid spheres do not: some carry nothing, some several times their share
    naive = mean_foot_loads("spheres", 0.2)
    assert naive.min() < 0.5 and naive.max() > 2


# ---------------------------------------------------------------------------------------
# The model as built
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("support", ["feet", "spheres"])
def test_model_has_the_objects_mass_and_inertia(support):
    obj = make_object(pushpose.load_scenario(TRIANGLE).object)
    pm = mb.build_model(obj, {"support": support, "support_points": 64}, mass=MASS, finger=0.01)
    d = mujoco.MjData(pm.model)
    mujoco.mj_forward(pm.model, d)
    M = np.zeros((pm.model.nv, pm.model.nv))
    mujoco.mj_fullM(pm.model, d, M)
    o = pm.obj_dof
    assert M[o, o] == pytest.approx(MASS, rel=2e-6)
    assert M[o + 1, o + 1] == pytest.approx(MASS, rel=2e-6)
    assert M[o + 2, o + 2] == pytest.approx(MASS * obj.gyration_sq, rel=1e-9)
    assert abs(M[o, o + 2]) < 1e-15 and abs(M[o + 1, o + 2]) < 1e-15  # origin at the centroid
    if support == "feet":
        masses = pm.model.body_mass[pm.model.geom_bodyid[pm.foot_geoms]]
        assert np.allclose(masses, MASS * pm.weights)
        assert len(pm.foot_qpos) == pm.n_support
    assert pm.model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC


@pytest.mark.parametrize("contact_mu, condim", [(0.0, 1), (0.4, 3)])
def test_finger_contact_condim_and_friction(contact_mu, condim):
    pm = mb.build_model(SQUARE, {}, finger=0.01, contact_mu=contact_mu)
    m = pm.model
    for g in (pm.wall_geom, pm.finger_geom):  # a contact takes the larger of the two
        assert m.geom_condim[g] == condim
        assert m.geom_friction[g][0] == contact_mu
        assert m.geom_margin[g] == 0.0
    # support contacts: explicit floor-sphere pairs; the finger contact: one more pair
    assert m.npair == pm.n_support + 1 and pm.finger_pair == pm.n_support
    sup = slice(0, pm.n_support)
    assert np.all(m.pair_dim[sup] == 3) and np.allclose(m.pair_friction[sup, 0], 0.3)
    k = pm.finger_pair
    assert {int(m.pair_geom1[k]), int(m.pair_geom2[k])} == {pm.wall_geom, pm.finger_geom}
    assert m.pair_dim[k] == condim and m.pair_margin[k] == 0.0
    assert np.allclose(m.pair_friction[k], [contact_mu, contact_mu, 0.0, 0.0, 0.0])
    assert np.allclose(m.pair_solref[k], [0.005, 1.0])
    assert np.allclose(m.pair_solreffriction[k], [0.005, 1.0])  # the sticking zone's


def test_frictionless_plane_gives_frictionless_support_pairs():
    pm = mb.build_model(SQUARE, {"support_points": 16}, plane_mu=0.0)
    assert np.all(pm.model.pair_dim == 1) and np.all(pm.model.pair_friction[:, 0] == 0.0)


def test_only_floor_spheres_and_finger_walls_touch():
    sc = triangle(0.05)
    obj, finger = make_object(sc.object), make_finger(sc.finger)
    pm = mb.build_model(obj, {"support_points": 64}, mass=MASS, plane_mu=MU, g=G, finger=finger)
    d = mujoco.MjData(pm.model)
    d.qpos[pm.obj_qpos : pm.obj_qpos + 3] = initial_pose(finger, obj, 0.05, math.radians(90))
    d.qpos[pm.finger_qpos + 1] = 0.001  # finger 1 mm into the object
    mb.settle(pm, d, 0.02)
    pairs = {tuple(sorted(map(int, g))) for g in d.contact.geom[: d.ncon]}
    allowed = {tuple(sorted((pm.floor_geom, int(f)))) for f in pm.foot_geoms}
    allowed.add(tuple(sorted((pm.wall_geom, pm.finger_geom))))
    assert pairs <= allowed
    assert tuple(sorted((pm.wall_geom, pm.finger_geom))) in pairs
    assert len(pairs) > 10
    # and by the collision filter no other pair of geoms can ever collide
    m = pm.model
    bits = [(int(m.geom_contype[i]), int(m.geom_conaffinity[i])) for i in range(m.ngeom)]
    filtered = {
        (i, j)
        for i in range(m.ngeom)
        for j in range(i + 1, m.ngeom)
        if (bits[i][0] & bits[j][1]) or (bits[j][0] & bits[i][1])
    }
    assert filtered == {tuple(sorted((pm.wall_geom, pm.finger_geom)))}


# ---------------------------------------------------------------------------------------
# Friction at the finger contact (contact.mu > 0)
# ---------------------------------------------------------------------------------------

FINGER_FRICTION = ROOT / "scenarios" / "figure5-triangle-finger-friction.toml"


def finger_friction(s0: float) -> pushpose.Scenario:
    return pushpose.load_scenario(FINGER_FRICTION).replace_value("start.s0", s0)


@pytest.mark.parametrize("s0", [0.08, 0.2])
def test_finger_friction_push_agrees_with_the_analytic_model(s0):
    """mu_c = 0.213 on the Figure 5 triangle (s0 not sensitive): contact kept on every row
    the analytic model has it, u within the issue's 0.5 deg, stick and slide where it has
    them, the tangential force along the same finger tangent."""
    sc = finger_friction(s0)
    ref = pushpose.simulate(sc, "analytic")
    tr = mb.MujocoSimulator().run(sc)  # the reference contact check is on: no lost object
    assert np.all(tr.contact[ref.contact != "none"] != "none")
    assert np.all(tr.contact != "none")  # the analytic model keeps contact throughout
    du = np.abs(tr.u - ref.u)
    assert du.max() <= 0.5 and du.max() < 0.25  # measured 0.10 (s0 = 0.08) and 0.14 (0.2)
    assert abs(tr.pose[-1, 2] - ref.pose[-1, 2]) <= 0.5
    assert math.hypot(*(tr.pose[-1, :2] - ref.pose[-1, :2])) <= 0.002
    fa, fm = ref.extra["finger_contact"], tr.extra["finger_contact"]
    kinds = [e.kind for e in ref.events]
    assert kinds == ["slide_to_stick", "stick_to_slide"]
    t_switch = np.array([e.t for e in ref.events])
    away = np.min(np.abs(ref.t[:, None] - t_switch[None, :]), axis=1) > 0.02
    away[0] = False  # the engine's initial row has no force yet
    assert np.mean(fm[away] == fa[away]) >= 0.95  # measured 0.99 for both
    stick = away & (fa == "stick")
    assert stick.sum() >= 10 and np.mean(fm[stick] == "stick") >= 0.9
    # the force: on the cone while sliding, inside it while sticking, the same sign
    fn, ft = tr.normal_force, tr.extra["tangential_force"]
    pressed = fn > 0
    slide = pressed & (fm == "slide")
    assert np.allclose(np.abs(ft[slide]), 0.213 * fn[slide], rtol=2e-3)
    assert np.all(np.abs(ft[pressed & (fm == "stick")]) < 0.213 * fn[pressed & (fm == "stick")])
    big = pressed & (np.abs(ref.extra["tangential_force"]) > 0.02)
    assert big.sum() > 30 and np.mean(np.sign(ft[big]) == np.sign(ref.extra["tangential_force"][big])) >= 0.95


def test_finger_friction_with_one_stiff_time_constant_loses_the_object():
    """The root cause of the old failure: with the friction rows' 5 ms throughout, a fast-
    sliding contact is pushed apart (MuJoCo's soft cone turns slip into separation, about
    mu_c b v_slip with b = 2/tau), chatters and is lost for whole output rows."""
    sim = mb.MujocoSimulator(contact_slide_friction_solref=0.0)
    with pytest.raises(BackendError) as info:
        sim.run(finger_friction(0.08))
    assert info.value.kind == "lost_contact" and info.value.t > 0.6  # late: fast slip


def test_frictionless_pushes_report_no_friction_columns(triangle_run):
    _sc, tr = triangle_run
    assert dict(tr.extra) == {}


# ---------------------------------------------------------------------------------------
# Failures, losses of contact, the output grid
# ---------------------------------------------------------------------------------------


def test_penetration_beyond_the_bound_raises():
    sim = mb.MujocoSimulator(max_penetration=1e-9, support_points=16)
    with pytest.raises(BackendError) as info:
        sim.run(triangle(0.05))
    assert info.value.kind == "penetration"
    assert 0 <= info.value.t < 0.1


def test_health_check_flags_nan_and_runaway_states():
    pm, d = settled(SQUARE, support_points=16)
    mb.check_health(pm, d, 0.0, speed_limit=1.0)  # a settled model is healthy
    d.qvel[pm.obj_dof] = 5.0
    with pytest.raises(BackendError) as info:
        mb.check_health(pm, d, 0.1, speed_limit=1.0)
    assert info.value.kind == "unstable" and info.value.t == 0.1
    d.qvel[pm.obj_dof] = np.nan
    with pytest.raises(BackendError) as info:
        mb.check_health(pm, d, 0.2, speed_limit=1.0)
    assert info.value.kind == "nan"
    # a NaN stepped through MuJoCo stays visible (auto-reset is off) and is caught too
    pm, d = settled(SQUARE, support_points=16)
    d.qvel[pm.obj_dof] = np.inf
    mujoco.mj_step(pm.model, d)
    with pytest.raises(BackendError) as info:
        mb.check_health(pm, d, 0.3, speed_limit=1.0)
    assert info.value.kind == "nan"


def test_contact_watch_fails_only_on_missed_overlapping_contact():
    watch = mb.ContactWatch(limit=3, tolerance=1e-5)
    for k in range(10):  # a real separation: no contact, a growing gap
        watch.update(k * 1e-3, False, 1e-4 * k)
    for k in range(10):  # a momentary parting within the gap tolerance
        watch.update(k * 1e-3, k % 4 == 0, -5e-6)
    for k in range(3):  # overlap without contact, but not for long
        watch.update(k * 1e-3, False, -1e-3)
    watch.update(0.0, True, 0.0)
    with pytest.raises(BackendError) as info:
        for k in range(4):
            watch.update(0.5 + k * 1e-3, False, -1e-3)
    assert info.value.kind == "lost_contact" and info.value.t == pytest.approx(0.503)


def test_disc_slipping_past_a_vertex_is_reported_not_raised():
    """s0 = 2 mm: the disc reaches vertex 0, rolls round it and slips past at t = 0.95 s."""
    tr = mb.MujocoSimulator(support_points=64).run(triangle(0.002))
    kinds = [e.kind for e in tr.events]
    assert kinds == ["edge_to_vertex", "contact_lost"]
    lost = tr.contact == "none"
    assert lost[-1] and not lost[:80].any()
    assert np.all(np.isnan(tr.u[lost])) and np.all(np.isnan(tr.s[lost]))
    assert np.all(tr.normal_force[lost] == 0)
    vertex = tr.contact == "vertex"
    assert vertex.any()
    obj = make_object(triangle().object)
    assert np.all(np.minimum(tr.s[vertex], obj.perimeter - tr.s[vertex]) < 1e-4)
    # the last contact is at the disc's side: u has swept from 90 deg to almost 0
    assert 0 < np.nanmin(tr.u) < 10


def test_output_grid_ends_at_the_duration():
    text = TRIANGLE.read_text().split("[sweep]")[0]
    data = tomllib.loads(text)
    data["motion"]["duration"] = 0.1
    data["output"]["dt"] = 0.03
    sc = pushpose.parse_scenario(data)
    tr = mb.MujocoSimulator(support_points=16).run(sc)
    assert np.allclose(tr.t, [0.0, 0.03, 0.06, 0.09, 0.1])
    motion = FingerMotion.from_segments(sc.motion)
    assert np.max(np.abs(tr.finger - motion.position(tr.t))) < 1e-9
    assert tr.meta["dt_min_s"] <= 1e-3 * (1 + 1e-9)
    # 100 push steps of 1 ms after the settling's 50 (settle_time 0.05 s at the model's 1 ms)
    assert (tr.meta["steps"], tr.meta["settle_steps"]) == (150, 50)
