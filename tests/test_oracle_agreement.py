"""The reduced-coordinate oracle (tests/oracle.py): its own checks, then agreement with the
analytic backend (the paper's maximal-coordinate equations).

The first group validates the oracle on its own (energy, constraints, symmetry, Gauss's
principle at rest, exact derivatives), so it runs whatever the state of the backend. The
second compares ``pushpose.simulate(scenario, "analytic")`` with the oracle over 1 s pushes
for every finger-object pair; it skips only while ``pushpose.analytic.backend`` does not
exist or the backend raises NotImplementedError.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import oracle  # tests/oracle.py (tests/ is on sys.path, as for conftest)
import pytest

import pushpose
from pushpose.errors import BackendUnavailable
from pushpose.geometry import (
    EllipseShape,
    PolygonShape,
    make_finger,
    make_object,
    rot,
    validate_geometry,
)
from pushpose.scenario import FingerSpec, MotionSegment

SCEN = Path(__file__).resolve().parents[1] / "scenarios"


def load(name: str):
    sc = pushpose.load_scenario(SCEN / f"{name}.toml")
    return dataclasses.replace(sc, sweep=None)


def variant(sc, *, s0=None, u0=None, mu=None, finger=None, acc=None, name=None):
    """A validated copy of ``sc`` with a few fields changed."""
    if s0 is not None:
        sc = sc.replace_value("start.s0", float(s0))
    if u0 is not None:
        sc = sc.replace_value("start.u0", float(u0))
    if mu is not None:
        sc = sc.replace_value("plane.mu", float(mu))
    if finger is not None:
        sc = dataclasses.replace(sc, finger=finger)
    if acc is not None:
        sc = dataclasses.replace(sc, motion=(MotionSegment(1.0, tuple(map(float, acc))),))
    if name is not None:
        sc = dataclasses.replace(sc, name=name)
    validate_geometry(sc)
    return sc


ELLIPSE_FINGER = FingerSpec(shape="ellipse", semi_axes=(0.02, 0.01), angle=20.0)

# A push of the Figure 5 triangle whose contact slides off edge 2 onto vertex 0 and over it
# onto edge 0, found by a search with the oracle. With the bundled straight push (0, 0.2)
# the contact never gets over a vertex of this triangle: the contact force turns the object
# the wrong way and the finger slides off round the corner (contact lost, often at once).
# The finger therefore pushes up, then swerves left and down round the vertex.
EVE = {
    "s0": 0.3369,  # 2 mm before vertex 0 (at s = perimeter = 0.33890)
    "u0": 90.0,
    "segments": ((0.6, (0.0, 0.5)), (0.4, (-1.0, -2.0))),
    "events": [
        ("edge_to_vertex", "edge 2 -> vertex 0", 0.62237),
        ("vertex_to_edge", "vertex 0 -> edge 0", 0.75901),
    ],
}


def eve_scenario():
    sc = variant(load("figure5-triangle"), s0=EVE["s0"], u0=EVE["u0"], name="triangle-over-vertex")
    sc = dataclasses.replace(sc, motion=tuple(MotionSegment(d, a) for d, a in EVE["segments"]))
    validate_geometry(sc)
    return sc


def pair_scenarios() -> dict[str, object]:
    """Every finger-object pair the project needs, with a few starts each."""
    tri = load("figure5-triangle")
    hexa = load("hexagon")
    out = {}
    for s0 in (0.02, 0.05, 0.1, 0.16, 0.2, 0.3):
        out[f"disc-triangle-s{s0}"] = variant(tri, s0=s0)
    out["disc-triangle-frictionless"] = load("frictionless-triangle")
    out["disc-hexagon"] = hexa
    for s0 in (0.05, 0.3):
        out[f"ellipse-triangle-s{s0}"] = variant(tri, s0=s0, finger=ELLIPSE_FINGER)
    out["ellipse-hexagon"] = variant(hexa, finger=ELLIPSE_FINGER)
    # edge 0 -> vertex 1 at 0.80 s, then the finger slides off the corner (lost at 0.84 s)
    out["ellipse-triangle-vertex"] = variant(tri, s0=0.116, finger=ELLIPSE_FINGER)
    de, ee, le = load("disc-ellipse"), load("ellipse-ellipse"), load("line-ellipse")
    out["disc-ellipse"] = de
    out["disc-ellipse-s0.05"] = variant(de, s0=0.05, u0=100.0)
    out["ellipse-ellipse"] = ee
    out["ellipse-ellipse-angle"] = variant(
        ee, s0=0.17, finger=FingerSpec(shape="ellipse", semi_axes=(0.02, 0.01), angle=-15.0)
    )
    out["line-ellipse"] = le
    out["line-ellipse-offaxis"] = variant(le, s0=0.16, u0=-0.02)
    return out


def degenerate_scenarios() -> dict[str, object]:
    """Starts whose contact normal passes through the centroid of a symmetric shape."""
    hexa = load("hexagon")
    obj = make_object(hexa.object)
    mid = float(0.5 * (obj.S[4] + obj.S[5]))  # bottom edge, normal (0, -1)
    out = {"hexagon-mid-edge": variant(hexa, s0=mid)}
    for name in ("disc-ellipse", "ellipse-ellipse", "line-ellipse"):
        sc = load(name)
        p = make_object(sc.object).perimeter
        out[f"{name}-bottom"] = variant(sc, s0=0.75 * p, u0=0.0 if name == "line-ellipse" else 90.0)
    return out


GRID = np.linspace(0.0, 1.0, 101)

#: oracle pushes already computed in this module, by (scenario repr, sample times): several
#: tests judge the same push (energy balance, constraints, symmetry, agreement with the
#: backend), so each is integrated once; the repr holds every field of the scenario
_ORACLE_PUSHES: dict[tuple[str, bytes], dict] = {}


def oracle_push(sc, times) -> dict:
    """``oracle.oracle_push(sc, times)``, computed once per scenario and times in this module.
    Its arrays are made read-only, so no test can change what another one judges."""
    times = np.asarray(times, dtype=float)
    key = (repr(sc), times.tobytes())
    if key not in _ORACLE_PUSHES:
        r = oracle.oracle_push(sc, times)
        for v in r.values():
            if isinstance(v, np.ndarray):
                v.flags.writeable = False
        _ORACLE_PUSHES[key] = r
    return _ORACLE_PUSHES[key]


def cross(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def wrap_deg(d):
    return (np.asarray(d) + 180.0) % 360.0 - 180.0


# =======================================================================================
# The oracle on its own
# =======================================================================================


def _charts_for(sc):
    """The oracle's initial chart and, for a polygon, a vertex chart, for derivative checks."""
    sysm = oracle.OracleSystem(sc)
    charts = [(sysm.chart0, 0.02 if isinstance(sysm.obj, PolygonShape) else 0.7)]
    if isinstance(sysm.obj, PolygonShape):
        charts.append((oracle.VertexChart(sysm.obj, sysm.fg, 1), 1.2))
    return charts


