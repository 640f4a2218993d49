"""Building the Drake push model: a MultibodyPlant + SceneGraph diagram (imports pydrake).

Bodies and joints (:func:`build_model`):

* **Object**: a body whose frame is at the area centroid, on a :class:`PlanarJoint` (x, y,
  theta) ``BODY_Z`` above the floor, so its planar coordinates are the pose. Its side walls
  are a convex prism of the outline (an ellipse: Drake's ``Ellipsoid`` with its semi-axes,
  touched at the equator) that only the finger touches.
* **Support**, by ``support``:

  - ``"feet"`` (default): the N weighted points of
    :func:`pushpose.engines.support.pressure_support`, each a small sphere on its own child
    body with a vertical :class:`PrismaticJoint` and mass ``m w_i``, in point contact with a
    rigid half-space. A foot's load is its own weight whatever the object does (when the
    feet's inertia would exceed the object's, as on a tripod, each foot gets ``kappa m w_i``
    and a constant actuator force ``-(1 - kappa) m w_i g`` on its joint); the object body
    keeps the rest of the rotational inertia and a token mass.
  - ``"hydroelastic"``: the object (on a vertical prismatic joint under its planar one)
    carries a rigid plate whose bottom face is the outline in about N triangles
    (:func:`pushpose.engines.drake.meshes.plate_obj`) on a compliant hydroelastic
    half-space. The flat face sinks evenly, so the pressure ``E depth / slab_thickness`` is
    uniform over it; each triangle is one friction point at its centroid. Uniform pressure only.
  - ``"spheres"`` (naive): the spheres welded to the object, a free rigid body (what a
    Drake user gets by default). The push at wall height tilts it and moves weight onto
    the leading spheres.

* **Finger**: a heavy body (``finger_mass``) on its own planar joint whose velocity is set
  before each step (see :mod:`pushpose.engines.drake.backend`); a disc is a vertical
  cylinder taller than the walls, an ellipse an ellipsoid turned by the finger angle.
  Finger and walls have Coulomb friction ``contact.mu`` (Drake combines two coefficients as
  ``2 mu1 mu2 / (mu1 + mu2)``: both get ``mu_c``; a frictionless finger gets 0, the walls 1).
"""

from __future__ import annotations

import logging
import math
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from pydrake.geometry import (
    AddCompliantHydroelasticPropertiesForHalfSpace,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    CollisionFilterDeclaration,
    Convex,
    Cylinder,
    Ellipsoid,
    GeometrySet,
    HalfSpace,
    Mesh,
    ProximityProperties,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlantConfig
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    PlanarJoint,
    PrismaticJoint,
    RotationalInertia,
    SpatialInertia,
    WeldJoint,
)
from pydrake.systems.framework import DiagramBuilder

from pushpose.engines.drake.meshes import plate_obj, prism_obj
from pushpose.engines.drake.quadrature import support_rule
from pushpose.engines.drake.settings import (
    BODY_Z,
    FINGER_HALF,
    PLATE_THICKNESS,
    SUPPORT_RADIUS,
    WALL_HALF,
    WALL_THICKNESS,
)
from pushpose.engines.drake.walls import edge_box, ellipse_boxes, polygon_boxes, vertex_posts
from pushpose.engines.model_cache import ModelCache
from pushpose.engines.support import engine_outline
from pushpose.errors import BackendError
from pushpose.geometry import DiscFinger, EllipseFinger, EllipseShape, Finger, ObjectShape
from pushpose.pressure import SupportPressure

__all__ = ["DrakeModel", "build_model", "cached_model"]

# Drake warns on every build that a rigid half-space takes no part in deformable contact
# (there is none here); keep its warnings out of the harness's output, errors still show.
logging.getLogger("drake").setLevel(logging.ERROR)

Array = NDArray[np.float64]

