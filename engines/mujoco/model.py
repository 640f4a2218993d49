"""Building the MuJoCo model of one push with :class:`mujoco.MjSpec`, and settling its supports.

See :mod:`pushpose.engines.mujoco` for the construction (object, feet, finger, contact pairs).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from pushpose.engines.model_cache import ModelCache
from pushpose.engines.support import engine_outline, pressure_support
from pushpose.errors import BackendError
from pushpose.geometry import DiscFinger, EllipseFinger, EllipseShape, Finger, ObjectShape
from pushpose.pressure import SupportPressure

from .settings import (
    BODY_MASS_FRACTION,
    BODY_Z,
    FINGER_BITS,
    FINGER_HALF,
    SUPPORT_RADIUS,
    WALL_BITS,
    WALL_HALF,
    setting_value,
)

__all__ = ["MujocoModel", "build_model", "build_spec", "cached_model", "settle", "support_normal_forces"]

Array = NDArray[np.float64]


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
    dt = float(setting_value(settings, "dt"))
    support = setting_value(settings, "support")
    sup_tc = float(setting_value(settings, "support_solref"))
    sup_tcf = float(setting_value(settings, "support_friction_solref")) or 2.0 * dt
    con_tc = float(setting_value(settings, "contact_solref"))
    con_tcf = float(setting_value(settings, "contact_friction_solref"))

    spec = mujoco.MjSpec()
    spec.modelname = "pushpose"
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    opt = spec.option
    opt.timestep = dt
    opt.gravity = [0.0, 0.0, -g]
    opt.cone = (
        mujoco.mjtCone.mjCONE_ELLIPTIC
        if setting_value(settings, "cone") == "elliptic"
        else mujoco.mjtCone.mjCONE_PYRAMIDAL
    )
    opt.impratio = float(setting_value(settings, "impratio"))
    opt.iterations = int(setting_value(settings, "iterations"))
    opt.tolerance = float(setting_value(settings, "tolerance"))
    opt.ccd_tolerance = float(setting_value(settings, "ccd_tolerance"))
    opt.ccd_iterations = int(setting_value(settings, "ccd_iterations"))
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

    points, weights = pressure_support(shape, pressure, int(setting_value(settings, "support_points")))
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
    if isinstance(shape, EllipseShape) and setting_value(settings, "ellipse_walls") == "ellipsoid":
        wall = body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=[shape.a, shape.b, WALL_HALF], **wall_kw
        )
    else:
        mesh = spec.add_mesh(name="walls")
        mesh.uservert = _prism_vertices(engine_outline(shape)).ravel().tolist()
        wall = body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="walls", **wall_kw)
    wall.contype, wall.conaffinity = WALL_BITS

    foot_bodies: list[str] = []
    foot_geoms: list[str] = []
    z_rel = -BODY_Z + SUPPORT_RADIUS  # sphere centres one radius above the floor
    if support == "feet":
        # a foot presses with its own weight; if the feet's inertia about the centre of mass
        # would exceed the object's, they get kappa of their mass and gravcomp 1 - 1/kappa
        d = points - com
        i_full = float(mass * (weights * ((d * d).sum(1) + 0.4 * SUPPORT_RADIUS**2)).sum())
        kappa = 1.0 if i_full < i_total else 0.5 * i_total / i_full
        kappa = min(kappa, float(setting_value(settings, "foot_mass_fraction")))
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
        fm = float(setting_value(settings, "finger_mass"))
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
        fg.contype, fg.conaffinity = FINGER_BITS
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


#: How many compiled models cached_model keeps (an N = 4096 model is tens of MB).
MODEL_CACHE_SIZE = 4
#: Compiled push models of this process by content key, most recent last (see cached_model).
_MODELS: ModelCache[MujocoModel] = ModelCache(MODEL_CACHE_SIZE)


def _private_copy(pm: MujocoModel) -> MujocoModel:
    """``pm`` with its own copy of the compiled model (``mj_copyModel``)."""
    return replace(pm, model=copy.copy(pm.model))


cached_model = _MODELS.cached(
    build_model,
    _private_copy,
    "cached_model",
    """:func:`build_model` (its signature), compiled once per process for each distinct
    content of its arguments (the pickled shape, finger, pressure, every setting and the
    numbers, defaults filled in: :meth:`~pushpose.engines.model_cache.ModelCache.cached`)
    and handed out as a private copy (``mj_copyModel``), so a push that changes its model
    (the time step, the finger's friction time constant) leaves the cached one as compiled.
    The samples of a sweep share one model: building it (N bodies and contact pairs, then
    MuJoCo's compiler) costs as much as a tenth of the push.""",
)


def settle(pm: MujocoModel, data: mujoco.MjData, duration: float) -> int:
    """Let the supports sink to equilibrium with the object and finger held still for
    ``duration`` (s) of ``mj_step``; returns the number of steps taken.

    Afterwards the vertical coordinates keep their settled values, the planar ones are
    restored, every velocity is zero, the time is 0 and ``mj_forward`` has run.
    """
    m = pm.model
    oq, od = pm.obj_qpos, pm.obj_dof
    q_planar = data.qpos[oq : oq + 3].copy()
    fq, fd = pm.finger_qpos, pm.finger_dof
    q_finger = data.qpos[fq : fq + 2].copy() if fq >= 0 else None
    n = math.ceil(duration / m.opt.timestep - 1e-9)
    for _ in range(n):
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
    return n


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
