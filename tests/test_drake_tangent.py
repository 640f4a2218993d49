"""The Drake backend's tangent-plane ellipse walls (``walls = "tangent"``, the default).

Oracles:
* the contact frame of :func:`pushpose.engines.drake.tangent.ellipse_contact` satisfies the
  first-order conditions of the nearest (or deepest) pair, written independently of its
  support-function form: both points on their ellipses (implicit equation), each ellipse's
  gradient there along the normal, the points' difference the signed distance times the
  normal; and the distance is the global minimum over 2000 x 2000 sampled boundary pairs;
* in the built Drake model, the one finger-wall point pair Drake reports has the exact
  normal (the ellipse's gradient), depth and contact point of a finger put 3 um into the
  object along a known normal (``reports/engines/drake-tangent/probe_tangent.txt``: worst
  4.5e-14 deg, 3e-17 m);
* pushes agree with the analytic model (Jia & Erdmann) within the measured worst error with
  a margin (``reports/engines/drake-tangent/default-ellipses.json``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from pushpose.engines.drake.tangent import ellipse_contact

ROOT = Path(__file__).resolve().parents[1]
A, B = 0.06, 0.035  # the ellipse-ellipse object
FA, FB = 0.02, 0.01  # its finger


def _angle(u: np.ndarray, v: np.ndarray) -> float:
    return abs(math.atan2(u[0] * v[1] - u[1] * v[0], u @ v))


def _rot(psi: float) -> np.ndarray:
    return np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])


def _sampled(a: float, b: float, m: int, psi: float = 0.0, c: np.ndarray | None = None) -> np.ndarray:
    t = 2 * math.pi * np.arange(m) / m
    p = np.stack([a * np.cos(t), b * np.sin(t)], axis=1) @ _rot(psi).T
    return p if c is None else p + c


def _min_distance(p: np.ndarray, q: np.ndarray) -> float:
    """The least distance (m) between the point sets p (m, 2) and q (k, 2), in chunks of p."""
    return min(
        float(np.sqrt(((p[i : i + 400, None, :] - q[None, :, :]) ** 2).sum(-1)).min())
        for i in range(0, len(p), 400)
    )


@pytest.mark.parametrize("gap", [3e-3, 1e-4, -3e-6, -1e-4])
def test_disc_contact_frame_is_the_nearest_point(gap):
    rng = np.random.default_rng(7)
    r = 0.01
    for _ in range(6):
        phi = rng.uniform(0.0, 2 * math.pi)
        t = math.atan2(B * math.sin(phi), A * math.cos(phi))  # boundary point with normal phi
        p = np.array([A * math.cos(t), B * math.sin(t)])
        n = np.array([math.cos(phi), math.sin(phi)])
        fr = ellipse_contact(A, B, p + (r + gap) * n, radius=r)
        assert fr.distance == pytest.approx(gap, abs=1e-15)
        assert _angle(fr.normal, n) < 1e-12
        np.testing.assert_allclose(fr.point_object, p, rtol=0, atol=1e-15)
        np.testing.assert_allclose(fr.point_finger, p + gap * n, rtol=0, atol=1e-15)


def test_elliptic_finger_contact_frame_meets_the_optimality_conditions_and_is_global():
    rng = np.random.default_rng(11)
    obj = _sampled(A, B, 2000)
    for _ in range(8):
        phi, psi, gap = rng.uniform(0, 2 * math.pi), rng.uniform(0, 2 * math.pi), rng.uniform(1e-4, 5e-3)
        c, n_true = _touching_centre(phi, psi)
        c = c + gap * n_true
        fr = ellipse_contact(A, B, c, finger_axes=(FA, FB), finger_angle=psi)
        pa, pb, n = fr.point_object, fr.point_finger, fr.normal
        assert (pa[0] / A) ** 2 + (pa[1] / B) ** 2 == pytest.approx(1.0, abs=1e-12)
        qb = _rot(-psi) @ (pb - c)  # the finger's point in its own axes
        assert (qb[0] / FA) ** 2 + (qb[1] / FB) ** 2 == pytest.approx(1.0, abs=1e-12)
        assert _angle(_unit(A, B, pa), n) < 1e-10
        assert _angle(_rot(psi) @ _unit(FA, FB, qb), -n) < 1e-10
        np.testing.assert_allclose(pb - pa, fr.distance * n, rtol=0, atol=1e-15)
        assert fr.distance == pytest.approx(gap, abs=1e-14)
        assert _angle(n, n_true) < 1e-10
        # global: no sampled pair is nearer; sampling overestimates the least distance by
        # less than the samples' tangential spacing (object 0.30 m / 2000 = 1.5e-4 m)
        d = _min_distance(obj, _sampled(FA, FB, 2000, psi, c))
        assert fr.distance <= d + 1e-15
        assert d - fr.distance < 1.5e-4
        # overlapping by 0.1 mm along the same normal: the frame reports that depth
        over = ellipse_contact(A, B, c - (fr.distance + 1e-4) * n, finger_axes=(FA, FB), finger_angle=psi)
        assert over.distance == pytest.approx(-1e-4, abs=1e-14)
        assert _angle(over.normal, n) < 1e-10


def _touching_centre(phi: float, psi: float) -> tuple[np.ndarray, np.ndarray]:
    """The centre of the finger (turned by ``psi``) touching the object where its outward
    normal is at angle ``phi``, and that normal (from the implicit equations)."""
    n = np.array([math.cos(phi), math.sin(phi)])
    t = math.atan2(B * math.sin(phi), A * math.cos(phi))
    p_obj = np.array([A * math.cos(t), B * math.sin(t)])
    m = _rot(-psi) @ -n
    tf = math.atan2(FB * m[1], FA * m[0])
    q = _rot(psi) @ np.array([FA * math.cos(tf), FB * math.sin(tf)])
    return p_obj - q, n


def _unit(a: float, b: float, p: np.ndarray) -> np.ndarray:
    g = np.array([p[0] / a**2, p[1] / b**2])
    return g / np.linalg.norm(g)


def test_compiled_search_is_its_python_form_bit_for_bit():
    """The contact search runs compiled (numba); its plain-Python form (``py_func``, Python
    floats and ``math``, as the backend computed it before) gives the same bits, so compiling
    changed no push. Also the disc shortcut the backend calls is :func:`contact_angle`."""
    from pushpose.engines.drake import tangent as tg

    rng = np.random.default_rng(3)
    for a, b, r in ((A, B, 0.01), (0.05, 0.03, 0.005), (0.03, 0.05, 0.004)):
        cs, sn, h = tg._grid_support(a, b)
        disc = tg.DiscContactAngle(a, b, r)
        for _ in range(300):
            ang, d = rng.uniform(0.0, 2 * math.pi), rng.uniform(-2e-4, 3e-3)
            cx, cy = (a + r + d) * math.cos(ang), (b + r + d) * math.sin(ang)
            args = (a, b, cx, cy, r, 0.0, 0.0, 0.0, cs, sn, h, tg._NO_FINGER, 2.0)
            assert tg._contact_angle_kernel(*args) == tg._contact_angle_kernel.py_func(*args)
            assert disc(cx, cy) == tg.contact_angle(a, b, (cx, cy), radius=r)[0]
    cs, sn, h = tg._grid_support(A, B)
    for _ in range(300):
        psi, ang = rng.uniform(0.0, 2 * math.pi, 2)
        fh = tg._support_h(FA, FB, tg._GRID_ANGLES - psi)
        args = (A, B, 0.09 * math.cos(ang), 0.06 * math.sin(ang), 0.0, FA, FB, psi, cs, sn, h, fh, 2.0)
        assert tg._contact_angle_kernel(*args) == tg._contact_angle_kernel.py_func(*args)


def test_exactly_one_of_the_two_finger_arguments():
    with pytest.raises(ValueError, match="exactly one"):
        ellipse_contact(A, B, np.zeros(2))


def _drake_pairs(name: str, phi: float, depth: float, pose: tuple[float, float, float]):
    """Put the scenario's finger ``depth`` into its ellipse along the normal at angle ``phi``
    (object frame) with the object at ``pose``; return Drake's finger point pairs, the exact
    world normal (towards the finger) and the exact contact midpoint (world, (2,) m)."""
    import pushpose
    from pushpose.engines.drake.backend import _Stepper, model_for, set_pose
    from pushpose.geometry import make_finger

    sc = pushpose.load_scenario(ROOT / "scenarios" / f"{name}.toml")
    pm, obj = model_for(sc, pushpose.make_backend("drake").settings_for(sc))
    st = _Stepper(pm)
    finger = make_finger(sc.finger)
    n = np.array([math.cos(phi), math.sin(phi)])
    t = math.atan2(obj.b * math.sin(phi), obj.a * math.cos(phi))
    p_obj = np.array([obj.a * math.cos(t), obj.b * math.sin(t)])
    if hasattr(finger, "radius"):
        centre = p_obj + (finger.radius - depth) * n
        p_fin = centre - finger.radius * n
    else:  # the finger's boundary point whose outward normal is -n, in its turned axes
        psi = float(finger.angle) - pose[2]
        m = _rot(-psi) @ -n
        tf = math.atan2(finger.b * m[1], finger.a * m[0])
        q = _rot(psi) @ np.array([finger.a * math.cos(tf), finger.b * math.sin(tf)])
        centre = p_obj - q - depth * n
        p_fin = centre + q
    x = st.qv()
    set_pose(pm, x, pose)
    rot, off = _rot(pose[2]), np.array(pose[:2])
    cw = rot @ centre + off
    x[pm.finger_q : pm.finger_q + 3] = [cw[0], cw[1], 0.0]
    st.set_qv(x)
    st.place_tangent()
    res = st.contact_results()
    pairs = [res.point_pair_contact_info(k).point_pair() for k in range(res.num_point_pair_contacts())]
    pairs = [p for p in pairs if pm.finger_id in (p.id_A, p.id_B)]
    return pairs, pm.finger_id, rot @ n, rot @ (0.5 * (p_obj + p_fin)) + off


@pytest.mark.parametrize("name", ["disc-ellipse", "ellipse-ellipse"])
def test_drake_reports_the_exact_contact_on_the_tangent_box(name):
    pytest.importorskip("pydrake")
    depth, pose = 3e-6, (0.01, -0.02, math.radians(30.0))
    for phi in np.linspace(0.0, 2 * math.pi, 13)[:-1] + 0.1:
        pairs, fid, n_w, mid = _drake_pairs(name, float(phi), depth, pose)
        # one pair only: the finger against the tangent box, not the floor or the supports
        assert len(pairs) == 1
        pr = pairs[0]
        nh = np.asarray(pr.nhat_BA_W)[:2]
        nh = -nh if pr.id_B == fid else nh  # towards the finger
        assert math.degrees(_angle(nh, n_w)) < 1e-9  # measured 4.5e-14 deg
        assert pr.depth == pytest.approx(depth, abs=1e-12)  # measured 3e-17 m
        p_drake = 0.5 * (np.asarray(pr.p_WCa) + np.asarray(pr.p_WCb))[:2]
        assert np.linalg.norm(p_drake - mid) < 1e-12


@pytest.mark.parametrize(
    ("name", "sample", "bound"),
    # measured 0.070 and 0.129 deg with SAP's lagged model (reports/engines/drake-tangent/
    # default-ellipses.json, the worst non-sensitive samples), 0.063 and 0.136 deg at the
    # defaults (TAMSI, 3e4 N/m; default-all.json); with the wall boxes this replaced 0.642
    # and 0.701 deg (reports/engines/drake-accuracy/default-ellipses.json)
    [("disc-ellipse", 4, 0.2), ("ellipse-ellipse", 16, 0.3)],
)
def test_ellipse_pushes_agree_with_the_analytic_model(name, sample, bound):
    pytest.importorskip("pydrake")
    import pushpose
    from pushpose.studies.compare import agreement

    sc = pushpose.load_scenario(ROOT / "scenarios" / f"{name}.toml")
    sc = sc.replace_value(sc.sweep.parameter, float(sc.sweep.values[sample]))
    ref = pushpose.simulate(sc, "analytic").to_dataframe()
    traj = pushpose.make_backend("drake").run(sc)
    err = agreement(ref, traj.to_dataframe())
    assert err["u_max_deg"] < bound
    assert traj.contact.all()  # the finger never loses the object (the old walls lost it)


@pytest.mark.parametrize("name", ["disc-ellipse", "ellipse-ellipse"])
def test_the_tangent_walls_welded_bodies_add_no_mass(name):
    # oracle: the same plant without them. The tangent box (and an elliptic finger's sphere)
    # sit on massless bodies welded to the object (the finger), so that re-posing them is a
    # frame parameter, not a new geometry; the mass matrix must be the one of walls = "convex",
    # which registers its walls on the object body itself (same joints, same state)
    pytest.importorskip("pydrake")
    import pushpose
    from pushpose.engines.drake.backend import _Stepper, model_for

    sc = pushpose.load_scenario(ROOT / "scenarios" / f"{name}.toml")
    mats = []
    for walls in ("tangent", "convex"):
        pm, _ = model_for(sc, pushpose.make_backend("drake", walls=walls).settings_for(sc))
        st = _Stepper(pm)
        x = st.qv()
        x[: st.nq] += np.linspace(0.01, 0.03, st.nq)  # a pose off the origin, turned
        st.set_qv(x)
        mats.append(pm.plant.CalcMassMatrix(st.pctx))
        if walls == "tangent":
            assert pm.tangent.wall_body.default_mass() == 0.0
    assert mats[0].shape == mats[1].shape
    assert np.array_equal(mats[0], mats[1])


def test_re_posing_twice_at_the_same_state_sets_nothing():
    # placing the tangent frame for a state it already holds must not set the parameter
    # again (that would discard the evaluated step and its contact results before the
    # read-out); a new state sets it once
    pytest.importorskip("pydrake")
    import pushpose
    from pushpose.engines.drake.backend import _Stepper, model_for

    sc = pushpose.load_scenario(ROOT / "scenarios" / "disc-ellipse.toml")
    pm, _ = model_for(sc, pushpose.make_backend("drake").settings_for(sc))
    frame, calls = pm.tangent.wall_frame, []

    class Counting:
        def SetPoseInParentFrame(self, ctx, X):  # Drake's name
            calls.append(X)
            frame.SetPoseInParentFrame(ctx, X)

    pm.tangent.wall_frame = Counting()
    st = _Stepper(pm)
    st.evaluate()
    st.contact_results()  # the read-out places the frame again, for the same state
    assert len(calls) == 1
    x = st.qv()
    x[pm.finger_q] += 1e-4
    st.set_qv(x)
    st.evaluate()
    assert len(calls) == 2


def test_a_cached_model_pushes_as_a_fresh_one():
    # oracle: the same push on a freshly built model. The built diagram is kept per process
    # (model_for -> cached_model) and every push makes its own context from it, so a push on
    # the cached model must equal one on a new build bit for bit
    pytest.importorskip("pydrake")
    import dataclasses

    import pushpose
    from pushpose.engines.drake import backend, model

    sc = pushpose.load_scenario(ROOT / "scenarios" / "disc-ellipse.toml")
    sc = dataclasses.replace(sc.replace_value("start.s0", 0.05), sweep=None)
    sim = pushpose.make_backend("drake")
    settings = sim.settings_for(sc)
    a, _ = backend.model_for(sc, settings)
    b, _ = backend.model_for(sc, settings)
    assert a.plant is b.plant and a.tangent is not b.tangent  # shared diagram, own copies
    cached = sim._simulate(sc, settings)
    model._MODELS.clear()  # the next push builds its model afresh
    fresh = sim._simulate(sc, settings)
    for k in ("finger", "pose", "u", "s", "normal_force"):
        assert np.array_equal(getattr(cached, k), getattr(fresh, k)), k


def test_the_raw_step_timer_replays_the_push_s_own_steps():
    # oracle: the push itself. raw_step_seconds times Drake's discrete update on the states
    # and frame poses the push's steps were given; replaying them must give, step by step,
    # the positions the push went on from (the next recorded state; only the finger's
    # velocity is rewritten between steps), and one record per step the push counts
    pytest.importorskip("pydrake")
    import dataclasses

    import pushpose
    from pushpose.engines.drake import backend

    sc = pushpose.load_scenario(ROOT / "scenarios" / "ellipse-ellipse.toml")
    sc = dataclasses.replace(sc.replace_value("start.s0", 0.05), sweep=None)
    settings = pushpose.make_backend("drake").settings_for(sc)
    pm, obj = backend.model_for(sc, settings)
    run = backend._PushRun(pm, sc, obj, settings)
    run.st.recorded = []
    traj = run.run()
    rec = run.st.recorded
    assert len(rec) == traj.meta["steps"]
    st = backend._Stepper(pm)
    nq = st.nq
    for k in range(0, len(rec) - 1, 37):
        st.replay_seconds([rec[k]])
        nxt = pm.plant.EvalUniquePeriodicDiscreteUpdate(st.pctx).get_vector(0).CopyToVector()
        assert np.array_equal(nxt[:nq], rec[k + 1][0][:nq]), k
    assert backend.DrakeSimulator.raw_step_seconds(sc, steps=50) > 0
