"""The PyBullet backend: support quadrature, support friction against Coulomb's law of the
same points, agreement with the analytic model, isolation between pushes, availability
without the extra.

Oracles: the second moment of a polygon (closed form) for the Gauss feet; the Coulomb
friction wrench of the same support points for a given twist (a direct sum); the analytic
backend for a push.
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from itertools import pairwise

import numpy as np
import pytest

pb = pytest.importorskip("pybullet")

from conftest import SCENARIOS, on_support_points  # noqa: E402

from pushpose.conformance import check_backend  # noqa: E402
from pushpose.engines.bullet import SETTINGS, BulletSimulator, build_world, gauss_support  # noqa: E402
from pushpose.engines.bullet.stepping import PushRun  # noqa: E402
from pushpose.engines.bullet.support import bullet_support, polar_support, radon_support  # noqa: E402
from pushpose.errors import ScenarioError  # noqa: E402
from pushpose.geometry import DiscFinger, EllipseShape, PolygonShape  # noqa: E402
from pushpose.registry import make_backend  # noqa: E402
from pushpose.scenario import load_scenario  # noqa: E402

TRI = PolygonShape.from_listed(np.array([[0.0, 0.0], [0.12, 0.0], [0.04, 0.09]]))
HEX = PolygonShape.from_listed(
    np.array([[math.cos(a), math.sin(a)] for a in np.linspace(0, 2 * math.pi, 6, endpoint=False)]) * 0.05
)
MU, G, M = 0.3, 9.81, 0.1


def _settings(**over):
    st = {s.name: s.default for s in SETTINGS}
    st.update(over)
    return st


def _fig5(s0: float):
    sc = load_scenario(SCENARIOS / "figure5-triangle.toml")
    return dataclasses.replace(sc, start=dataclasses.replace(sc.start, s0=s0), sweep=None)


@pytest.mark.parametrize("shape", [TRI, HEX])
@pytest.mark.parametrize("n", [9, 36])
def test_gauss_feet_integrate_the_second_moment_exactly(shape, n):
    # the 3-point Gauss rule is exact for quadratics: sum w |p|^2 is the shape's eta^2
    pts, w = gauss_support(shape, n)
    assert len(w) <= max(n, 3 * len(shape.vertices))
    assert w.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.allclose(w @ pts, 0.0, atol=1e-15)
    assert w @ (pts * pts).sum(1) == pytest.approx(shape.gyration_sq, rel=1e-12)


def _poly(pts, w, i, j):
    return float(w @ (pts[:, 0] ** i * pts[:, 1] ** j))


@pytest.mark.parametrize("shape", [TRI, HEX])
def test_radon_feet_are_exact_to_degree_five(shape):
    # a rule exact to degree 5 gives every subdivision the same moments up to degree 5
    # (the finer rule as the oracle), the second moment is the closed-form eta^2, and a
    # degree-6 moment differs between subdivisions (the check can fail)
    pts, w = radon_support(shape, 7 * (len(shape.vertices) - 2))
    fine, wf = radon_support(shape, 7 * 9 * (len(shape.vertices) - 2))
    assert len(wf) == 9 * len(w) and w.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.allclose(w @ pts, 0.0, atol=1e-15)
    assert w @ (pts * pts).sum(1) == pytest.approx(shape.gyration_sq, rel=1e-12)
    r = shape.radius()
    for deg in range(6):
        for i in range(deg + 1):
            assert _poly(pts, w, i, deg - i) == pytest.approx(_poly(fine, wf, i, deg - i), abs=1e-12 * r**deg)
    assert abs(_poly(pts, w, 6, 0) - _poly(fine, wf, 6, 0)) > 1e-9 * r**6


def test_polar_feet_on_an_ellipse_integrate_its_moments():
    # closed forms over the ellipse (per unit area): <x^2 + y^2> = (a^2 + b^2) / 4,
    # <x^4> = a^4 / 8, <x^2 y^2> = a^2 b^2 / 24; 3 radii (degree 5 in r) x 12 angles
    e = EllipseShape(0.05, 0.03)
    pts, w = polar_support(e, 36)
    assert len(w) == 36 and w.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.allclose(w @ pts, 0.0, atol=1e-17)
    assert w @ (pts * pts).sum(1) == pytest.approx(e.gyration_sq, rel=1e-12)
    assert _poly(pts, w, 4, 0) == pytest.approx(e.a**4 / 8, rel=1e-12)
    assert _poly(pts, w, 2, 2) == pytest.approx(e.a**2 * e.b**2 / 24, rel=1e-12)


@pytest.fixture(scope="module")
def default_push():
    """Bullet's push of Figure 5 from s0 = 5 cm at the default settings: one run shared by
    the two tests that judge it (against the analytic model on its feet and on the
    scenario's own pressure) instead of one run each (7-8 s apiece in the suite)."""
    return BulletSimulator().run(_fig5(0.05))


def test_bullet_on_its_feet_is_the_analytic_model_on_the_same_points(default_push):
    # the backend's own dynamics, quadrature aside: the analytic model with the feet's
    # points and loads as its support (plane.pressure kind "points") is the oracle.
    # Measured 0.006-0.021 deg on Figure 5 samples 4, 19, 39 and 0.080 deg here (s0 = 5 cm)
    # at the defaults, 63 feet on two multibodies tied by gears; 0.045 deg here with
    # residual_threshold 0 or with 28 feet on one multibody (reports/engines/
    # bullet-feet-groups/test_push.txt and solver_and_ellipse.txt)
    sc = _fig5(0.05)
    obj = TRI
    pts, w = bullet_support(obj, None, _settings()["support_points"])
    same = on_support_points(sc, pts, w)
    traj = default_push
    ref = make_backend("analytic").run(same)
    both = (traj.contact != "none") & (ref.contact != "none")
    assert both.sum() > 0.9 * len(both)
    assert np.abs(traj.u[both] - ref.u[both]).max() < 0.1
    assert np.abs(traj.pose[:, 2] - ref.pose[:, 2]).max() < 0.1


def _coulomb(pts, w, twist, th):
    """Coulomb's (ax, ay, alpha) of the points at body-frame ``twist``, heading ``th``."""
    c, s = math.cos(th), math.sin(th)
    pw = pts @ np.array([[c, s], [-s, c]])
    vel = np.stack([twist[0] - twist[2] * pw[:, 1], twist[1] + twist[2] * pw[:, 0]], axis=1)
    f = -MU * G * M * w[:, None] * vel / np.linalg.norm(vel, axis=1)[:, None]
    torque = float((pw[:, 0] * f[:, 1] - pw[:, 1] * f[:, 0]).sum())
    return np.array([*(f.sum(0) / M), torque / (M * TRI.gyration_sq)])


def _friction_acceleration(support: str, twist: np.ndarray, steps: int = 5, **over):
    """(Bullet's mean acceleration over ``steps`` steps from the body-frame ``twist``
    (vx, vy, omega) with the finger far away, Coulomb's for the same points averaged over
    the steps, each step at its mean twist and heading), each (ax, ay, alpha) in m/s^2
    and rad/s^2."""
    st = _settings(support=support, **over)
    bm = build_world(
        TRI, st, mass=M, plane_mu=MU, g=G, finger=DiscFinger(radius=0.01), contact_mu=0.0, pressure=None
    )
    try:
        run = PushRun.__new__(PushRun)
        run.settings = st
        run._settle(bm, (0.0, 0.0, 0.0), st["dt"])
        for part in bm.bodies:  # every multibody of feet moves with the object
            for j in range(3):
                pb.resetJointState(part.body, j, 0.0, float(twist[j]), physicsClientId=bm.cid)
        far = np.array([1.0, 0.0])
        states = [(np.array(twist, dtype=float), 0.0)]
        for _ in range(steps):
            run._drive(bm, far, np.zeros(2))
            pb.stepSimulation(physicsClientId=bm.cid)
            js = [pb.getJointState(bm.body, j, physicsClientId=bm.cid) for j in range(3)]
            states.append((np.array([q[1] for q in js]), js[2][0]))
        pts, w = bm.points, bm.weights
    finally:
        bm.close()
    a = (states[-1][0] - states[0][0]) / (steps * st["dt"])
    expected = np.mean(
        [_coulomb(pts, w, 0.5 * (v0 + v1), 0.5 * (t0 + t1)) for (v0, t0), (v1, t1) in pairwise(states)],
        axis=0,
    )
    return a, expected


@pytest.mark.parametrize("n", [36, 63])
@pytest.mark.parametrize("twist", [(0.1, 0.0, 0.0), (0.0, 0.0, 3.0), (0.1, 0.0, 3.0), (0.05, 0.08, -2.0)])
def test_feet_friction_is_coulomb_of_their_points(twist, n):
    # within 1 % of the wrench's size (the expected side is Coulomb's at each step's mean
    # twist and heading, averaged over the 5 steps: a second-order estimate of what the
    # engine integrates, whose error grows as a foot nears the centre of rotation);
    # 36 asks for 28 feet on one multibody, 63 (the default) for 63 on two tied by gears
    a, expected = _friction_acceleration("feet", np.array(twist), support_points=n)
    scale = np.abs(expected).max()
    assert np.abs(a - expected).max() < 0.01 * scale


def test_mujoco_style_feet_get_the_friction_wrong_under_rotation():
    # the MuJoCo construction (feet rigid in the plane) turns and translates with a torque
    # measured 15 % below Coulomb's: Bullet clips the two friction rows separately
    a, expected = _friction_acceleration("feet_z", np.array([0.1, 0.0, 3.0]))
    assert abs(a[2] - expected[2]) > 0.1 * abs(expected[2])
    assert abs(a[2] - expected[2]) < 0.3 * abs(expected[2])


def test_default_push_agrees_with_the_analytic_model(default_push):
    sc = _fig5(0.05)
    traj = default_push
    ref = make_backend("analytic").run(sc)
    both = (traj.contact != "none") & (ref.contact != "none")
    # measured 0.081 deg at the defaults (63 Radon feet; 0.045 deg with 28 feet on one
    # multibody, reports/engines/bullet-feet-groups/test_push.txt)
    assert np.abs(traj.pose[:, 2] - ref.pose[:, 2]).max() < 0.1
    assert np.abs(traj.u[both] - ref.u[both]).max() < 0.1
    assert traj.meta["penetration_max_m"] < 5e-5
    assert traj.meta["tracking_error_max_m"] < 1e-9


def test_the_naive_box_is_far_off():
    # one prism on the ground with pyramid friction: Bullet carries the weight on the
    # hull's corner contacts, not over the footprint
    sc = _fig5(0.05)
    traj = BulletSimulator(support="box").run(sc)
    ref = make_backend("analytic").run(sc)
    assert np.abs(traj.pose[:, 2] - ref.pose[:, 2]).max() > 2.0


def test_pushes_are_isolated_and_repeatable():
    # a fresh DIRECT client per push: the same push twice gives the same numbers, and no
    # client is left connected
    sc = dataclasses.replace(_fig5(0.1), motion=_fig5(0.1).motion[:1])
    sc = dataclasses.replace(sc, motion=(dataclasses.replace(sc.motion[0], duration=0.2),))
    sim = BulletSimulator(support_points=9)
    a, b = sim.run(sc), sim.run(sc)
    assert np.array_equal(a.pose, b.pose) and np.array_equal(a.u, b.u, equal_nan=True)
    assert not any(pb.isConnected(c) for c in range(16))


def test_feet_beyond_one_multibody_build_every_joint_and_carry_their_weight():
    # 200 asks for 175 Radon feet: five multibodies of 35 (at most 41 fit one), each with
    # all its joints; at rest each foot presses the floor with its own share m w_i g
    # (measured to 1e-14 relative: the load is exact in statics), and sliding with a twist
    # the further bodies' planar joints follow the object's (gear drift measured 7e-8 m or
    # rad over 20 steps, against 1.6 mm and 0.05 rad of motion)
    st = _settings(support_points=200, foot_mass=1e-4)
    bm = build_world(
        TRI, st, mass=M, plane_mu=MU, g=G, finger=DiscFinger(radius=0.01), contact_mu=0.0, pressure=None
    )
    try:
        assert [len(p.feet) for p in bm.bodies] == [35] * 5 and bm.n_support == 175
        for part in bm.bodies:
            assert pb.getNumJoints(part.body, physicsClientId=bm.cid) == 3 + 3 * len(part.feet)
            assert pb.getJointInfo(part.body, part.feet[-1], physicsClientId=bm.cid)[2] == pb.JOINT_PRISMATIC
        run = PushRun.__new__(PushRun)
        run.settings = st
        run._settle(bm, (0.0, 0.0, 0.0), st["dt"])
        far = np.array([1.0, 0.0])
        run._drive(bm, far, np.zeros(2))
        pb.stepSimulation(physicsClientId=bm.cid)
        press = [
            sum(c[9] for c in pb.getContactPoints(part.body, bm.floor, link, -1, physicsClientId=bm.cid))
            for part in bm.bodies
            for link in part.feet
        ]
        np.testing.assert_allclose(press, M * G * bm.weights, rtol=1e-9)
        for part in bm.bodies:
            for j, v in enumerate((0.1, 0.0, 3.0)):
                pb.resetJointState(part.body, j, 0.0, v, physicsClientId=bm.cid)
        drift = 0.0
        for _ in range(20):
            run._drive(bm, far, np.zeros(2))
            pb.stepSimulation(physicsClientId=bm.cid)
            q0 = np.array([s[0] for s in pb.getJointStates(bm.body, [0, 1, 2], physicsClientId=bm.cid)])
            for part in bm.bodies[1:]:
                q = np.array([s[0] for s in pb.getJointStates(part.body, [0, 1, 2], physicsClientId=bm.cid)])
                drift = max(drift, float(np.abs(q - q0).max()))
        assert q0[2] > 0.04 and drift < 1e-6
    finally:
        bm.close()


def test_feet_that_cannot_be_built_are_a_scenario_error_naming_the_setting():
    sc = _fig5(0.1)
    with pytest.raises(ScenarioError, match=r"backends\.bullet\.support_points: .*69 multibodies"):
        BulletSimulator(support_points=3000).run(sc)  # 2800 feet
    with pytest.raises(ScenarioError, match=r"backends\.bullet\.foot_mass: .*below 0\.000571 kg"):
        BulletSimulator(support_points=200).run(sc)  # 175 feet of 1 g outweigh 0.1 kg
    assert BulletSimulator(support_points=200, foot_mass=5e-4).unsupported(sc) is None
    # feet_z puts each point's whole share of the mass in its foot: the tripod's three points
    # lie outside its radius of gyration, so no object link is left with a positive inertia
    tripod = dataclasses.replace(load_scenario(SCENARIOS / "tripod-triangle.toml"), sweep=None)
    key, why = BulletSimulator(support="feet_z").unsupported(tripod)
    assert key == "backends.bullet.support" and "3 points carry more inertia" in why
    assert BulletSimulator().unsupported(tripod) is None


def test_simulate_with_feet_heavier_than_the_object_exits_2_naming_file_and_key(tmp_path, capsys):
    from pushpose.cli import main

    text = (SCENARIOS / "figure5-triangle.toml").read_text() + "\n[backends.bullet]\nfoot_mass = 0.5\n"
    scenario = tmp_path / "heavy-feet.toml"
    scenario.write_text(text)
    out = tmp_path / "out.csv"
    code = main(["simulate", str(scenario), "--backend", "bullet", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and not out.exists()
    assert len(err) == 1 and "heavy-feet.toml" in err[0] and "backends.bullet.foot_mass" in err[0], err


def test_check_backend_passes():
    report = check_backend("bullet")
    assert "agrees loosely with the analytic model" in report.passed


def test_recipe_names_the_construction():
    assert "local x, y slides" in BulletSimulator().recipe()
    assert "naive" in BulletSimulator(support="box").recipe()
    assert "z slides only" in BulletSimulator(support="feet_z").recipe()


def test_without_pybullet_the_backend_is_listed_unavailable_with_the_hint():
    code = (
        "import sys; sys.modules['pybullet'] = None\n"
        "import pushpose\n"
        "from pushpose.registry import list_backends\n"
        "info = {b.name: b for b in list_backends()}\n"
        "b = info['bullet']\n"
        "assert not b.available, b\n"
        "assert 'pushpose[bullet]' in b.error, b.error\n"
        "assert b.origin == 'extra', b.origin\n"
        "assert info['analytic'].available\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().endswith("ok")


def test_pushpose_backends_prints_no_pybullet_build_line():
    """pybullet's C import writes "pybullet build time: ..." (to descriptor 1 on a
    terminal, 2 into a pipe); the backend's import silences both, so ``pushpose backends``
    (which imports every engine to read its version) prints only its table, bullet
    listed as available."""
    code = "import sys; from pushpose.cli import main; sys.exit(main(['backends']))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=180)
    assert out.returncode == 0, out.stderr
    assert "pybullet build time" not in out.stdout + out.stderr, out.stdout + out.stderr
    line = [ln for ln in out.stdout.splitlines() if ln.split()[:1] == ["bullet"]]
    assert line and "unavailable" not in line[0], out.stdout
    # the oracle that the line exists to be silenced: a bare import prints it
    bare = subprocess.run(
        [sys.executable, "-c", "import pybullet"], capture_output=True, text=True, timeout=120
    )
    assert "pybullet build time" in bare.stdout + bare.stderr


def test_import_pushpose_does_not_import_pybullet():
    code = "import sys, pushpose, pushpose.registry; print('pybullet' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.stdout.strip() == "False", out.stderr


@pytest.mark.parametrize("backend", ["mujoco", "pymunk", "bullet"])
def test_raw_step_time_is_measured_on_the_push_model(backend):
    from pushpose.engines.timing import raw_step_seconds

    sc = _fig5(0.05)
    raw = raw_step_seconds(backend, sc, steps=20, settings={"support_points": 9})
    assert math.isfinite(raw) and raw > 0.0


def test_raw_step_time_names_the_backends_it_knows():
    from pushpose.engines.timing import raw_step_seconds

    with pytest.raises(ValueError, match="analytic"):
        raw_step_seconds("analytic", _fig5(0.05), steps=1)
