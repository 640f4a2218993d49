"""MuJoCo backend: a disc or ellipse finger pushing an object on distributed support points.

The model is built in code with :class:`mujoco.MjSpec` (:func:`build_spec`, :func:`build_model`):

* **Object**: a body on x and y slide joints and a z hinge, its origin at the area centroid,
  so its ``qpos`` is the pose (x, y, theta). Its side walls, held clear of the floor at the
  height of the finger, are one convex mesh, a prism of the polygon. An ellipse is by
  default MuJoCo's ellipsoid primitive with the same semi-axes, which the finger's side
  touches at its equator: its contact normal is the ellipse's (u agrees with the normal
  at s to 1e-5 deg, and with the analytic backend to 0.06 deg on ``disc-ellipse``). The
  prism of the 128-gon of :func:`pushpose.engines.support.engine_outline`
  (``ellipse_walls = "mesh"``) puts u off by up to 0.9 deg: each facet has one normal.
  The walls collide with the finger and nothing else.
* **Support**, ``support = "feet"`` (default): the N weighted points of
  :func:`pushpose.engines.support.support_points`, each a small sphere on its *own* child
  body with a vertical slide joint and mass ``m w_i``. A foot's time-averaged load is then
  its own weight whatever the object does, so the pressure stays uniform; the object body
  keeps the rest of the inertia, so the total inertia about the centroid is ``m eta^2`` and
  the total mass ``m`` (plus the 1e-6 m MuJoCo needs on a moving body).
  A non-uniform support pressure (``[plane.pressure]``) only changes the points and weights
  (:func:`pushpose.engines.support.pressure_support`); a linear density also moves the
  object body's ``ipos`` to the centre of mass, with the inertia about it. When the feet's
  own inertia about the centre of mass would exceed the object's (a tripod with legs near
  the rim), the feet get the masses ``kappa m w_i`` (kappa < 1, the object body the rest)
  and each a constant downward force ``(1 - kappa) m w_i g`` on its slide (an actuator with
  a constant bias; MuJoCo ignores a negative ``gravcomp``), so each foot still presses with
  ``m w_i g``.
  ``support = "spheres"`` is the naive recipe, kept to show why: the same spheres rigid on
  the object body (which then gets a vertical slide). Rigidly connected soft contacts share
  normal force as the solver likes, and it loads the fastest-sliding spheres: a spinning
  square's friction torque comes out 55 % too high, and u on the Figure 5 triangle ends up
  65 deg off.
* **Support contacts** are explicit floor-sphere pairs, with friction ``plane.mu``, condim 3
  (1 on a frictionless plane), the ``cone`` setting, normal time constant
  ``support_solref`` and friction time constant ``support_friction_solref`` (default
  ``2 dt``). MuJoCo's friction is a velocity servo clipped by the cone: a point sliding
  slower than about ``mu g tau`` feels viscous rather than Coulomb friction, so tau is as
  small as MuJoCo allows. Friction wrench error with the twist held fixed (N = 243, dt = 1
  ms): 8 % at 3 mm/s slip, 2 % at 1 cm/s, under 1 % from 3 cm/s; with tau = 5 ms instead it
  was 43 % / 5 % / 2 %. Sliding feet still hop (soft elliptic cones push sliding contacts
  apart), together when the object translates: the total load swings by +-35 % over 10 ms,
  its average is right (foot loads within 0.4 % of their weights over 0.5 s).
* **Finger**: a heavy body (``finger_mass``) on x and y slides whose velocity is set before
  every step to ``(p(t + h) - q) / h``, the prescribed position one step ahead minus where it
  is: with semi-implicit Euler the position after the step is the prescribed one up to
  ``h^2 F / M`` (tracking error about 1e-10 m). A disc is a vertical cylinder of its radius,
  taller than the walls, so it meets them with its side (a line contact, reported as two
  points, averaged); an ellipse finger is an ellipsoid with its semi-axes, turned by the
  finger angle and touching at its equator (against the analytic backend on
  ``ellipse-ellipse``: u within 0.08 deg). Line fingers are not modelled. Finger and walls
  both have condim 1 and friction 0 when ``contact.mu == 0``, else condim 3 with friction
  ``contact.mu``; the contact itself is the explicit pair ``finger_walls`` with the same
  condim and friction (MuJoCo then skips the dynamic one), because only a pair takes a
  friction time constant. Margins are 0. A frictionless push is bit-for-bit what it was
  before the pair.
* **Finger friction** (``contact.mu > 0``; elliptic cone, condim 3, no torsion). MuJoCo's
  friction rows are a velocity servo ``a_t = -b v_t`` (``b = 2 / tau``, no position term)
  clipped by the soft cone, and the two ways this goes wrong pull ``tau`` apart:

  - *Sliding contacts are pushed apart.* On the cone the convex soft-contact solution
    leaves a separating normal residual of about ``mu_c |b v_slip|`` (the Anitescu-type
    relaxation of complementarity). With the normal rows' 5 ms for the friction rows too,
    that was the failure on the mu_c = 0.213 Figure 5 sweep: where the disc slid fast
    (slip 30-130 mm/s late in the push) it was kicked off and caught again every 5-8
    steps, gaps up to 21-59 um, whole output rows without contact; 36 of 61 samples lost
    the object (t = 0.8-1 s). It is not the vertical friction direction (the walls have no
    vertical dof: that Jacobian row is zero) nor the two-point line contact; ``impratio``
    1 shrank the gaps but the contact still chattered (in contact on 20-40 % of the late
    steps), 100 and 300 were no better than 30, ``solimp`` (0.5-0.99) and 10 noslip
    iterations cut the lost rows by at most 40 %, a stiffer normal (2 ms) made it worse,
    a softer one still lost rows at 20 ms (penetrating 0.1 mm) and penetrated 0.5 mm at 50.
  - *Sticking contacts creep.* The servo has no ``J' v`` term, so a contact rolling with
    the object (the contact point moves over both surfaces) drifts at about
    ``(J' v)_t / b`` whatever ``impratio`` (30-300 gave the same), on s0 = 8 cm
    0.2 mm/s with 5 ms, 1 mm/s with 20 ms, 3.7 mm/s with 100 ms, and the
    error in u grows over a long stick phase (``hexagon`` with mu_c = 0.213, 0.57 s of
    stick: u_max 0.03 / 0.30 deg with 5 / 20 ms).

  One constant tau trades the two: 10 ms still lost 5 non-sensitive samples, 20 ms kept
  them all (u_max 0.17 deg, median 0.085; gaps up to 7 um; the hexagon 0.30), 30 ms and
  more let the creep dominate (0.27 deg; 100 ms: 0.51 on s0 = 8 cm). So the pair's
  friction time constant follows the contact's zone: ``contact_friction_solref`` (5 ms)
  while its force in the step just taken was inside the cone (sticking),
  ``contact_slide_friction_solref`` (30 ms) while on it (sliding; the force there is
  ``mu_c N`` whatever tau, which only sets the spurious separation). Measured on the
  sweep's 45 non-sensitive samples: u_max 0.134 deg at worst, median 0.067 (theta_end
  within 0.13 deg, end position 0.19 mm); no output row without contact, gaps up to 6 um
  (``contact_gap`` is 10), the contact parted on 8-10 % of the steps; ``hexagon``
  0.08, ``ellipse-ellipse`` 0.06, ``disc-ellipse`` 0.09 deg (each with mu_c = 0.213),
  the triangle with mu_c = 0.5 within 0.08. Stick and slide: the engine's per-row mode
  (below) matches the analytic model's on 98 % of the rows more than 20 ms from its
  transitions and sticks on 96 % of its sticking rows; it switches within 7 ms (median;
  27 ms at most) of each analytic transition, but may flicker for a few rows before it
  (the first switch a median 23-38 ms early; with a small sliding b a slow slip is caught
  sooner). A 50 ms sliding tau closes the gaps further (2.8 um) but catches up to 0.12 s
  early.
  The trajectory then carries the analytic model's two columns: ``tangential_force`` (N,
  on the object along the finger tangent z x n) and ``finger_contact``, ``"slide"`` when
  the row's force is on the cone (MuJoCo puts it there to 1e-4), ``"stick"`` inside it,
  ``""`` without contact or before the first step; a row whose contact parted for the step
  keeps the previous mode. Both are one step's force, so they chatter with the contact:
  the normal force of a row is 0 on up to 8 % of the rows, else 0.85-1.7 times the
  analytic one (5-95 %; 2.7 at most), its mean over the push within 3 %.
* **Collision tolerance** ``ccd_tolerance`` is tightened from MuJoCo's 1e-6: with it the
  mesh-cylinder contact at near-zero depth now and then came back with a normal turned by
  about 120 deg, a push in a wrong direction, which cost 3.2 deg of u on the triangle
  pushed from s0 = 3 cm.

Defaults, chosen by measurement on the Figure 5 triangle. Against an independent rigid
edge-contact model with exact Coulomb friction (the 50 of its 61 sweep samples whose contact
stays on one edge): max |u error| 0.14 deg, median 0.10, against a 2000-point quadrature;
against the same 243 support points the engine alone is within 0.04 deg, so the rest is
the support quadrature (0.47 deg with N = 75, 0.27 with 147, 0.13 with 243). Against the
analytic backend over all 61 samples (vertex modes and slipping off a vertex included):
u_max 0.39 deg at worst (where the disc rolls round a vertex at about 1 deg/ms), median
0.12; theta_end within 0.16 deg, end position within 0.14 mm; contact and loss of contact
on the same rows. N = 512 only brought the median to 0.05 at twice the cost. dt from 0.5 to
2 ms, impratio 1 to 100 and support_solref 5 to 10 ms changed little. Penetration stays
about 10 um or less; a 1 s push takes about 0.3-0.4 s (1000 steps at about 5000 steps/s
with N = 243, plus read-out).

Read-out timing: after ``mj_step`` the positions are those at the end of the step while the
contacts and forces in ``data`` were computed at its start. Each output row is therefore
read after an ``mj_forward`` at the row's own state (the finger velocity already set for
the coming step; ``mj_forward`` does not write the warm start, so this changes nothing),
and the per-step checks (penetration, missed contacts) use the contacts of the step just
taken, which belong to its start.

Importing this module imports MuJoCo; ``import pushpose`` never does (the registry loads it
by name).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from pushpose.engines.common import REFERENCE_CHECK, EngineSimulator
from pushpose.engines.support import engine_outline, pressure_support
from pushpose.errors import BackendError
from pushpose.geometry import (
    DiscFinger,
    EllipseFinger,
    EllipseShape,
    Finger,
    ObjectShape,
    PolygonShape,
    initial_pose,
    make_finger,
    make_object,
)
from pushpose.motion import FingerMotion
from pushpose.pressure import SupportPressure, scenario_pressure
from pushpose.scenario import Scenario
from pushpose.simulator import Setting
from pushpose.trajectory import Event, Trajectory, output_grid

__all__ = [
    "SETTINGS",
    "MujocoModel",
    "MujocoSimulator",
    "build_model",
    "build_spec",
    "settle",
    "support_normal_forces",
]

Array = NDArray[np.float64]

# Heights (m): the object's body frame above the floor, and the wall prism's half-height
# about it. The finger cylinder's half-height is larger, so it touches the walls with its
# side only. Heights do not enter the planar dynamics (no tilting degrees of freedom).
BODY_Z = 0.02
WALL_HALF = 0.005
FINGER_HALF = 0.01
#: A finger contact whose tangential force reaches this fraction of mu_c N is sliding.
SLIDE_RATIO = 0.999
#: Radius of a support sphere, m (it only sets where the floor contact is).
SUPPORT_RADIUS = 1e-3
#: The object body's own mass with "feet", relative to m: the feet carry all of the
#: weight, but MuJoCo needs a positive mass on a moving body.
BODY_MASS_FRACTION = 1e-6
# Collision bits of walls and finger; the floor and the spheres have none (explicit pairs).
_WALL_BITS = (1, 2)  # contype, conaffinity
_FINGER_BITS = (2, 1)

SETTINGS: tuple[Setting, ...] = (
    Setting(
        "dt", 1e-3, "s", "time step (shortened where needed so output times fall on steps)", minimum=1e-6
    ),
    Setting(
        "support",
        "feet",
        "",
        "support recipe: 'feet' (each support sphere on its own "
        "vertical slide) or 'spheres' (naive: all spheres rigid on the object)",
        choices=("feet", "spheres"),
    ),
    Setting(
        "support_points",
        256,
        "",
        "requested number of support points (the actual N is in meta['support_points'])",
        minimum=1,
    ),
    Setting(
        "ellipse_walls",
        "ellipsoid",
        "",
        "an ellipse's walls: 'ellipsoid' (MuJoCo's "
        "smooth primitive, touched at its equator) or 'mesh' (prism of the 128-gon, "
        "whose facets put u off by up to 1 deg)",
        choices=("ellipsoid", "mesh"),
    ),
    Setting(
        "cone",
        "elliptic",
        "",
        "friction cone ('pyramidal' is anisotropic)",
        choices=("elliptic", "pyramidal"),
    ),
    Setting("impratio", 30.0, "", "ratio of frictional to normal constraint impedance", minimum=1.0),
    Setting(
        "support_solref",
        0.005,
        "s",
        "time constant of the support contacts' normal rows (critically damped)",
        minimum=1e-6,
    ),
    Setting(
        "support_friction_solref",
        0.0,
        "s",
        "time constant of the support contacts' "
        "friction rows; 0 means 2 dt, the smallest MuJoCo allows (larger: more viscous)",
        minimum=0.0,
    ),
    Setting(
        "contact_solref",
        0.005,
        "s",
        "time constant of the finger-object contact (critically damped)",
        minimum=1e-6,
    ),
    Setting(
        "contact_friction_solref",
        0.005,
        "s",
        "time constant of the finger contact's friction rows while it sticks (contact.mu > 0); "
        "larger: a sticking contact creeps",
        minimum=1e-6,
    ),
    Setting(
        "contact_slide_friction_solref",
        0.03,
        "s",
        "the same while it slides (its force on the friction cone in the step before); "
        "smaller: a sliding contact chatters apart; 0 means contact_friction_solref throughout",
        minimum=0.0,
    ),
    Setting("iterations", 100, "", "constraint solver (Newton) iterations", minimum=1),
    Setting("tolerance", 1e-10, "", "constraint solver tolerance", minimum=0.0),
    Setting(
        "ccd_tolerance",
        1e-12,
        "m",
        "convex collision (GJK/EPA) tolerance; MuJoCo's 1e-6 gives wrong normals at near-zero depth",
        minimum=0.0,
    ),
    Setting("ccd_iterations", 200, "", "convex collision iterations", minimum=1),
    Setting("finger_mass", 1e4, "kg", "mass of the velocity-driven finger body", minimum=1e-6),
    Setting(
        "settle_time",
        0.05,
        "s",
        "time the supports settle under gravity before the push (object and finger held still)",
        minimum=0.0,
    ),
    Setting(
        "max_penetration",
        5e-4,
        "m",
        "fail (kind 'penetration') when the finger penetrates the object deeper",
        minimum=0.0,
    ),
    Setting(
        "contact_gap",
        1e-5,
        "m",
        "a finger-object gap up to this still counts as "
        "contact, with zero force (soft contacts part for a step now and then)",
        minimum=0.0,
    ),
    Setting(
        "vertex_tolerance",
        1e-4,
        "m",
        "a contact point this close to a polygon vertex is reported as 'vertex'",
        minimum=0.0,
    ),
    Setting(
        "lost_contact_steps",
        5,
        "",
        "fail (kind 'lost_contact') when MuJoCo reports no "
        "contact for more steps than this while finger and object overlap by more than "
        "contact_gap (a real separation is reported as contact 'none')",
        minimum=1,
    ),
    Setting(
        "max_speed",
        10.0,
        "m/s",
        "fail (kind 'unstable') when the object moves faster than this plus the finger's top speed",
        minimum=0.0,
    ),
)

_DEFAULTS = {s.name: s.default for s in SETTINGS}


def _setting(settings: Mapping[str, Any], name: str) -> Any:
    return settings[name] if name in settings else _DEFAULTS[name]


# ---------------------------------------------------------------------------------------
# Model building
# ---------------------------------------------------------------------------------------


@dataclass
class MujocoModel:
    """A compiled push model and where its parts live.

    ``obj_qpos``/``obj_dof``: addresses of the object's x, y, theta joints (consecutive);
    ``z_qpos``: its vertical slide (``"spheres"`` only, else -1); ``finger_qpos``/
    ``finger_dof``: the finger's x, y (-1 without a finger); ``foot_geoms`` (N,) the support
    sphere geom ids and ``foot_qpos`` (N,) the feet's vertical slides (empty for
    ``"spheres"``); ``points`` (N, 2) body frame, m, and ``weights`` (N,) the support points;
    ``finger_pair`` the finger-wall contact pair (-1 without a finger).
    """

    model: mujoco.MjModel
    spec: mujoco.MjSpec
    shape: ObjectShape
    mass: float
    support: str
    points: Array
    weights: Array
    obj_qpos: int
    obj_dof: int
    z_qpos: int
    finger_qpos: int
    finger_dof: int
    floor_geom: int
    wall_geom: int
    finger_geom: int
    foot_geoms: NDArray[np.int_]
    foot_qpos: NDArray[np.int_]
    finger_pair: int = -1

    @property
    def n_support(self) -> int:
        return len(self.weights)


def _prism_vertices(outline: Array) -> Array:
    lo = np.column_stack([outline, np.full(len(outline), -WALL_HALF)])
    hi = np.column_stack([outline, np.full(len(outline), WALL_HALF)])
    return np.vstack([lo, hi])


def _set_inertial(body: Any, mass: float, inertia: list[float], ipos: Array | None = None) -> None:
    body.explicitinertial = True
    body.mass = mass
    body.inertia = inertia
    # an unset (NaN) ipos compiles to the body's own pos in MuJoCo 4.0: set it explicitly
    body.ipos = [0.0, 0.0, 0.0] if ipos is None else [float(ipos[0]), float(ipos[1]), 0.0]
    body.iquat = [1.0, 0.0, 0.0, 0.0]


def build_spec(
    shape: ObjectShape,
    settings: Mapping[str, Any] | None = None,
    *,
    mass: float = 0.1,
    plane_mu: float = 0.3,
    g: float = 9.81,
    finger: Finger | float | None = None,
    contact_mu: float = 0.0,
    pressure: SupportPressure | None = None,
) -> tuple[mujoco.MjSpec, dict[str, Any]]:
    """The :class:`mujoco.MjSpec` of one push, and the support points and names in it.

    ``settings`` may be partial (missing ones take their defaults). ``finger`` is a
    :class:`~pushpose.geometry.DiscFinger` or :class:`~pushpose.geometry.EllipseFinger`
    (a number is a disc radius); without it no finger is built (to test the support alone).
    ``pressure`` is the resolved support pressure (default uniform).
    """
    settings = settings or {}
    dt = float(_setting(settings, "dt"))
    support = _setting(settings, "support")
    sup_tc = float(_setting(settings, "support_solref"))
    sup_tcf = float(_setting(settings, "support_friction_solref")) or 2.0 * dt
    con_tc = float(_setting(settings, "contact_solref"))
    con_tcf = float(_setting(settings, "contact_friction_solref"))

    spec = mujoco.MjSpec()
    spec.modelname = "pushpose"
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    opt = spec.option
    opt.timestep = dt
    opt.gravity = [0.0, 0.0, -g]
    opt.cone = (
        mujoco.mjtCone.mjCONE_ELLIPTIC
        if _setting(settings, "cone") == "elliptic"
        else mujoco.mjtCone.mjCONE_PYRAMIDAL
    )
    opt.impratio = float(_setting(settings, "impratio"))
    opt.iterations = int(_setting(settings, "iterations"))
    opt.tolerance = float(_setting(settings, "tolerance"))
    opt.ccd_tolerance = float(_setting(settings, "ccd_tolerance"))
    opt.ccd_iterations = int(_setting(settings, "ccd_iterations"))
    opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
    opt.jacobian = mujoco.mjtJacobian.mjJAC_SPARSE
    opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    # keep NaN and divergence visible instead of silently resetting the state
    opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)

    floor = spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 1.0],
        margin=0.0,
        gap=0.0,
    )
    floor.contype, floor.conaffinity = 0, 0

    points, weights = pressure_support(shape, pressure, int(_setting(settings, "support_points")))
    # centre of mass (body frame) and the inertia about it
    com = np.zeros(2) if pressure is None else np.asarray(pressure.com, dtype=float)
    i_total = mass * (shape.gyration_sq if pressure is None else pressure.gyration_sq)

    body = spec.worldbody.add_body(name="object", pos=[0.0, 0.0, BODY_Z])
    body.add_joint(name="obj_x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    body.add_joint(name="obj_y", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0])
    body.add_joint(name="obj_theta", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
    if support == "spheres":
        body.add_joint(name="obj_z", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])

    finger_condim = 1 if contact_mu == 0 else 3
    wall_kw = dict(
        name="walls",
        friction=[contact_mu, 0.0, 0.0],
        condim=finger_condim,
        margin=0.0,
        gap=0.0,
        solref=[con_tc, 1.0],
        rgba=[0.3, 0.5, 0.8, 1.0],
    )
    if isinstance(shape, EllipseShape) and _setting(settings, "ellipse_walls") == "ellipsoid":
        wall = body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=[shape.a, shape.b, WALL_HALF], **wall_kw
        )
    else:
        mesh = spec.add_mesh(name="walls")
        mesh.uservert = _prism_vertices(engine_outline(shape)).ravel().tolist()
        wall = body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="walls", **wall_kw)
    wall.contype, wall.conaffinity = _WALL_BITS

    foot_bodies: list[str] = []
    foot_geoms: list[str] = []
    z_rel = -BODY_Z + SUPPORT_RADIUS  # sphere centres one radius above the floor
    if support == "feet":
        # a foot presses with its own weight; if the feet's inertia about the centre of mass
        # would exceed the object's, they get kappa of their mass and gravcomp 1 - 1/kappa
        d = points - com
        i_full = float(mass * (weights * ((d * d).sum(1) + 0.4 * SUPPORT_RADIUS**2)).sum())
        kappa = 1.0 if i_full < i_total else 0.5 * i_total / i_full
        i_feet = 0.0
        for i, (p, w) in enumerate(zip(points, weights, strict=True)):
            mi = mass * w * kappa if kappa < 1.0 else mass * w
            ii = 0.4 * mi * SUPPORT_RADIUS**2
            dp = p - com
            i_feet += mi * float(dp @ dp) + ii
            fb = body.add_body(name=f"foot{i}", pos=[p[0], p[1], z_rel])
            _set_inertial(fb, mi, [ii, ii, ii])
            fb.add_joint(name=f"foot{i}_z", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
            if kappa < 1.0:  # the rest of the foot's load: a constant force down its slide
                act = spec.add_actuator(
                    name=f"foot{i}_load", target=f"foot{i}_z", trntype=mujoco.mjtTrn.mjTRN_JOINT
                )
                act.gaintype = mujoco.mjtGain.mjGAIN_FIXED
                act.gainprm[0] = 0.0
                act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
                act.biasprm[0] = -(1.0 - kappa) * mass * w * g
            geom = fb.add_geom(
                name=f"foot{i}",
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[SUPPORT_RADIUS, 0, 0],
                margin=0.0,
                gap=0.0,
            )
            geom.contype, geom.conaffinity = 0, 0
            foot_bodies.append(fb.name)
            foot_geoms.append(geom.name)
        body_mass = BODY_MASS_FRACTION * mass + (1.0 - kappa) * mass
        izz = i_total - i_feet
        if izz <= 0:  # a midpoint rule always leaves some: never compile a wrong model
            raise BackendError("support points carry more inertia than the object", kind="numerical")
    else:
        body_mass = mass
        izz = i_total
        for i, p in enumerate(points):
            geom = body.add_geom(
                name=f"foot{i}",
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[SUPPORT_RADIUS, 0, 0],
                pos=[p[0], p[1], z_rel],
                margin=0.0,
                gap=0.0,
            )
            geom.contype, geom.conaffinity = 0, 0
            foot_geoms.append(geom.name)
    _set_inertial(body, body_mass, [0.5 * izz, 0.5 * izz, izz], com if np.any(com != 0.0) else None)

    for gname in foot_geoms:
        spec.add_pair(
            name=f"support_{gname}",
            geomname1="floor",
            geomname2=gname,
            condim=3 if plane_mu > 0 else 1,
            friction=[plane_mu, plane_mu, 0.0, 0.0, 0.0],
            solref=[sup_tc, 1.0],
            solreffriction=[sup_tcf, 1.0],
            margin=0.0,
            gap=0.0,
        )

    if finger is not None:
        if not isinstance(finger, Finger):
            finger = DiscFinger(radius=float(finger))
        fm = float(_setting(settings, "finger_mass"))
        fb = spec.worldbody.add_body(name="finger", pos=[0.0, 0.0, BODY_Z])
        _set_inertial(fb, fm, [fm * 0.01**2] * 3)  # rotational inertia unused: no hinge
        fb.add_joint(name="finger_x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
        fb.add_joint(name="finger_y", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0])
        finger_kw = dict(
            name="finger",
            friction=[contact_mu, 0.0, 0.0],
            condim=finger_condim,
            margin=0.0,
            gap=0.0,
            solref=[con_tc, 1.0],
            rgba=[0.8, 0.3, 0.3, 1.0],
        )
        if isinstance(finger, DiscFinger):
            fg = fb.add_geom(
                type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[finger.radius, FINGER_HALF, 0.0], **finger_kw
            )
        elif isinstance(finger, EllipseFinger):
            half = 0.5 * finger.angle
            fg = fb.add_geom(
                type=mujoco.mjtGeom.mjGEOM_ELLIPSOID,
                size=[finger.a, finger.b, FINGER_HALF],
                quat=[math.cos(half), 0.0, 0.0, math.sin(half)],
                **finger_kw,
            )
        else:
            raise BackendError(f"the mujoco backend has no {finger.kind} finger", kind="numerical")
        fg.contype, fg.conaffinity = _FINGER_BITS
        # the finger contact as an explicit pair (MuJoCo then skips the filter's dynamic
        # one), for its friction time constant: geoms have no solreffriction
        spec.add_pair(
            name="finger_walls",
            geomname1="finger",
            geomname2="walls",
            condim=finger_condim,
            friction=[contact_mu, contact_mu, 0.0, 0.0, 0.0],
            solref=[con_tc, 1.0],
            solreffriction=[con_tcf, 1.0],
            margin=0.0,
            gap=0.0,
        )

    info = {
        "points": points,
        "weights": weights,
        "foot_geoms": foot_geoms,
        "foot_bodies": foot_bodies,
        "support": support,
    }
    return spec, info


def build_model(
    shape: ObjectShape,
    settings: Mapping[str, Any] | None = None,
    *,
    mass: float = 0.1,
    plane_mu: float = 0.3,
    g: float = 9.81,
    finger: Finger | float | None = None,
    contact_mu: float = 0.0,
    pressure: SupportPressure | None = None,
) -> MujocoModel:
    """Build and compile the push model; the arguments are those of :func:`build_spec`."""
    spec, info = build_spec(
        shape,
        settings,
        mass=mass,
        plane_mu=plane_mu,
        g=g,
        finger=finger,
        contact_mu=contact_mu,
        pressure=pressure,
    )
    try:
        model = spec.compile()
    except Exception as exc:  # MuJoCo raises ValueError with the compiler's message
        raise BackendError(f"MuJoCo could not compile the model: {exc}", kind="numerical") from exc

    def jid(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    def gid(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)

    jx = jid("obj_x")
    has_finger = finger is not None
    fx = jid("finger_x") if has_finger else -1
    jz = jid("obj_z") if info["support"] == "spheres" else -1
    return MujocoModel(
        model=model,
        spec=spec,
        shape=shape,
        mass=mass,
        support=info["support"],
        points=info["points"],
        weights=info["weights"],
        obj_qpos=int(model.jnt_qposadr[jx]),
        obj_dof=int(model.jnt_dofadr[jx]),
        z_qpos=int(model.jnt_qposadr[jz]) if jz >= 0 else -1,
        finger_qpos=int(model.jnt_qposadr[fx]) if has_finger else -1,
        finger_dof=int(model.jnt_dofadr[fx]) if has_finger else -1,
        floor_geom=gid("floor"),
        wall_geom=gid("walls"),
        finger_geom=gid("finger") if has_finger else -1,
        foot_geoms=np.array([gid(n) for n in info["foot_geoms"]], dtype=int),
        foot_qpos=np.array([int(model.jnt_qposadr[jid(f"{b}_z")]) for b in info["foot_bodies"]], dtype=int),
        finger_pair=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PAIR, "finger_walls") if has_finger else -1,
    )


def settle(pm: MujocoModel, data: mujoco.MjData, duration: float) -> None:
    """Let the supports sink to equilibrium with the object and finger held still.

    Afterwards the vertical coordinates keep their settled values, the planar ones are
    restored, every velocity is zero, the time is 0 and ``mj_forward`` has run.
    """
    m = pm.model
    oq, od = pm.obj_qpos, pm.obj_dof
    q_planar = data.qpos[oq : oq + 3].copy()
    fq, fd = pm.finger_qpos, pm.finger_dof
    q_finger = data.qpos[fq : fq + 2].copy() if fq >= 0 else None
    for _ in range(math.ceil(duration / m.opt.timestep - 1e-9)):
        data.qvel[od : od + 3] = 0.0
        if q_finger is not None:
            data.qvel[fd : fd + 2] = 0.0
        mujoco.mj_step(m, data)
    data.qpos[oq : oq + 3] = q_planar
    if q_finger is not None:
        data.qpos[fq : fq + 2] = q_finger
    data.qvel[:] = 0.0
    data.time = 0.0
    mujoco.mj_forward(m, data)


def support_normal_forces(pm: MujocoModel, data: mujoco.MjData) -> Array:
    """Normal force (N) on each support sphere from the contacts in ``data``, shape (N,)."""
    out = np.zeros(pm.n_support)
    index = {int(g): i for i, g in enumerate(pm.foot_geoms)}
    f6 = np.zeros(6)
    geoms = data.contact.geom[: data.ncon]
    for k in range(data.ncon):
        for g in geoms[k]:
            i = index.get(int(g))
            if i is not None:
                mujoco.mj_contactForce(pm.model, data, k, f6)
                out[i] += f6[0]
    return out


# ---------------------------------------------------------------------------------------
# Failure detection
# ---------------------------------------------------------------------------------------

_BAD_WARNINGS = (
    (mujoco.mjtWarning.mjWARN_BADQACC, "nan"),
    (mujoco.mjtWarning.mjWARN_BADQVEL, "nan"),
    (mujoco.mjtWarning.mjWARN_BADQPOS, "nan"),
    (mujoco.mjtWarning.mjWARN_CONTACTFULL, "unstable"),
    (mujoco.mjtWarning.mjWARN_CNSTRFULL, "unstable"),
)


def check_health(pm: MujocoModel, data: mujoco.MjData, t: float, speed_limit: float) -> None:
    """Raise :class:`BackendError` on MuJoCo warnings, a non-finite state or a runaway object.

    ``kind`` is ``"nan"`` for bad or non-finite values, ``"unstable"`` for full contact or
    constraint buffers and for an object faster than ``speed_limit`` (m/s).
    """
    for warning, kind in _BAD_WARNINGS:
        if data.warning[warning].number > 0:
            raise BackendError(f"MuJoCo raised {warning.name} by t = {t:.6g} s", kind=kind, t=t)
    if not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
        raise BackendError(f"the MuJoCo state is not finite at t = {t:.6g} s", kind="nan", t=t)
    od = pm.obj_dof
    speed = math.hypot(data.qvel[od], data.qvel[od + 1])
    if speed > speed_limit:
        raise BackendError(
            f"object speed {speed:.3g} m/s exceeds {speed_limit:.3g} m/s at t = {t:.6g} s",
            kind="unstable",
            t=t,
        )


class ContactWatch:
    """Per-step watch on the finger contact: decides when a missing contact is a failure.

    A push may lose contact for real (the object slides away, or the disc slips past a
    vertex while still accelerating: the Figure 5 triangle does so for s0 near a vertex),
    and those rows are reported with contact ``"none"``. What an engine must not do is lose
    an object the finger is still pushing into: MuJoCo reporting no contact while finger
    and object overlap by more than ``tolerance`` (m) for more than ``limit`` steps in a
    row raises :class:`BackendError` with kind ``"lost_contact"``.
    """

    def __init__(self, limit: int, tolerance: float):
        self.limit = limit
        self.tolerance = tolerance
        self.missed = 0

    def update(self, t: float, in_contact: bool, gap: float) -> None:
        """Record one step: ``gap`` is the finger-object distance (m; < 0 overlap)."""
        if in_contact or gap >= -self.tolerance:
            self.missed = 0
            return
        self.missed += 1
        if self.missed > self.limit:
            raise BackendError(
                f"MuJoCo lost the object at t = {t:.6g} s: no contact for {self.missed} "
                f"steps while the finger overlaps it by {-gap:.3g} m",
                kind="lost_contact",
                t=t,
            )


# ---------------------------------------------------------------------------------------
# The backend
# ---------------------------------------------------------------------------------------


class MujocoSimulator(EngineSimulator):
    """A push in MuJoCo: a velocity-driven heavy finger, the object on sliding feet."""

    name = "mujoco"
    settings = (*SETTINGS, REFERENCE_CHECK)

    @classmethod
    def version(cls) -> str:
        return str(mujoco.__version__)

    def unsupported(self, scenario: Scenario) -> str | None:
        if scenario.finger.shape not in ("disc", "ellipse"):
            return "the mujoco backend models disc and ellipse fingers only"
        return None

    def _simulate(self, scenario: Scenario, settings: Mapping[str, Any]) -> Trajectory:
        obj = make_object(scenario.object, file=scenario.source)
        finger = make_finger(scenario.finger)
        pm = build_model(
            obj,
            settings,
            mass=scenario.object.mass,
            plane_mu=scenario.plane.mu,
            g=scenario.plane.g,
            finger=finger,
            contact_mu=scenario.contact.mu,
            pressure=scenario_pressure(scenario, obj),
        )
        return _PushRun(pm, scenario, obj, finger, settings).run()

    def recipe(self) -> str:
        """The modelling recipe of this instance's settings, e.g. "MuJoCo feet, elliptic cone"."""
        st = self.instance_settings
        support = {"feet": "feet", "spheres": "spheres rigid on the object (naive)"}[st["support"]]
        walls = ", ellipses as 128-gon meshes" if st["ellipse_walls"] == "mesh" else ""
        return f"MuJoCo {support}, {st['cone']} cone{walls}"