#: Vertical semi-axis of an ellipse's ellipsoid walls, m (``ellipse_walls = "ellipsoid"``).
ELLIPSOID_HALF = 0.05
#: A polygon's wall boxes' inward depth, m ("boxes"): thin, so that at an acute vertex they
#: stop only thickness / tan(alpha) short of it (a sphere's penetration never reaches through:
#: its centre stays outside, so the nearest point is on the outer face)
POLYGON_WALL_THICKNESS = 2e-5
#: Length of the tangent-plane wall box along the tangent, m ("tangent"): the finger touches
#: it at its middle (the foot of the common normal), so it only has to exceed the contact.
TANGENT_LENGTH = 4e-3
#: Radius of an elliptic finger's sphere with "tangent" walls, m: small enough that, centred
#: at wall height, it never reaches the floor or the supports ``BODY_Z`` below (kept from when
#: the re-posing was ``SceneGraph.ChangeShape``, which re-registers the geometry without its
#: collision filter: the measured pair list then had the re-posed finger against the floor)
TANGENT_SPHERE_RADIUS = 5e-3
#: Radius of the post that keeps an acute vertex, m (see walls.vertex_posts).
POST_RADIUS = 1e-6
#: The object body's own mass with "feet", relative to m (the feet carry the weight).
BODY_MASS_FRACTION = 1e-6


@dataclass
class TangentWalls:
    """An ellipse's walls as its tangent plane at the contact (``walls = "tangent"``).

    The one wall box (local x along the tangent, y inward, z vertical) is the geometry of a
    massless body welded to the object at ``wall_frame``, a :class:`FixedOffsetFrame` of the
    object's body frame whose pose (a parameter of the plant's context, set with
    ``SetPoseInParentFrame``) puts the box on the ellipse (semi-axes ``a``, ``b``, m) where
    the finger is nearest. ``finger_radius``: a disc finger's radius (m), or None for an
    elliptic finger (``finger_axes`` m, turned by ``finger_angle`` rad in the finger's frame),
    which is then a sphere of radius ``sphere_radius`` on a massless body welded to the finger
    at ``finger_frame``, posed so that its point nearest the box is the finger's contact point.
    Welded massless bodies add nothing to the mass matrix; a contact force on one acts on the
    body it is welded to, at the same point.
    """

    wall_frame: Any
    wall_body: Any
    a: float
    b: float
    finger_radius: float | None
    finger_axes: tuple[float, float] | None
    finger_angle: float
    finger_frame: Any = None
    sphere_radius: float = TANGENT_SPHERE_RADIUS
    #: A polygon (``walls = "tangent"``, disc finger): its outline (m, 2) m, CCW, whose
    #: nearest feature to the finger carries the one box (:func:`walls.nearest_wall`), a
    #: geometry of the object's body that the backend moves with ``SceneGraph.ChangeShape``
    #: (its size follows the feature; it moves only when the nearest feature changes, or at
    #: a vertex) in ``scene_graph`` from ``source_id`` (``box_id``); ``wall_frame``,
    #: ``wall_body``, ``a`` and ``b`` are then None, None, 0 and 0. None for an ellipse.
    outline: Array | None = None
    scene_graph: Any = None
    source_id: Any = None
    box_id: Any = None


@dataclass
class DrakeModel:
    """A finalized push diagram and where its parts are.

    ``plant``/``diagram``: the MultibodyPlant and its diagram; ``obj_q``/``obj_v`` the
    object's planar joint's first position/velocity index (x, y, theta consecutive);
    ``finger_q``/``finger_v`` the finger's (-1 without a finger); ``z_q`` the object's
    vertical joint ("hydroelastic" only, else -1); ``free``: the object is a free body
    ("spheres": ``obj_q`` starts its quaternion (w, x, y, z) and position, ``obj_v`` its
    angular then translational velocity); ``points`` (N, 2) m and ``weights`` (N,) the support
    points (for "hydroelastic" the base-triangle centroids and areas); ``wall_ids``
    (the walls' geometries: one convex prism or ellipsoid, one box per edge, or the one box
    ``walls = "tangent"`` re-poses),
    ``finger_id`` the geometry ids; ``actuation`` the constant actuation vector (may be empty).
    """

    diagram: Any
    plant: Any
    support: str
    points: Array
    weights: Array
    obj_q: int
    obj_v: int
    z_q: int
    free: bool
    finger_q: int
    finger_v: int
    wall_ids: frozenset[Any]
    finger_id: Any
    actuation: Array
    tmpdir: Any = field(default=None, repr=False)
    #: ``walls = "tangent"`` on an ellipse: the SceneGraph, the plant's source id and what
    #: the backend re-poses before every step (see :class:`TangentWalls`); else None.
    tangent: TangentWalls | None = None

    @property
    def n_support(self) -> int:
        return len(self.weights)