def _derivative_errors(chart, xi, th=0.4, thd=0.9, xid=-0.35):
    """(|A - A_fd|, |h - h_fd|, scale): Taylor arithmetic against Richardson-extrapolated
    central differences (O(e^4) truncation) of the chart map G."""
    _, A, h = chart.kinematics(th, xi, thd, xid)
    e = 1e-4

    def d1(f):
        return (8 * (f(e) - f(-e)) - (f(2 * e) - f(-2 * e))) / (12 * e)

    Afd = np.stack([d1(lambda a: chart.G0(th + a, xi)), d1(lambda a: chart.G0(th, xi + a))], axis=1)

    def g(a):
        return chart.G0(th + a * thd, xi + a * xid)

    hfd = (-g(2 * e) + 16 * g(e) - 30 * g(0.0) + 16 * g(-e) - g(-2 * e)) / (12 * e * e)
    return np.abs(A - Afd).max(), np.abs(h - hfd).max(), max(np.abs(A).max(), np.abs(h).max())


@pytest.mark.parametrize(
    "name",
    [
        "disc-triangle-s0.05",
        "ellipse-triangle-s0.05",
        "disc-ellipse",
        "ellipse-ellipse-angle",
        "line-ellipse",
    ],
)
def test_chart_derivatives_are_exact(name):
    """A and h from the Taylor arithmetic match finite differences of the chart map G."""
    sc = pair_scenarios()[name]
    for chart, xi in _charts_for(sc):
        ea, eh, scale = _derivative_errors(chart, xi)
        assert ea < 1e-9 * scale
        assert eh < 1e-6 * scale


def _frictionless_cases():
    cases = {
        k: variant(v, mu=0.0)
        for k, v in pair_scenarios().items()
        if k
        in (
            "disc-triangle-s0.2",
            "ellipse-hexagon",
            "disc-ellipse",
            "ellipse-ellipse-angle",
            "line-ellipse-offaxis",
        )
    }
    cases["disc-triangle-frictionless"] = load("frictionless-triangle")
    return cases


