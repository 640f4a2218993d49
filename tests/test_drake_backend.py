"""Tests of the Drake backend against independent formulations and statics.

Oracles:
* the analytic backend (Jia & Erdmann's model, an independent formulation of the same
  uniform-pressure Coulomb push) on the Figure 5 triangle, the shifted-pressure and the
  finger-friction variants;
* statics: after settling, every foot carries its own weight m w_i g and the hydroelastic
  plate's pressure is uniform and carries m g;
* Coulomb's law at the finger: |f_t| <= mu_c f_n on every row, and the kinematic finger
  follows the prescribed motion;
* the naive recipe (spheres welded to a free body) is run too, to show the error it is kept for.

Tolerances are the measured errors with a margin of about two to three (measured with the
default 36 Gauss feet, lagged, dt = 1 ms; see each test). The pushes at the current
defaults (TAMSI, 3e4 N/m finger contact) are in reports/engines/drake-tangent/test-cases.json.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pydrake", reason="drake is not installed (pip install pushpose[drake])")

import pushpose
from pushpose.conformance import check_backend
from pushpose.errors import BackendUnavailable, ScenarioError
from pushpose.registry import get_backend
from pushpose.studies.compare import agreement

ROOT = Path(__file__).resolve().parents[1]
SCEN = ROOT / "scenarios"


def scenario(name: str, s0: float) -> pushpose.Scenario:
    return pushpose.load_scenario(SCEN / f"{name}.toml").replace_value("start.s0", s0)


def errors(sc: pushpose.Scenario, **settings):
    ref = pushpose.simulate(sc, "analytic").to_dataframe()
    traj = pushpose.make_backend("drake", **settings).run(sc)
    return agreement(ref, traj.to_dataframe()), traj


def test_registered_lazily_with_the_install_hint(monkeypatch):
    from pushpose import registry

    assert registry._OPTIONAL["drake"] == (
        "pushpose.engines.drake.backend:DrakeSimulator",
        "pip install 'pushpose[drake]'",
    )
    # without pydrake the backend is listed unavailable with the hint, and nothing else breaks
    monkeypatch.setitem(sys.modules, "pydrake", None)
    for mod in [m for m in sys.modules if m.startswith("pushpose.engines.drake.")]:
        monkeypatch.delitem(sys.modules, mod)
    monkeypatch.setattr(registry, "_CACHE", {})
    with pytest.raises(BackendUnavailable, match=r"pip install 'pushpose\[drake\]'"):
        get_backend("drake")
    info = {b.name: b for b in registry.list_backends()}
    assert not info["drake"].available and "pushpose[drake]" in info["drake"].error
    assert info["analytic"].available


def test_conformance():
    report = check_backend("drake")
    assert report.passed


def test_bad_setting_names_the_key():
    sc = scenario("figure5-triangle", 0.05)
    with pytest.raises(ScenarioError, match="contact_approximation"):
        pushpose.make_backend("drake", contact_approximation="pgs").run(sc)


def test_triangle_agrees_with_the_analytic_model_and_tracks_the_finger():
    # measured 0.023 deg (u and theta), finger tracking 3.5e-8 m (a 10 kg finger whose
    # velocity is reset every step: the contact force moves it F dt^2 / m per step); at the
    # current defaults 0.020 deg and 3.8e-8 m (test-cases.json)
    err, traj = errors(scenario("figure5-triangle", 0.05))
    assert err["u_max_deg"] < 0.06
    assert err["theta_end_deg"] < 0.06
    assert err["position_end_m"] < 1e-4
    assert traj.meta["tracking_error_max_m"] < 1e-7
    assert traj.meta["support_points"] == 144


def test_naive_spheres_are_far_off_where_the_feet_are_not():
    # s0 = 0.20: feet 0.155 deg, welded spheres on a free body 4.9 deg (the push at wall
    # height tilts the body and loads the leading spheres); at the current defaults 0.026
    # and 6.26 deg (test-cases.json)
    sc = scenario("figure5-triangle", 0.20)
    feet, _ = errors(sc)
    naive, _ = errors(sc, support="spheres")
    assert feet["u_max_deg"] < 0.35
    assert naive["u_max_deg"] > 2.0


def _settled(sc, **settings):
    from pushpose.engines.drake.backend import _Stepper, model_for, set_pose, settle
    from pushpose.geometry import initial_pose, make_finger

    cls = get_backend("drake")
    full = cls(**settings).settings_for(sc)
    pm, obj = model_for(sc, full)
    st = _Stepper(pm)
    x = st.qv()
    finger = make_finger(sc.finger)
    pose = np.array(initial_pose(finger, obj, sc.start.s0, math.radians(sc.start.u0)))
    set_pose(pm, x, tuple(pose + np.array([0.0, 1e-3, 0.0])))  # clear of the finger
    if pm.z_q >= 0:
        from pushpose.engines.drake.backend import min_depth

        x[pm.z_q] = -min_depth(pm, sc, full)
    st.set_qv(x)
    settle(st, 0.1, float(full["dt"]))
    st.evaluate()
    return pm, st


@pytest.mark.parametrize("support", ["pressed", "feet"])
def test_each_foot_carries_its_own_weight(support):
    sc = scenario("figure5-triangle", 0.05)
    pm, st = _settled(sc, support=support)
    res = st.contact_results()
    insp = pm.plant.get_geometry_query_input_port().Eval(st.pctx).inspector()
    loads = {}
    for k in range(res.num_point_pair_contacts()):
        info = res.point_pair_contact_info(k)
        pair = info.point_pair()
        names = insp.GetName(pair.id_A) + insp.GetName(pair.id_B)
        if "foot" in names:
            loads[names] = abs(float(info.contact_force()[2]))
    mg = sc.object.mass * sc.plane.g
    weights = np.sort(pm.weights * mg)
    got = np.sort(np.array(list(loads.values())))
    assert len(got) == pm.n_support
    # statics: each foot's load is its weight (measured to 1.6e-7 relative after 0.1 s)
    np.testing.assert_allclose(got, weights, rtol=1e-5)


def test_hydroelastic_pressure_is_uniform_and_carries_the_weight():
    # the reason a non-uniform support pressure is not offered with 'hydroelastic': a flat
    # rigid face pressed evenly into Drake's compliant half-space feels p = E depth / h,
    # the same everywhere (measured: max/min pressure 1 + 1e-12, total m g to 1e-6)
    sc = scenario("figure5-triangle", 0.05)
    pm, st = _settled(sc, support="hydroelastic", support_points=256)
    res = st.contact_results()
    assert res.num_hydroelastic_contacts() == 1
    info = res.hydroelastic_contact_info(0)
    fz = abs(float(info.F_Ac_W().translational()[2]))
    np.testing.assert_allclose(fz, sc.object.mass * sc.plane.g, rtol=1e-9)
    surf = info.contact_surface()
    field, mesh = (
        (surf.tri_e_MN(), surf.tri_mesh_W()) if surf.is_triangle() else (surf.poly_e_MN(), surf.poly_mesh_W())
    )
    flat = [f for f in range(mesh.num_faces()) if abs(mesh.face_normal(f)[2]) > 0.999]
    # the base's 243 triangles, each one face (plus slivers of the plate's sides)
    assert len(flat) == pm.n_support
    p = np.array([field.EvaluateCartesian(f, mesh.element_centroid(f)) for f in flat])
    assert p.min() > 0
    assert p.max() / p.min() < 1.0 + 1e-9
    with pytest.raises(ScenarioError, match=r"plane\.pressure"):
        pushpose.make_backend("drake", support="hydroelastic").run(
            scenario("figure5-triangle-shifted-pressure", 0.05)
        )


def test_shifted_pressure_agrees():
    # linear density 1 + 8 x: measured 0.021 deg (0.041 at the current defaults, test-cases.json)
    err, _ = errors(scenario("figure5-triangle-shifted-pressure", 0.05))
    assert err["u_max_deg"] < 0.06


def test_finger_friction_obeys_coulomb_and_agrees():
    # mu_c = 0.213: measured 0.145 deg against the analytic model (0.045 at the current
    # defaults, test-cases.json)
    sc = scenario("figure5-triangle-finger-friction", 0.05)
    err, traj = errors(sc)
    assert err["u_max_deg"] < 0.35
    ft, fn = traj.extra["tangential_force"], traj.normal_force
    assert np.all(np.abs(ft) <= 0.213 * fn * (1 + 1e-6) + 1e-9)
    modes = set(traj.extra["finger_contact"]) - {""}
    assert modes <= {"stick", "slide"} and modes


def test_time_step_divides_the_output_interval():
    # dt = 3 ms does not divide 10 ms rows: the backend steps at 2.5 ms, and still agrees
    # (measured 0.056 deg at s0 = 0.05, also at the current defaults, test-cases.json)
    err, traj = errors(scenario("figure5-triangle", 0.05), dt=3e-3)
    assert traj.meta["dt_min_s"] == pytest.approx(2.5e-3)
    assert traj.meta["steps"] == 400  # pressed feet: no settling steps
    _, feet = errors(scenario("figure5-triangle", 0.05), dt=3e-3, support="feet", support_points=36)
    assert feet.meta["steps"] == 40 + 400  # feet settle for 0.1 s first
    assert err["u_max_deg"] < 0.15


def test_recipe_names_the_support_and_contact_model():
    from pushpose.engines.drake.backend import DrakeSimulator

    assert DrakeSimulator().recipe().startswith("Drake pressed feet (")
    assert ", tamsi contact, N = 144, " in DrakeSimulator().recipe()
    assert DrakeSimulator(support="feet").recipe().startswith("Drake feet (")
    assert DrakeSimulator(support="spheres").recipe().startswith("naive: ")
    assert "lagged contact" in DrakeSimulator(contact_approximation="lagged").recipe()


def test_converges_in_dt_with_a_light_finger():
    # Figure 5 triangle, s0 = 0.108 m (reports/engines/drake-accuracy/dt-*.json): a 10 kg
    # finger gives 0.046 / 0.045 deg at dt 1 / 0.5 ms; a 1e5 kg one 0.075 / 0.234 deg, because
    # SAP's stopping test is relative to the momentum, which the heavy finger dominates, so
    # the object's force error grows like 1/dt (measured with SAP's lagged model and a
    # 1e5 N/m finger contact, the defaults then: pinned here)
    sc = scenario("figure5-triangle", 0.108083333)
    sap = {"contact_approximation": "lagged", "finger_stiffness": 1e5}
    e1, _ = errors(sc, dt=1e-3, **sap)
    e2, _ = errors(sc, dt=5e-4, **sap)
    assert abs(e1["u_max_deg"] - e2["u_max_deg"]) < 0.01
    heavy, _ = errors(sc, dt=5e-4, finger_mass=1e5, **sap)
    assert heavy["u_max_deg"] > e2["u_max_deg"] + 0.1


def test_pressed_feet_push_like_prismatic_feet():
    # the vertical dof of a foot does not enter the planar push: same max |du| to 1e-4 deg
    # at 36 points (feet-vs-pressed.json: 1.698 deg both at 36, 0.075 both at 144 points)
    sc = scenario("figure5-triangle", 0.108083333)
    common = {
        "support_points": 36,
        "finger_mass": 1e5,
        "walls": "convex",
        "contact_approximation": "lagged",  # the measured configuration (the defaults then)
        "finger_stiffness": 1e5,
    }
    feet, _ = errors(sc, support="feet", **common)
    pressed, _ = errors(sc, support="pressed", **common)
    assert abs(feet["u_max_deg"] - pressed["u_max_deg"]) < 1e-3


def test_pressed_feet_refuse_the_models_whose_friction_lifts_the_contact():
    sc = scenario("figure5-triangle", 0.05)
    for approx in ("sap", "similar"):
        with pytest.raises(ScenarioError, match="contact_approximation"):
            pushpose.make_backend("drake", contact_approximation=approx).run(sc)


def test_frictionless_push_keeps_contact_as_long_as_the_model():
    # frictionless-triangle, s0 = 0.002 m: the normal force fades to 0 at 0.72 s. With a
    # 1e5 N/m finger contact its depth F / k reached 0 a few steps early, Drake reports a
    # point pair only at positive depth, and the object was lost at 0.68 s (the reference
    # check's grace is 0.02 s); at the default 3e4 N/m the pair holds to 0.69 s, a row
    # inside the grace (reports/engines/drake-tangent/trace_frictionless.txt; max |du|
    # 0.000 deg, default-all.json, sample 0)
    sc = scenario("frictionless-triangle", 0.002)
    err, _ = errors(sc)
    assert err["u_max_deg"] < 0.01
    with pytest.raises(pushpose.BackendError, match="lost the object"):
        pushpose.make_backend("drake", finger_stiffness=1e5).run(sc)