def _welded_body(plant: Any, name: str, parent: Any, X_PF: Any) -> tuple[Any, Any]:
    """A massless body welded to ``parent`` at a new :class:`FixedOffsetFrame` (pose ``X_PF``
    in the parent's body frame, settable per context): (that frame, the body)."""
    frame = plant.AddFrame(FixedOffsetFrame(f"{name}_pose", parent.body_frame(), X_PF))
    body = plant.AddRigidBody(name, parent.model_instance(), SpatialInertia.Zero())
    plant.AddJoint(WeldJoint(f"{name}_weld", frame, body.body_frame(), RigidTransform()))
    return frame, body


def _props(
    *, mu: float, stiffness: float | None, dissipation: float, relaxation: float | None
) -> ProximityProperties:
    props = ProximityProperties()
    AddContactMaterial(
        dissipation=dissipation,
        point_stiffness=stiffness,
        friction=CoulombFriction(mu, mu),
        properties=props,
    )
    if relaxation is not None:
        props.AddProperty("material", "relaxation_time", relaxation)
    return props


def build_model(
    shape: ObjectShape,
    settings: Mapping[str, Any],
    *,
    mass: float,
    plane_mu: float,
    g: float,
    finger: Finger | None,
    contact_mu: float,
    pressure: SupportPressure | None = None,
) -> DrakeModel:
    """Build and finalize the push diagram for ``shape`` with the full ``settings``."""
    dt = float(settings["dt"])
    support = str(settings["support"])
    approx = str(settings["contact_approximation"])
    k_sup = float(settings["point_stiffness"])
    k_fin = float(settings["finger_stiffness"])
    diss = float(settings["dissipation"])
    tau = float(settings["relaxation_time"]) or dt
    relax = tau if approx == "sap" else None
    hydro = support == "hydroelastic"

    builder = DiagramBuilder()
    config = MultibodyPlantConfig(
        time_step=dt,
        discrete_contact_approximation=approx,
        contact_model="hydroelastic_with_fallback" if hydro else "point",
        use_sampled_output_ports=False,
    )
    plant, scene_graph = AddMultibodyPlant(config, builder)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -g])
    world = plant.world_body()
    tmp = tempfile.TemporaryDirectory(prefix="pushpose-drake-")
    tmpdir = Path(tmp.name)

    # the floor: a half-space with friction mu (each support geometry has mu as well)
    floor_props = _props(mu=plane_mu, stiffness=2 * k_sup, dissipation=diss, relaxation=relax)
    if hydro:
        AddCompliantHydroelasticPropertiesForHalfSpace(
            float(settings["slab_thickness"]), float(settings["hydroelastic_modulus"]), floor_props
        )
    floor_id = plant.RegisterCollisionGeometry(world, RigidTransform(), HalfSpace(), "floor", floor_props)

    n_req = int(settings["support_points"])
    com = np.zeros(2) if pressure is None else np.asarray(pressure.com, dtype=float)
    i_total = mass * (shape.gyration_sq if pressure is None else pressure.gyration_sq)
    outline = engine_outline(shape)
    if hydro:
        from pushpose.engines.drake.meshes import base_triangles

        tris = base_triangles(outline, n_req)
        cent = tris.mean(axis=1)
        e1, e2 = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
        area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
        points, weights = cent, area / area.sum()
    else:
        points, weights = support_rule(shape, pressure, n_req, str(settings["support_rule"]))

    sup_props = _props(mu=plane_mu, stiffness=2 * k_sup, dissipation=diss, relaxation=relax)
    z_sphere = -BODY_Z + SUPPORT_RADIUS
    # the feet's masses and the inertia they take from the object (numpy, before any body)
    kappa, foot_mass, foot_rot = 1.0, np.zeros(len(weights)), np.zeros(len(weights))
    if support == "feet":
        d = points - com
        i_full = float(mass * (weights * ((d * d).sum(1) + 0.4 * SUPPORT_RADIUS**2)).sum())
        kappa = 1.0 if i_full < i_total else 0.5 * i_total / i_full
        foot_mass = mass * weights * kappa
        foot_rot = 0.4 * foot_mass * SUPPORT_RADIUS**2
        i_feet = float((foot_mass * (d * d).sum(1) + foot_rot).sum())
        body_mass = BODY_MASS_FRACTION * mass + (1.0 - kappa) * mass
        izz = i_total - i_feet
        if izz <= 0:  # a midpoint rule always leaves some: never build a wrong model
            raise BackendError("support points carry more inertia than the object", kind="numerical")
    else:
        body_mass, izz = mass, i_total

    instance = plant.AddModelInstance("object")
    i_tilt = 0.5 * izz + body_mass * (2 * BODY_Z) ** 2 / 12  # "spheres" tilts: a prism 2 BODY_Z tall
    obj = plant.AddRigidBody(
        "object",
        instance,
        SpatialInertia.MakeFromCentralInertia(
            body_mass, [float(com[0]), float(com[1]), 0.0], RotationalInertia(i_tilt, i_tilt, izz)
        ),
    )
    plane_frame = plant.AddFrame(
        FixedOffsetFrame("object_plane", world.body_frame(), RigidTransform([0.0, 0.0, BODY_Z]))
    )
    parent_frame = plane_frame
    z_joint = planar = None
    if hydro:  # the object's vertical dof sits between the world and its plane
        lift = plant.AddRigidBody("lift", instance, SpatialInertia.Zero())
        z_joint = plant.AddJoint(
            PrismaticJoint("object_z", plane_frame, lift.body_frame(), [0.0, 0.0, 1.0], damping=0.0)
        )
        parent_frame = lift.body_frame()
    if support != "spheres":  # "spheres" is a free body, Drake's default for an unjointed body
        planar = plant.AddJoint(PlanarJoint("object_planar", parent_frame, obj.body_frame(), [0.0, 0.0, 0.0]))

    actuation: list[float] = []
    support_ids: list[Any] = []
    if support == "pressed":
        # no vertical dof: each sphere sits at the depth where Drake's point-contact force
        # (series stiffness k_sup of the sphere's and the floor's 2 k_sup) is its share of
        # the weight, so its load m w_i g holds exactly whatever the object does
        for i, p in enumerate(points):
            depth = mass * float(weights[i]) * g / k_sup
            support_ids.append(
                plant.RegisterCollisionGeometry(
                    obj,
                    RigidTransform([p[0], p[1], SUPPORT_RADIUS - depth - BODY_Z]),
                    Sphere(SUPPORT_RADIUS),
                    f"foot{i}",
                    sup_props,
                )
            )
    elif support == "feet":
        for i, p in enumerate(points):
            foot = plant.AddRigidBody(
                f"foot{i}",
                instance,
                SpatialInertia.MakeFromCentralInertia(
                    float(foot_mass[i]), [0.0, 0.0, 0.0], RotationalInertia(*[float(foot_rot[i])] * 3)
                ),
            )
            mount = plant.AddFrame(
                FixedOffsetFrame(f"foot{i}_mount", obj.body_frame(), RigidTransform([p[0], p[1], z_sphere]))
            )
            joint = plant.AddJoint(
                PrismaticJoint(f"foot{i}_z", mount, foot.body_frame(), [0.0, 0.0, 1.0], damping=0.0)
            )
            if kappa < 1.0:  # the rest of the foot's load: a constant force down its joint
                plant.AddJointActuator(f"foot{i}_load", joint)
                actuation.append(-(1.0 - kappa) * mass * float(weights[i]) * g)
            support_ids.append(
                plant.RegisterCollisionGeometry(
                    foot, RigidTransform(), Sphere(SUPPORT_RADIUS), f"foot{i}", sup_props
                )
            )
    elif hydro:
        plate, _ = plate_obj(tmpdir / "plate.obj", outline, n_req, 0.0, PLATE_THICKNESS)
        plate_props = _props(mu=plane_mu, stiffness=2 * k_sup, dissipation=diss, relaxation=relax)
        AddRigidHydroelasticProperties(1.0, plate_props)
        support_ids.append(
            plant.RegisterCollisionGeometry(
                obj, RigidTransform([0.0, 0.0, -BODY_Z]), Mesh(str(plate)), "plate", plate_props
            )
        )
    else:
        for i, p in enumerate(points):
            support_ids.append(
                plant.RegisterCollisionGeometry(
                    obj,
                    RigidTransform([p[0], p[1], z_sphere]),
                    Sphere(SUPPORT_RADIUS),
                    f"sphere{i}",
                    sup_props,
                )
            )

    # the walls, touched by the finger only
    wall_mu = contact_mu if contact_mu > 0 else 1.0
    wall_props = _props(mu=wall_mu, stiffness=2 * k_fin, dissipation=diss, relaxation=relax)
    # an ellipse finger is a convex prism: against boxes it goes through FCL's portal
    # refinement pair by pair (ellipse-ellipse measured 1.02 deg worst), against the one
    # convex prism 0.63 deg at a fifth of the cost; so boxes serve a disc finger only
    walls_kind = str(settings["walls"])
    tangent = walls_kind == "tangent" and isinstance(shape, EllipseShape)
    # a polygon pushed by a disc: one box on the feature nearest the finger, re-posed by the
    # backend when that feature changes (one box per edge let the finger touch two at once)
    tangent_poly = walls_kind == "tangent" and not tangent and isinstance(finger, DiscFinger)
    boxes = walls_kind in ("boxes", "tangent") and not isinstance(finger, EllipseFinger)
    boxes = boxes and not tangent and not tangent_poly
    wall_ids: list[Any] = []
    tangent_box = None
    wall_frame = wall_body = None
    if tangent:
        # one box, the tangent plane at the contact, on a massless body welded to the object
        # at a frame the backend re-poses before every step (it starts on the +x vertex,
        # facing +x); a frame's pose is a context parameter, cheaper than re-registering the
        # geometry (SceneGraph.ChangeShape) and the collision filters stay
        tangent_box = Box(TANGENT_LENGTH, WALL_THICKNESS, 2 * WALL_HALF)
        X_BW = RigidTransform(
            RotationMatrix.MakeZRotation(0.5 * math.pi), [shape.a - 0.5 * WALL_THICKNESS, 0.0, 0.0]
        )
        wall_frame, wall_body = _welded_body(plant, "wall_tangent", obj, X_BW)
        wall_ids.append(
            plant.RegisterCollisionGeometry(
                wall_body, RigidTransform(), tangent_box, "wall_tangent", wall_props
            )
        )
    elif tangent_poly:
        centre, heading, size = edge_box(outline[0], outline[1], WALL_HALF, WALL_THICKNESS)
        tangent_box = Box(*(float(v) for v in size))  # edge 0's box until the first step
        X_BW = RigidTransform(RotationMatrix.MakeZRotation(heading), centre)
        wall_ids.append(plant.RegisterCollisionGeometry(obj, X_BW, tangent_box, "wall_tangent", wall_props))
    elif boxes:
        if isinstance(shape, EllipseShape):
            wall_boxes = ellipse_boxes(
                shape.a, shape.b, int(settings["ellipse_sides"]), WALL_HALF, WALL_THICKNESS
            )
        else:
            wall_boxes = polygon_boxes(outline, WALL_HALF, POLYGON_WALL_THICKNESS)
            for k, c in enumerate(vertex_posts(outline, POST_RADIUS)):
                wall_ids.append(
                    plant.RegisterCollisionGeometry(
                        obj,
                        RigidTransform([c[0], c[1], 0.0]),
                        Cylinder(POST_RADIUS, 2 * WALL_HALF),
                        f"post{k}",
                        wall_props,
                    )
                )
        for k, (centre, heading, size) in enumerate(wall_boxes):
            X_BW = RigidTransform(RotationMatrix.MakeZRotation(heading), centre)
            wall_ids.append(
                plant.RegisterCollisionGeometry(
                    obj, X_BW, Box(*(float(v) for v in size)), f"wall{k}", wall_props
                )
            )
    elif isinstance(shape, EllipseShape) and settings["ellipse_walls"] == "ellipsoid":
        # tall (semi-axis ELLIPSOID_HALF): near the equator, where the finger touches, it is
        # almost an elliptic cylinder, so the penetration query's normal is nearly horizontal
        wall_shape = Ellipsoid(shape.a, shape.b, ELLIPSOID_HALF)
    else:
        wall_outline = engine_outline(shape, int(settings["ellipse_sides"]))
        wall_shape = Convex(str(prism_obj(tmpdir / "walls.obj", wall_outline, -WALL_HALF, WALL_HALF)))
    if not boxes and not tangent and not tangent_poly:
        wall_ids.append(
            plant.RegisterCollisionGeometry(obj, RigidTransform(), wall_shape, "walls", wall_props)
        )

    finger_id = None
    fjoint = finger_frame = None
    if finger is not None:
        fm = float(settings["finger_mass"])
        fi = fm * 0.01**2
        fbody = plant.AddRigidBody(
            "finger",
            plant.AddModelInstance("finger"),
            SpatialInertia.MakeFromCentralInertia(fm, [0.0, 0.0, 0.0], RotationalInertia(fi, fi, fi)),
        )
        fjoint = plant.AddJoint(
            PlanarJoint("finger_planar", plane_frame, fbody.body_frame(), [0.0, 0.0, 0.0])
        )
        finger_props = _props(mu=contact_mu, stiffness=2 * k_fin, dissipation=diss, relaxation=relax)
        X_FG = RigidTransform(RotationMatrix.MakeZRotation(float(finger.angle)), [0.0, 0.0, 0.0])
        if isinstance(finger, EllipseFinger) and tangent:
            # a sphere re-posed before every step so that its point nearest the tangent box is
            # the finger's contact point (point contact does not depend on its radius)
            fshape = Sphere(TANGENT_SPHERE_RADIUS)
        elif isinstance(finger, DiscFinger) and (boxes or tangent or tangent_poly):
            # a sphere at wall height: its penetration of a box is Drake's closed form
            fshape = Sphere(float(finger.radius))
        elif isinstance(finger, DiscFinger):
            fshape = Cylinder(float(finger.radius), 2 * FINGER_HALF)
        elif isinstance(finger, EllipseFinger):
            # a convex prism of the inscribed polygon (Drake's Ellipsoid against the walls'
            # mesh gave contact normals far enough off to turn the object 10 deg wrong)
            n_f = int(settings["ellipse_sides"])
            t = np.linspace(0.0, 2 * math.pi, n_f, endpoint=False)
            f_outline = np.stack([finger.a * np.cos(t), finger.b * np.sin(t)], axis=1)
            fshape = Convex(str(prism_obj(tmpdir / "finger.obj", f_outline, -FINGER_HALF, FINGER_HALF)))
        else:  # the backend rejects other fingers before building
            raise BackendError(f"the drake backend cannot model a {type(finger).__name__}", kind="numerical")
        if isinstance(finger, EllipseFinger) and tangent:
            finger_frame, sphere_body = _welded_body(plant, "finger_sphere", fbody, X_FG)
            finger_id = plant.RegisterCollisionGeometry(
                sphere_body, RigidTransform(), fshape, "finger", finger_props
            )
        else:
            finger_id = plant.RegisterCollisionGeometry(fbody, X_FG, fshape, "finger", finger_props)

    # the supports touch the floor only: no broad-phase work on support-support pairs
    # (N^2 / 2 of them) nor on supports against the walls or the finger
    supports = GeometrySet(support_ids)
    walls = GeometrySet(wall_ids)
    fingers = GeometrySet([finger_id] if finger_id is not None else [])
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration()
        .ExcludeWithin(supports)
        .ExcludeBetween(supports, walls)
        .ExcludeBetween(supports, fingers)
        .ExcludeBetween(walls, GeometrySet([floor_id]))
        .ExcludeBetween(fingers, GeometrySet([floor_id]))
    )
    plant.Finalize()
    diagram = builder.Build()
    tangent_walls = None
    if tangent_poly:
        tangent_walls = TangentWalls(
            wall_frame=None,
            wall_body=None,
            a=0.0,
            b=0.0,
            finger_radius=float(finger.radius),
            finger_axes=None,
            finger_angle=float(finger.angle),
            outline=np.asarray(outline, dtype=float),
            scene_graph=scene_graph,
            source_id=plant.get_source_id(),
            box_id=wall_ids[0],
        )
    if tangent:
        disc = isinstance(finger, DiscFinger)
        tangent_walls = TangentWalls(
            wall_frame=wall_frame,
            wall_body=wall_body,
            a=float(shape.a),
            b=float(shape.b),
            finger_radius=float(finger.radius) if disc else None,
            finger_axes=None if disc or finger is None else (float(finger.a), float(finger.b)),
            finger_angle=0.0 if finger is None else float(finger.angle),
            finger_frame=finger_frame,
        )
    finger_q = fjoint.position_start() if fjoint is not None else -1
    finger_v = fjoint.velocity_start() if fjoint is not None else -1
    return DrakeModel(
        diagram=diagram,
        plant=plant,
        support=support,
        points=points,
        weights=weights,
        obj_q=planar.position_start() if planar is not None else obj.floating_positions_start(),
        obj_v=planar.velocity_start() if planar is not None else obj.floating_velocities_start_in_v(),
        free=planar is None,
        z_q=z_joint.position_start() if z_joint is not None else -1,
        finger_q=finger_q,
        finger_v=finger_v,
        wall_ids=frozenset(wall_ids),
        finger_id=finger_id,
        actuation=np.array(actuation, dtype=float),
        tmpdir=tmp,
        tangent=tangent_walls,
    )


#: How many built models cached_model keeps.
MODEL_CACHE_SIZE = 4
#: Built push models of this process by content key, most recent last (see cached_model).
_MODELS: ModelCache[DrakeModel] = ModelCache(MODEL_CACHE_SIZE)


def _shallow_copy(pm: DrakeModel) -> DrakeModel:
    """``pm`` as a shallow copy whose :class:`TangentWalls` is a copy too."""
    return replace(pm, tangent=None if pm.tangent is None else replace(pm.tangent))


cached_model = _MODELS.cached(
    build_model,
    _shallow_copy,
    "cached_model",
    """:func:`build_model` (its signature) once per process for each distinct content of its
    arguments (the pickled shape, finger, pressure, every setting and the numbers, defaults
    filled in: :meth:`~pushpose.engines.model_cache.ModelCache.cached`), as the MuJoCo
    backend caches its compiled models. A Drake diagram holds no state: every push makes its
    own context from it, so the samples of a sweep share one model (building it, about 150
    geometries, costs a tenth of a push). Handed out as a shallow copy whose
    :class:`TangentWalls` is a copy too, so a caller replacing a field leaves the cache as built.""",
)