@pytest.mark.parametrize("name", list(_frictionless_cases()))
def test_frictionless_kinetic_energy_equals_finger_work(name):
    """mu = 0: 1/2 (|xdot|^2 + eta^2 thetadot^2) = int lambda n . v_f dt (per unit mass)."""
    sc = _frictionless_cases()[name]
    r = oracle_push(sc, GRID)
    ok = np.isfinite(r["kinetic"])
    ke, work = r["kinetic"][ok], r["work"][ok]
    assert ke[-1] > 1e-4  # it really moved
    assert np.max(np.abs(ke - work)) < 1e-8 * np.max(ke)
    assert np.all(r["dissipation"][ok] == 0.0)


@pytest.mark.parametrize(
    "name",
    [
        "disc-triangle-s0.1",
        "ellipse-triangle-s0.3",
        "disc-ellipse",
        "ellipse-ellipse",
        "line-ellipse-offaxis",
    ],
)
def test_energy_balance_with_support_friction(name):
    """With friction: kinetic energy = finger work - int (mu g / A) int |v_p| dA dt."""
    sc = pair_scenarios()[name]
    r = oracle_push(sc, GRID)
    ok = np.isfinite(r["kinetic"])
    ke, work, diss = r["kinetic"][ok], r["work"][ok], r["dissipation"][ok]
    assert diss[-1] > 0.5 * work[-1]  # friction matters here
    assert np.max(np.abs(ke - (work - diss))) < 1e-8 * np.max(work)


def constraint_residuals(sc, r):
    """Max contact-point gap (m) and normal mismatch over the samples, from the geometry
    module (pushpose.geometry), not the oracle's charts."""
    obj, finger = make_object(sc.object), make_finger(sc.finger)
    gap, nerr = 0.0, 0.0
    for i, mode in enumerate(r["mode"]):
        if mode == "none":
            continue
        u = float(finger.u_internal(r["u"][i]))
        R = rot(math.radians(r["theta"][i]))
        pf = r["finger"][i] + finger.point(u)
        x = np.array([r["x"][i], r["y"][i]])
        if mode == "vertex":
            k = int(np.argmin(np.abs(obj.S[:-1] - r["s"][i])))
            pb = x + R @ obj.vertices[k]
            # the finger normal, seen from the body, lies in the vertex's normal cone
            nb = -R.T @ finger.normal(u)
            n = len(obj.vertices)
            assert cross(obj.normals[(k - 1) % n], nb) >= -1e-12
            assert cross(nb, obj.normals[k]) >= -1e-12
        else:
            pb = x + R @ obj.point(r["s"][i])
            nerr = max(nerr, float(np.linalg.norm(finger.normal(u) + R @ obj.normal(r["s"][i]))))
        gap = max(gap, float(np.linalg.norm(pf - pb)))
    return gap, nerr


@pytest.mark.parametrize(
    "name",
    [
        "disc-triangle-s0.3",
        "ellipse-hexagon",
        "ellipse-triangle-vertex",
        "disc-ellipse",
        "ellipse-ellipse-angle",
        "line-ellipse-offaxis",
    ],
)
def test_constraints_hold_along_the_push(name):
    sc = pair_scenarios()[name]
    r = oracle_push(sc, GRID)
    gap, nerr = constraint_residuals(sc, r)
    assert gap < 1e-10
    assert nerr < 1e-10


@pytest.mark.parametrize("name", list(degenerate_scenarios()))
def test_push_through_centroid_of_symmetric_shape_is_pure_translation(name):
    sc = degenerate_scenarios()[name]
    r = oracle_push(sc, GRID)
    _, wd0 = oracle.oracle_initial_accelerations(sc)
    assert abs(wd0) < 1e-12
    assert np.all(np.isfinite(r["theta"]))
    assert np.max(np.abs(r["theta"] - r["theta"][0])) < 1e-9  # deg
    assert np.max(np.abs(r["x"] - r["x"][0])) < 1e-12  # no sideways drift (push along y)
    u = np.asarray(r["u"])
    assert np.max(np.abs(u - u[0])) < (1e-12 if sc.finger.shape == "line" else 1e-9)
    assert r["events"] == []