class _PushRun:
    """One push on a compiled model: stepping, read-out and failure checks."""

    def __init__(
        self,
        pm: MujocoModel,
        scenario: Scenario,
        obj: ObjectShape,
        finger: Finger,
        settings: Mapping[str, Any],
    ):
        self.pm, self.scenario, self.obj, self.finger = pm, scenario, obj, finger
        self.settings = settings
        self.m = pm.model
        self.d = mujoco.MjData(self.m)
        self.motion = FingerMotion.from_segments(scenario.motion)
        self.f6 = np.zeros(6)
        self.fromto = np.zeros(6)
        self.gap_max = float(settings["contact_gap"])
        self.vtol = float(settings["vertex_tolerance"])
        self.mu_c = float(scenario.contact.mu)
        self.tcf_stick = float(settings["contact_friction_solref"])
        self.tcf_slide = float(settings["contact_slide_friction_solref"]) or self.tcf_stick
        self.switch_friction = self.mu_c > 0 and pm.finger_pair >= 0 and self.tcf_slide != self.tcf_stick

    # -- contacts ------------------------------------------------------------------------

    def finger_contacts(self, forces: bool = True) -> tuple[int, Array, float, float, float]:
        """Finger-wall contacts in ``data``: (count, mean point (3,), normal force N,
        tangential force N, min dist).

        The forces are those on the object summed over the contact's points (0 unless
        ``forces``): normal along the finger's outward normal n, tangential along z x n
        (the analytic model's finger tangent, so the sign conventions agree).
        """
        d = self.d
        ncon = d.ncon
        if ncon == 0:
            return 0, np.zeros(3), 0.0, 0.0, 0.0
        geoms = d.contact.geom[:ncon]
        wall, fing = self.pm.wall_geom, self.pm.finger_geom
        sel = np.flatnonzero(
            ((geoms[:, 0] == wall) & (geoms[:, 1] == fing)) | ((geoms[:, 0] == fing) & (geoms[:, 1] == wall))
        )
        if len(sel) == 0:
            return 0, np.zeros(3), 0.0, 0.0, 0.0
        normal = tangential = 0.0
        for k in sel if forces else ():
            mujoco.mj_contactForce(self.m, d, int(k), self.f6)
            frame = d.contact.frame[k].reshape(3, 3)  # rows: normal (geom1 -> geom2), tangents
            # the force in the frame acts on geom2; n points from the finger to the walls
            sign = 1.0 if int(geoms[k, 1]) == wall else -1.0
            f_wall = sign * (frame.T @ self.f6[:3])
            n = sign * frame[0]
            normal += float(f_wall @ n)
            tangential += float(f_wall[1] * n[0] - f_wall[0] * n[1])  # f . (z x n)
        return len(sel), d.contact.pos[sel].mean(axis=0), normal, tangential, float(d.contact.dist[sel].min())

    def feature(self, s: float, p_body: Array) -> tuple[str, str]:
        """Contact mode at boundary point ``p_body`` (parameter ``s``) and a label for events.

        A polygon contact within ``vertex_tolerance`` of a vertex is ``"vertex"``, else
        ``"edge"``; labels name the vertex or edge index (``"vertex 1"``, ``"edge 0"``).
        """
        if not isinstance(self.obj, PolygonShape):
            mode = self.obj.mode_at(s)
            return mode, mode
        dist = np.linalg.norm(self.obj.vertices - p_body, axis=1)
        k = int(np.argmin(dist))
        if dist[k] <= self.vtol:
            return "vertex", f"vertex {k}"
        return "edge", f"edge {self.obj.edge_of(s)}"

    # -- the run -------------------------------------------------------------------------

    def run(self) -> Trajectory:
        pm, m, d, sc, st = self.pm, self.m, self.d, self.scenario, self.settings
        oq, fq, fd = pm.obj_qpos, pm.finger_qpos, pm.finger_dof
        u0 = float(self.finger.u_internal(sc.start.u0))
        d.qpos[oq : oq + 3] = initial_pose(self.finger, self.obj, sc.start.s0, u0)
        d.qpos[fq : fq + 2] = 0.0
        if self.switch_friction:  # a push starts in the sticking zone's time constant
            m.pair_solreffriction[pm.finger_pair, 0] = self.tcf_stick
        settle(pm, d, float(st["settle_time"]))

        t_out = output_grid(sc.duration, sc.output_dt)
        n_out = len(t_out)
        self.rows = {
            "finger": np.zeros((n_out, 2)),
            "pose": np.zeros((n_out, 3)),
            "u": np.full(n_out, np.nan),
            "s": np.full(n_out, np.nan),
            "contact": np.empty(n_out, dtype=object),
            "normal_force": np.zeros(n_out),
        }
        if self.mu_c > 0:
            self.rows["tangential_force"] = np.zeros(n_out)
            self.rows["finger_contact"] = np.full(n_out, "", dtype=object)
        self.friction_prev = ""
        self.events: list[Event] = []
        self.u_prev = u0
        self.mode_prev = self.label_prev = "start"
        dt_req = float(st["dt"])
        max_pen = float(st["max_penetration"])
        v_top = float(
            np.max(np.linalg.norm(self.motion.velocity(np.append(self.motion.breaks, t_out)), axis=1))
        )
        speed_limit = float(st["max_speed"]) + v_top
        watch = ContactWatch(int(st["lost_contact_steps"]), self.gap_max)
        fg, wg = pm.finger_geom, pm.wall_geom

        pen_max = 0.0
        track_max = 0.0
        steps = 0
        h = h_min = dt_req
        for i in range(n_out):
            t_a = float(t_out[i])
            if i == n_out - 1:  # the last row: the velocity a next step would get
                d.qvel[fd : fd + 2] = (self.motion.position(t_a + h) - d.qpos[fq : fq + 2]) / h
                self.record(i, t_a)
                break
            span = t_out[i + 1] - t_a
            n_sub = max(1, math.ceil(span / dt_req - 1e-9))
            h = span / n_sub
            m.opt.timestep = h
            h_min = min(h_min, h)
            ts = t_a + h * np.arange(n_sub)
            targets = self.motion.position(ts + h)
            for k in range(n_sub):
                d.qvel[fd : fd + 2] = (targets[k] - d.qpos[fq : fq + 2]) / h
                if k == 0:
                    self.record(i, t_a)
                mujoco.mj_step(m, d)
                steps += 1
                # the contacts in data now describe the start of this step (time ts[k])
                cnt, _pos, f_n, f_t, dmin = self.finger_contacts(forces=self.switch_friction)
                if self.switch_friction and f_n > 0.0:  # the friction time constant for the
                    # next step by this one's zone: on the cone sliding, inside it sticking
                    sliding = abs(f_t) >= SLIDE_RATIO * self.mu_c * f_n
                    m.pair_solreffriction[pm.finger_pair, 0] = self.tcf_slide if sliding else self.tcf_stick
                if cnt:
                    pen = -dmin
                    if pen > pen_max:
                        pen_max = pen
                        if pen > max_pen:
                            raise BackendError(
                                f"the finger penetrates the object by {pen:.3g} m "
                                f"(max_penetration {max_pen:.3g} m) at t = {ts[k]:.6g} s",
                                kind="penetration",
                                t=float(ts[k]),
                            )
                    watch.update(float(ts[k]), True, 0.0)
                else:  # geom poses in data are still those of the step's start
                    gap = mujoco.mj_geomDistance(m, d, fg, wg, 1e-3, None)
                    watch.update(float(ts[k]), False, gap)
                err = math.hypot(*(d.qpos[fq : fq + 2] - targets[k]))
                track_max = max(track_max, err)
            check_health(pm, d, float(t_out[i + 1]), speed_limit)

        r = self.rows
        return Trajectory(
            t=t_out,
            finger=r["finger"],
            pose=r["pose"],
            u=r["u"],
            s=r["s"],
            contact=r["contact"],
            normal_force=r["normal_force"],
            backend="mujoco",
            scenario=sc.name,
            events=tuple(self.events),
            extra={k: r[k] for k in ("tangential_force", "finger_contact") if k in r},
            meta={
                "engine": "mujoco",
                "engine_version": str(mujoco.__version__),
                "penetration_max_m": float(pen_max),
                "tracking_error_max_m": float(track_max),
                "support_points": int(pm.n_support),
                "support": pm.support,
                "support_pressure": scenario_pressure(sc, self.obj).kind,
                "steps": int(steps),
                "dt_min_s": float(h_min),
            },
        )

    def record(self, i: int, t: float) -> None:
        """Fill output row ``i`` (time ``t``) from the current state, after an ``mj_forward``.

        Called with the finger velocity already set for the coming step, so the normal force
        is the one the engine applies over that step.
        """
        pm, m, d, sc, r = self.pm, self.m, self.d, self.scenario, self.rows
        mujoco.mj_forward(m, d)
        oq, fq = pm.obj_qpos, pm.finger_qpos
        fpos = d.qpos[fq : fq + 2].copy()
        x, y, th = (float(v) for v in d.qpos[oq : oq + 3])
        r["finger"][i] = fpos
        r["pose"][i] = (x, y, math.degrees(th))
        cnt, pos, force, tangential, _ = self.finger_contacts()
        if cnt == 0:
            gap = mujoco.mj_geomDistance(
                m, d, pm.finger_geom, pm.wall_geom, 2 * self.gap_max + 1e-9, self.fromto
            )
            if gap <= self.gap_max:
                cnt, pos, force, tangential = 1, 0.5 * (self.fromto[:3] + self.fromto[3:]), 0.0, 0.0
        r["normal_force"][i] = force if cnt else 0.0
        if self.mu_c > 0:
            self.record_friction(i, cnt, force, tangential)
        if i == 0:  # the initial state, as the scenario defines it
            s0 = sc.start.s0
            r["u"][i], r["s"][i] = sc.start.u0, s0
            r["contact"][i], self.label_prev = self.feature(s0, self.obj.point(s0))
            self.mode_prev = r["contact"][i]
            return
        if cnt == 0:
            r["contact"][i] = "none"
            if self.mode_prev != "none":
                self.events.append(Event(t, "contact_lost", f"{self.label_prev} -> none"))
            self.mode_prev = "none"
            return
        u = float(self.finger.u_of_point(pos[:2] - fpos))
        u = self.u_prev + math.remainder(u - self.u_prev, 2 * math.pi)
        self.u_prev = u
        c, s_ = math.cos(th), math.sin(th)
        dx, dy = pos[0] - x, pos[1] - y
        p_body = np.array([c * dx + s_ * dy, -s_ * dx + c * dy])
        s_val = float(self.obj.s_of_point(p_body))
        mode, label = self.feature(s_val, p_body)
        r["u"][i] = math.degrees(u)
        r["s"][i] = s_val
        r["contact"][i] = mode
        if self.mode_prev == "none":
            self.events.append(Event(t, "recontact", f"none -> {label}"))
        elif self.mode_prev != mode:
            self.events.append(Event(t, f"{self.mode_prev}_to_{mode}", f"{self.label_prev} -> {label}"))
        self.mode_prev, self.label_prev = mode, label

    def record_friction(self, i: int, cnt: int, normal: float, tangential: float) -> None:
        """The finger-contact friction columns of row ``i`` (``contact.mu > 0`` only).

        ``tangential_force`` (N, on the object along the finger tangent z x n, as the
        analytic model's) and ``finger_contact``: ``"slide"`` when the force is on the
        friction cone (MuJoCo's sliding zone puts it there to 1e-4), ``"stick"`` inside it,
        ``""`` without contact. A row whose contact has parted for the step (a gap within
        ``contact_gap``, no force) keeps the previous row's mode.
        """
        r = self.rows
        r["tangential_force"][i] = tangential if cnt else 0.0
        if not cnt:
            mode = ""
        elif normal > 0.0:
            mode = "slide" if abs(tangential) >= SLIDE_RATIO * self.mu_c * normal else "stick"
        else:
            mode = self.friction_prev
        r["finger_contact"][i] = mode
        self.friction_prev = mode
