"""MuJoCo's light feet (``foot_mass_fraction``): the same loads, less hopping.

MuJoCo's convex contact solve gives a sliding contact a separating normal velocity of about
mu |v_t| (measured median ratio 0.88 on the tripod's sample 3,
reports/engines/mujoco-foot-hop/README.md), so a sliding foot is launched and falls back
under its load per unit mass. ``foot_mass_fraction`` = kappa keeps kappa of a foot's share
of the mass on the foot and makes up its load with a constant force down its slide, so the
load per unit foot mass is g / kappa and the foot lands sooner.

Oracles: the model's mass and inertia (exact), each foot's time-averaged load m g w_i
(statics), and the analytic model on the tripod sweep (three feet, where the hops do not
average out).
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

import pushpose
from pushpose.engines import mujoco as mb
from pushpose.geometry import PolygonShape, make_object
from pushpose.registry import make_backend
from pushpose.studies.compare import agreement

ROOT = Path(__file__).resolve().parents[1]
MASS, MU, G = 0.1, 0.3, 9.81
SQUARE = PolygonShape(np.array([[-0.03, -0.03], [0.03, -0.03], [0.03, 0.03], [-0.03, 0.03]]))


def test_light_feet_keep_the_objects_mass_and_inertia():
    obj = make_object(pushpose.load_scenario(ROOT / "scenarios" / "figure5-triangle.toml").object)
    pm = mb.build_model(obj, {"support_points": 64, "foot_mass_fraction": 0.01}, mass=MASS, finger=0.01)
    d = mujoco.MjData(pm.model)
    mujoco.mj_forward(pm.model, d)
    M = np.zeros((pm.model.nv, pm.model.nv))
    mujoco.mj_fullM(pm.model, d, M)
    o = pm.obj_dof
    assert M[o, o] == pytest.approx(MASS, rel=2e-6)
    assert M[o + 2, o + 2] == pytest.approx(MASS * obj.gyration_sq, rel=1e-9)
    masses = pm.model.body_mass[pm.model.geom_bodyid[pm.foot_geoms]]
    assert np.allclose(masses, 0.01 * MASS * pm.weights)


def test_light_feet_carry_their_own_weight_on_average():
    """Mean load / (m g w_i) with the square held spinning at 2 rad/s for 0.5 s."""
    pm = mb.build_model(
        SQUARE, {"support_points": 64, "foot_mass_fraction": 0.01}, mass=MASS, plane_mu=MU, g=G
    )
    d = mujoco.MjData(pm.model)
    mb.settle(pm, d, 0.05)
    od = pm.obj_dof
    steps = round(0.5 / pm.model.opt.timestep)
    total = np.zeros(pm.n_support)
    for _ in range(steps):
        d.qvel[od : od + 3] = (0.0, 0.0, 2.0)
        mujoco.mj_step(pm.model, d)
        total += mb.support_normal_forces(pm, d)
    load = total / steps / (MASS * G * pm.weights)
    assert np.all(np.abs(load - 1) < 0.02)  # the bound of the default feet's test


def test_light_feet_bring_the_tripod_to_the_analytic_model():
    """Tripod sweep sample 12, the worst of its sweep with light feet at the default N and
    dt (0.023 deg, reports/engines/mujoco-foot-hop/fm0.01-default.csv), 0.122 deg with the
    default feet (reports/engines/best-recipes/defaults-metrics.csv)."""
    sc = pushpose.load_scenario(ROOT / "scenarios" / "tripod-triangle.toml")
    sample = [s for _, s in sc.samples()][12]
    ref = make_backend("analytic").run(sample).to_dataframe()
    light = agreement(ref, make_backend("mujoco", foot_mass_fraction=0.01).run(sample).to_dataframe())
    heavy = agreement(ref, make_backend("mujoco").run(sample).to_dataframe())
    assert light["u_max_deg"] < 0.05
    assert heavy["u_max_deg"] > 2 * light["u_max_deg"]