def _rest_residuals(sc):
    """Residuals of the dynamics at rest for the Gauss minimiser: reduced equations, and
    Newton-Euler in maximal coordinates (contact force along the normal, torque balance)."""
    sysm = oracle.OracleSystem(sc)
    z = sysm.initial_qdd()
    th, xi = sysm.pose0[2], sysm.xi0
    chart = sysm.chart0
    _, A, _ = chart.kinematics(th, xi, 0.0, 0.0)
    af = sysm.motion.acc[0]
    acc = af + A @ z
    F, tau, _ = sysm.friction(th, acc, float(z[0]))  # friction opposes the acceleration field
    M = A.T @ A
    M[0, 0] += sysm.eta2
    red = M @ z - (A.T @ (F - af) + np.array([tau, 0.0]))
    scale = float(np.linalg.norm(A.T @ af)) + sysm.k_fric * sysm.obj.area * 1e-3
    # maximal coordinates: xddot - F = lambda n_f; eta^2 omegadot - tau = r_c x (lambda n_f)
    nf = chart.finger_normal(th, xi)
    f_c = acc - F
    lam = float(nf @ f_c)
    contact = sysm.fg.finger.point(chart.u(th, xi)) - chart.G0(th, xi)  # contact - centroid
    ne = np.array([cross(nf, f_c), sysm.eta2 * z[0] - tau - cross(contact, lam * nf)])
    return red, ne, scale, lam, float(np.linalg.norm(af))


@pytest.mark.parametrize(
    "name",
    [
        "disc-triangle-s0.05",
        "disc-triangle-s0.16",
        "ellipse-triangle-s0.3",
        "disc-ellipse",
        "ellipse-ellipse",
        "line-ellipse-offaxis",
        "disc-hexagon",
    ],
)
def test_gauss_initial_accelerations_satisfy_dynamics_at_rest(name):
    sc = pair_scenarios()[name]
    red, ne, scale, lam, amag = _rest_residuals(sc)
    assert np.max(np.abs(red)) < 1e-10 * scale
    assert lam > 0
    assert np.max(np.abs(ne)) < 1e-9 * max(amag, lam)


def test_gauss_start_near_degenerate():
    """Starts 1e-5 m either side of the symmetric point: friction dwarfs the turning push;
    the minimiser still satisfies the dynamics, and the two turn opposite ways."""
    base = degenerate_scenarios()["hexagon-mid-edge"]
    turns = []
    for sign in (1, -1):
        sc = variant(base, s0=base.start.s0 + sign * 1e-5)
        red, ne, scale, lam, amag = _rest_residuals(sc)
        assert np.max(np.abs(red)) < 1e-10 * scale
        assert np.max(np.abs(ne)) < 1e-9 * max(amag, lam)
        turns.append(oracle.oracle_initial_accelerations(sc)[1])
    assert turns[0] * turns[1] < 0


def test_friction_integrals_match_brute_force_area_rule():
    """The shared friction integrals against the oracle's plain area quadrature."""
    from pushpose.analytic.friction import friction_integrals

    shapes = [make_object(load("figure5-triangle").object), EllipseShape(a=0.05, b=0.03)]
    rng = np.random.default_rng(7)
    for shape in shapes:
        for vb, om in [
            ((0.1, 0.02), 0.0),
            ((0.0, 0.0), 1.0),
            ((0.03, -0.01), 0.4),
            ((0.05, 0.1), -0.2),
            (tuple(rng.normal(size=2) * 0.05), 3.0),
        ]:
            f1, t1, p1 = friction_integrals(shape, np.array(vb), om)
            f2, t2, p2 = oracle.brute_force_friction_integrals(shape, np.array(vb), om, n=48)
            a = shape.area
            r = math.sqrt(a)
            assert np.max(np.abs(f1 - f2)) < 2e-5 * a
            assert abs(t1 - t2) < 2e-5 * a * r
            sp = math.hypot(*vb) + abs(om) * r
            assert abs(p1 - p2) < 2e-5 * a * sp


def test_oracle_slides_over_a_vertex():
    """The edge -> vertex -> edge push: both switches, where the search found them, with the
    state mapped continuously and the constraints holding in every mode."""
    sc = eve_scenario()
    r = oracle.oracle_push(sc, np.linspace(0.0, 1.0, 401))
    got = [(k, d) for _, k, d in r["event_details"]]
    assert got == [(k, d) for k, d, _ in EVE["events"]]
    for (t, _, _), (_, _, t_ref) in zip(r["event_details"], EVE["events"], strict=True):
        assert abs(t - t_ref) < 1e-4
    assert set(r["mode"]) == {"edge", "vertex"}
    run = r["run"]
    assert len(run.switch_residuals) == 2
    for dx, dv in run.switch_residuals:
        assert dx < 1e-12 and dv < 1e-10
    gap, nerr = constraint_residuals(sc, r)
    assert gap < 1e-10 and nerr < 1e-10
    assert np.nanmin(r["lam"]) > 0
    ke, work, diss = r["kinetic"], r["work"], r["dissipation"]
    assert np.max(np.abs(ke - (work - diss))) < 1e-8 * np.max(work)


# =======================================================================================
# Agreement with the analytic backend
# =======================================================================================

CONTACT_KINDS = ("edge_to_vertex", "vertex_to_edge", "contact_lost")
TOL_DEG = 1e-6


def analytic(sc):
    """The analytic backend's push of ``sc``; skips only while the backend does not exist."""
    try:
        pushpose.get_backend("analytic")
    except BackendUnavailable as exc:
        cause = exc.__cause__
        if isinstance(cause, ModuleNotFoundError) and (cause.name or "").startswith("pushpose.analytic"):
            pytest.skip(f"analytic backend not there yet: {cause}")
        raise
    try:
        return pushpose.simulate(sc, "analytic", rtol=1e-12, atol=1e-14)
    except NotImplementedError as exc:
        pytest.skip(f"analytic backend not implemented yet: {exc}")


def agreement(sc):
    """Run both; return the backend trajectory, the oracle dict and the differences."""
    traj = analytic(sc)
    r = oracle_push(sc, traj.t)
    line = sc.finger.shape == "line"
    du = traj.u - r["u"]
    du = du if line else wrap_deg(du)
    per = make_object(sc.object).perimeter
    ds = (traj.s - r["s"] + per / 2) % per - per / 2
    diff = {
        "u": du,
        "theta": traj.pose[:, 2] - r["theta"],
        "pos": np.linalg.norm(traj.pose[:, :2] - np.c_[r["x"], r["y"]], axis=1),
        "s": ds,
    }
    return traj, r, diff


def assert_agree(sc, traj, r, diff):
    # contact modes sample by sample, and the same contact events at the same times
    assert list(traj.contact) == list(r["mode"])
    ev_a = [(e.t, e.kind) for e in traj.events if e.kind in CONTACT_KINDS]
    ev_o = [(t, k) for t, k in r["events"] if k in CONTACT_KINDS]
    assert [k for _, k in ev_a] == [k for _, k in ev_o]
    for (ta, _), (to, _) in zip(ev_a, ev_o, strict=True):
        assert abs(ta - to) < 1e-6
    on = np.array([m != "none" for m in r["mode"]])
    assert on.sum() >= 2
    assert np.all(np.isfinite(diff["u"][on])) and np.all(np.isfinite(diff["theta"][on]))
    assert np.max(np.abs(diff["u"][on])) < TOL_DEG * (1.0 if sc.finger.shape != "line" else 1e-2)
    assert np.max(np.abs(diff["theta"][on])) < TOL_DEG
    assert np.max(diff["pos"][on]) < 1e-8
    assert np.max(np.abs(diff["s"][on])) < 1e-8


@pytest.mark.parametrize("name", list(pair_scenarios()))
def test_oracle_agrees_with_analytic_backend(name):
    sc = pair_scenarios()[name]
    traj, r, diff = agreement(sc)
    assert_agree(sc, traj, r, diff)


@pytest.mark.parametrize("name", list(degenerate_scenarios()))
def test_degenerate_start_agrees_and_stays_translation(name):
    sc = degenerate_scenarios()[name]
    traj, r, diff = agreement(sc)
    assert_agree(sc, traj, r, diff)
    th = traj.pose[:, 2]
    assert np.max(np.abs(th - th[0])) < 1e-9
    assert np.max(np.abs(traj.pose[:, 0] - traj.pose[0, 0])) < 1e-12


def test_normal_force_agrees(name="disc-triangle-s0.1"):
    """Backend normal force (N) = m * lambda of the oracle."""
    sc = pair_scenarios()[name]
    traj, r, _ = agreement(sc)
    on = np.array([m != "none" for m in r["mode"]])
    nf = r["lam"][on] * sc.object.mass
    assert np.max(np.abs(traj.normal_force[on] - nf)) < 1e-8 * np.max(np.abs(nf))


def test_edge_vertex_edge_push_agrees():
    sc = eve_scenario()
    traj, r, diff = agreement(sc)
    assert [k for _, k in r["events"]] == [k for k, _, _ in EVE["events"]]
    assert_agree(sc, traj, r, diff)


def test_contact_lost_at_a_vertex_agrees():
    """Figure 5 triangle at s0 = 2 mm: the finger slides off edge 0 onto vertex 0 and then
    past the corner, losing contact; both report the same events and agree until then."""
    sc = variant(load("figure5-triangle"), s0=0.002)
    traj, r, diff = agreement(sc)
    assert [k for _, k in r["events"]] == ["edge_to_vertex", "contact_lost"]
    assert_agree(sc, traj, r, diff)
