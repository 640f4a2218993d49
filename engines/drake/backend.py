"""The Drake backend: a push on Drake's MultibodyPlant (see :mod:`pushpose.engines.drake.model`).

Stepping. The plant is discrete (``dt``); the backend steps it itself, one
``EvalUniquePeriodicDiscreteUpdate`` per step, and before every step sets the finger's
velocity to ``(p(t + h) - q) / h``: the prescribed position one step ahead minus where the
finger is. Drake's discrete update integrates positions with the new velocity, and the
finger is so heavy (``finger_mass``) that contact barely changes it, so after the step the
finger is where the motion prescribes (tracking error in ``meta['tracking_error_max_m']``).
Before the push the supports settle for ``settle_time`` with the object and finger held
still (their planar velocities zeroed before each step), then the planar coordinates are
restored and every velocity zeroed.

Read-out. Row ``i`` is read at its own time before the step that starts there: the finger
velocity for that step is set and the step is evaluated (not yet applied), so the contact
forces are those Drake applies over the coming step and the contact point is the point pair
of the current geometry: ``u`` from the midpoint of the two witness points relative to the
finger centre, ``s`` from the same point in the object frame, the normal force along the
finger's outward normal, the tangential along ``z x n`` (the analytic model's convention).

Importing this module imports pydrake; ``import pushpose`` never does (the registry loads
the backend by name).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np
import pydrake
from numpy.typing import NDArray
from pydrake.math import RigidTransform, RotationMatrix

from pushpose.engines.common import EngineSimulator, speed_limit, substeps
from pushpose.engines.contact_rows import ContactRows
from pushpose.engines.drake.model import TANGENT_LENGTH, DrakeModel, cached_model
from pushpose.engines.drake.settings import BODY_Z, SETTINGS, WALL_HALF, WALL_THICKNESS
from pushpose.engines.drake.tangent import DiscContactAngle, ellipse_contact, support_point
from pushpose.engines.drake.walls import nearest_wall, on_edge
from pushpose.errors import BackendError
from pushpose.geometry import ObjectShape, initial_pose, make_finger, make_object
from pushpose.motion import FingerMotion
from pushpose.pressure import scenario_pressure
from pushpose.scenario import Scenario
from pushpose.trajectory import Trajectory, output_grid

__all__ = ["DrakeSimulator", "model_for"]

Array = NDArray[np.float64]
#: A finger contact whose tangential force reaches this fraction of mu_c N is sliding.
SLIDE_RATIO = 0.999


def _drake_version() -> str:
    from importlib import metadata

    try:
        return metadata.version("drake")
    except metadata.PackageNotFoundError:  # a source build of pydrake
        return str(getattr(pydrake, "__version__", "") or "unknown")


def model_for(scenario: Scenario, settings: Mapping[str, Any]) -> tuple[DrakeModel, ObjectShape]:
    """The built push model of ``scenario`` with full ``settings`` (built once per process for
    its content, :func:`~pushpose.engines.drake.model.cached_model`), and its object shape."""
    obj = make_object(scenario.object, file=scenario.source)
    pressure = scenario_pressure(scenario, obj)
    # the step: the largest not above dt that divides the output interval
    out_dt = float(scenario.output_dt)
    step, _ = substeps(out_dt, float(settings["dt"]))
    pm = cached_model(
        obj,
        {**settings, "dt": step},
        mass=scenario.object.mass,
        plane_mu=scenario.plane.mu,
        g=scenario.plane.g,
        finger=make_finger(scenario.finger),
        contact_mu=scenario.contact.mu,
        pressure=None if pressure.kind == "uniform" else pressure,
    )
    return pm, obj


def get_pose(pm: DrakeModel, x: Array) -> tuple[float, float, float]:
    """Object pose (x m, y m, theta rad) from the state ``x``."""
    q = pm.obj_q
    if not pm.free:
        return float(x[q]), float(x[q + 1]), float(x[q + 2])
    w, qx, qy, qz = x[q : q + 4]
    th = math.atan2(2 * (w * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    return float(x[q + 4]), float(x[q + 5]), th


def set_pose(pm: DrakeModel, x: Array, pose: tuple[float, float, float]) -> None:
    """Write the planar pose into the state ``x`` (a free body: level, at ``BODY_Z``)."""
    q = pm.obj_q
    if not pm.free:
        x[q : q + 3] = pose
        return
    x[q : q + 7] = [math.cos(pose[2] / 2), 0.0, 0.0, math.sin(pose[2] / 2), pose[0], pose[1], BODY_Z]


def planar_v(pm: DrakeModel, nq: int) -> list[int]:
    """Indices in [q; v] of the object's vx, vy and omega_z."""
    v = nq + pm.obj_v
    return [v + 3, v + 4, v + 2] if pm.free else [v, v + 1, v + 2]


class _Stepper:
    """One diagram context of a :class:`DrakeModel` and the few operations a push needs."""

    def __init__(self, pm: DrakeModel):
        self.pm = pm
        self.plant = pm.plant
        self.ctx = pm.diagram.CreateDefaultContext()
        self.pctx = self.plant.GetMyMutableContextFromRoot(self.ctx)
        if pm.actuation.size:
            self.plant.get_actuation_input_port().FixValue(self.pctx, pm.actuation)
        self.nq = self.plant.num_positions()
        self.tangent_phi = math.nan  # the last contact normal's angle in the object frame, rad
        self._placed_for: tuple[float, ...] | None = None  # the poses the frames were set for
        #: when a list, :meth:`evaluate` appends what each step's evaluation is given (the
        #: state and the tangent frames' poses, or a polygon's wall box), for :meth:`replay_seconds`
        self.recorded: list[tuple[Array, Any, Any]] | None = None
        tw = pm.tangent
        #: a polygon's wall box: its key (edge or -1, heading, x, y) and (pose, size)
        self.wall_key: tuple[float, ...] = ()
        self.wall_box: tuple[Any, Any] | None = None
        self.sg_ctx = None
        if tw is not None and tw.outline is not None:
            self.sg_ctx = tw.scene_graph.GetMyMutableContextFromRoot(self.ctx)
        #: a disc finger on an ellipse: the contact normal's search, its grid built once
        self.disc_angle: DiscContactAngle | None = None
        if tw is not None and tw.outline is None and tw.finger_radius is not None:
            self.disc_angle = DiscContactAngle(tw.a, tw.b, tw.finger_radius)

    def place_tangent(self, x: Array | None = None) -> None:
        """``walls = "tangent"``: put the wall box on the ellipse's tangent plane at the contact
        with the finger in the current state (and an elliptic finger's sphere where its point
        nearest the box is the finger's contact point), so Drake's closed-form box-sphere
        query returns the exact normal, depth and witness points
        (:func:`pushpose.engines.drake.tangent.ellipse_contact`). The box and the sphere are
        on massless bodies welded at frames whose poses are set here
        (``FixedOffsetFrame.SetPoseInParentFrame``); when the object's and the finger's poses
        are those of the last call, bit for bit, the frames already hold their poses and
        nothing is set (setting a parameter would discard Drake's cached results). ``x``: the
        context's state [q; v] when the caller has it (read from the context otherwise).
        A polygon: the one box on its edge or vertex nearest the finger
        (:func:`pushpose.engines.drake.walls.nearest_wall`), moved with
        ``SceneGraph.ChangeShape`` only when that box moves (every step at a vertex)."""
        tw = self.pm.tangent
        if tw is None or self.pm.finger_q < 0:
            return
        if x is None:
            x = self.qv()
        ox, oy, oth = get_pose(self.pm, x)
        fq = self.pm.finger_q
        fx, fy, fth = float(x[fq]), float(x[fq + 1]), float(x[fq + 2])
        key = (ox, oy, oth, fx, fy, fth)
        if key == self._placed_for:
            return
        co, so = math.cos(oth), math.sin(oth)
        dx, dy = fx - ox, fy - oy
        if tw.outline is not None:  # a polygon: the box of the nearest edge or vertex
            self._place_polygon_box(np.array([co * dx + so * dy, -so * dx + co * dy]))
            self._placed_for = key
            return
        centre = (co * dx + so * dy, -so * dx + co * dy)  # finger centre, object frame
        if self.disc_angle is not None:  # a disc: the normal's angle alone, compiled
            phi = self.disc_angle(centre[0], centre[1])
            n0, n1 = math.cos(phi), math.sin(phi)
            pox, poy = support_point(tw.a, tw.b, phi)
        else:
            fr = ellipse_contact(
                tw.a,
                tw.b,
                centre,
                radius=tw.finger_radius,
                finger_axes=tw.finger_axes,
                finger_angle=tw.finger_angle + fth - oth,
            )
            n0, n1 = float(fr.normal[0]), float(fr.normal[1])
            pox, poy = float(fr.point_object[0]), float(fr.point_object[1])
        self.tangent_phi = math.atan2(n1, n0)
        # the box's local y points inward (-n), x along the tangent, outer face through the
        # point (element by element what numpy's point - (thickness / 2) n computes)
        half = 0.5 * WALL_THICKNESS
        X_BW = RigidTransform(  # the translation as an array: pybind converts a list slower
            RotationMatrix.MakeZRotation(self.tangent_phi + 0.5 * math.pi),
            np.array([pox - half * n0, poy - half * n1, 0.0]),
        )
        tw.wall_frame.SetPoseInParentFrame(self.pctx, X_BW)
        if tw.finger_radius is None:  # the sphere's centre, object -> world -> finger frame
            r, pf = tw.sphere_radius, fr.point_finger
            q = (float(pf[0]) + r * n0, float(pf[1]) + r * n1)
            wx, wy = ox + co * q[0] - so * q[1] - fx, oy + so * q[0] + co * q[1] - fy
            cf, sf = math.cos(fth), math.sin(fth)
            X_FG = RigidTransform(np.array([cf * wx + sf * wy, -sf * wx + cf * wy, 0.0]))
            tw.finger_frame.SetPoseInParentFrame(self.pctx, X_FG)
        self._placed_for = key

    def _place_polygon_box(self, centre: Array) -> None:
        """Move a polygon's one wall box onto the edge or vertex nearest the finger centre
        ``centre`` ((2,) m, object frame), unless it is there already."""
        tw = self.pm.tangent
        if self.wall_key and self.wall_key[0] >= 0 and on_edge(tw.outline, self.wall_key[0], centre):
            return  # an edge's box stays put while that edge is nearest
        edge, (p3, heading, size) = nearest_wall(
            tw.outline, centre, WALL_HALF, WALL_THICKNESS, TANGENT_LENGTH
        )
        wall_key = (edge, float(heading), float(p3[0]), float(p3[1]))
        if wall_key != self.wall_key:
            X_BW = RigidTransform(RotationMatrix.MakeZRotation(heading), p3)
            self._change_box((X_BW, size))
            self.wall_key = wall_key

    def _change_box(self, box: tuple[Any, Any]) -> None:
        """Re-register a polygon's wall box as ``box``: (its pose in the object frame, its
        size (3,) m); :attr:`wall_box` then is that very tuple."""
        from pydrake.geometry import Box

        tw = self.pm.tangent
        X_BW, size = box
        tw.scene_graph.ChangeShape(self.sg_ctx, tw.source_id, tw.box_id, Box(*size), X_BW)
        self.wall_box = box

    def qv(self) -> Array:
        """The full state [q; v] (a copy)."""
        return self.pctx.get_discrete_state_vector().CopyToVector()

    def set_qv(self, x: Array) -> None:
        """Set the state [q; v] (through the context, so Drake's caches are invalidated)."""
        self.pctx.get_mutable_discrete_state_vector().SetFromVector(x)

    def evaluate(self, x: Array | None = None) -> Any:
        """The next discrete state (not applied), caching this step's contact results; ``x``
        the context's state when the caller has it (see :meth:`place_tangent`)."""
        self.place_tangent(x)
        if self.recorded is not None:
            tw = self.pm.tangent
            wall = sphere = None
            if tw is not None and tw.outline is not None:
                wall = self.wall_box  # a polygon's box: (pose, size), changed rarely
            elif tw is not None:
                wall = tw.wall_frame.GetPoseInParentFrame(self.pctx)
                if tw.finger_frame is not None:
                    sphere = tw.finger_frame.GetPoseInParentFrame(self.pctx)
            self.recorded.append((self.qv(), wall, sphere))
        return self.plant.EvalUniquePeriodicDiscreteUpdate(self.pctx)

    def replay_seconds(self, recorded: list[tuple[Array, Any, Any]]) -> float:
        """CPU time (s) of Drake's discrete update on each recorded step: the state and the
        tangent frames' poses set as the push set them, then the update; nothing of the
        backend's per-step Python (the contact frame, the read-out, the checks)."""
        tw, plant, pctx = self.pm.tangent, self.plant, self.pctx
        polygon = tw is not None and tw.outline is not None
        start = time.process_time()
        for x, wall, sphere in recorded:
            self.set_qv(x)
            if polygon:
                if wall is not None and wall is not self.wall_box:  # where the push moved it
                    self._change_box(wall)
            elif wall is not None:
                tw.wall_frame.SetPoseInParentFrame(pctx, wall)
            if sphere is not None:
                tw.finger_frame.SetPoseInParentFrame(pctx, sphere)
            plant.EvalUniquePeriodicDiscreteUpdate(pctx)
        return time.process_time() - start

    def apply(self, values: Any, t: float) -> None:
        self.set_qv(values.get_vector(0).value())
        self.ctx.SetTime(t)

    def step(self, t_next: float) -> None:
        self.apply(self.evaluate(), t_next)

    def contact_results(self, x: Array | None = None) -> Any:
        """Drake's contact results of the step being evaluated; ``x``: the context's state
        [q; v] when the caller has it (see :meth:`place_tangent`)."""
        self.place_tangent(x)  # a no-op after evaluate(): the same state, the same plane
        return self.plant.get_contact_results_output_port().Eval(self.pctx)


def settle(st: _Stepper, duration: float, dt: float) -> None:
    """Let the supports sink with the object and finger held still; then restore the planar
    coordinates, zero every velocity and reset the time to 0."""
    pm, nq = st.pm, st.nq
    x = st.qv()
    keep = [pm.finger_q + k for k in range(3)] if pm.finger_q >= 0 else []
    pose = get_pose(pm, x)
    held_v = planar_v(pm, nq)
    if pm.finger_v >= 0:
        held_v += [nq + pm.finger_v + k for k in range(3)]
    q_keep = x[keep].copy()
    for k in range(math.ceil(duration / dt - 1e-9)):
        x = st.qv()
        x[held_v] = 0.0
        st.set_qv(x)
        st.step((k + 1) * dt)
    x = st.qv()
    x[keep] = q_keep
    if pm.free:  # keep the settled height and tilt, restore x, y and the heading
        _, _, th = get_pose(pm, x)
        x[pm.obj_q + 4 : pm.obj_q + 6] = pose[:2]
        if abs(th - pose[2]) > 1e-9:
            raise BackendError(f"the object turned by {th - pose[2]:.3g} rad while settling", kind="unstable")
    else:
        set_pose(pm, x, pose)
    x[nq:] = 0.0
    st.set_qv(x)
    st.ctx.SetTime(0.0)


def min_depth(pm: DrakeModel, scenario: Scenario, settings: Mapping[str, Any]) -> float:
    """The hydroelastic plate's equilibrium depth in the compliant floor, m: the weight over
    (modulus / slab thickness times the plate's area)."""
    obj = make_object(scenario.object, file=scenario.source)
    stiff = float(settings["hydroelastic_modulus"]) / float(settings["slab_thickness"])
    return scenario.object.mass * scenario.plane.g / (stiff * obj.area)


class DrakeSimulator(EngineSimulator):
    """A push in Drake: a velocity-driven heavy finger, the object on feet or hydroelastic."""

    name = "drake"
    settings = SETTINGS
    #: ``pushpose scorecard`` recipes: (name, role, settings, doc).
    scorecard_recipes = (
        (
            "default",
            "default",
            {},
            "pressed feet, 144 Gauss points, TAMSI, 10 kg finger, 3e4 N/m finger contact, tangent walls",
        ),
        (
            "best",
            "best",
            {"support_points": 400, "contact_approximation": "tamsi", "dt": 5e-4, "finger_stiffness": 1e5},
            "pressed feet, 441 Gauss points, TAMSI, dt 0.5 ms, 1e5 N/m finger contact",
        ),
        (
            "feet",
            "alternative",
            {
                "support": "feet",
                "support_points": 36,
                "finger_mass": 1e5,
                "contact_approximation": "lagged",
                "finger_stiffness": 1e5,
            },
            "feet on prismatic joints, 36 Gauss points, lagged, 1e5 kg finger (an earlier default)",
        ),
        ("naive", "naive", {"support": "spheres"}, "spheres welded to a free body"),
        (
            "boxes",
            "alternative",
            {"walls": "boxes"},
            "an ellipse's walls as 512 fixed tangent boxes, an ellipse finger a convex prism "
            "(the earlier default; a polygon's walls one fixed box per edge, the default before "
            "the nearest-feature box)",
        ),
        (
            "hydroelastic",
            "alternative",
            {"support": "hydroelastic", "support_points": 256},
            "rigid plate of 243 triangles on a compliant half-space",
        ),
        (
            "sap",
            "alternative",
            {"contact_approximation": "sap", "support": "feet", "support_points": 36},
            "36 feet on prismatic joints with the SAP contact model",
        ),
        (
            "lagged",
            "alternative",
            {"contact_approximation": "lagged", "finger_stiffness": 1e5},
            "pressed feet with SAP's lagged model and a 1e5 N/m finger contact (the earlier default)",
        ),
    )

    @classmethod
    def version(cls) -> str:
        return _drake_version()

    def recipe(self) -> str:
        """One line naming the modelling recipe these settings give (the constructor's)."""
        st = self._overrides
        support = {
            "feet": "Drake feet (each support sphere on its own vertical prismatic joint)",
            "pressed": (
                "Drake pressed feet (each support sphere held at the depth that carries "
                "its share of the weight)"
            ),
            "hydroelastic": "Drake hydroelastic plate on a compliant half-space",
            "spheres": "naive: Drake spheres welded to one free body",
        }[st["support"]]
        return (
            f"{support}, {st['contact_approximation']} contact, "
            f"N = {st['support_points']}, dt = {st['dt']:g} s"
        )

    def unsupported(self, scenario: Scenario) -> str | tuple[str, str] | None:
        if scenario.finger.shape not in ("disc", "ellipse"):
            return "the drake backend models disc and ellipse fingers only"
        full = self.settings_for(scenario)
        support = full["support"]
        if support == "pressed" and full["contact_approximation"] in ("similar", "sap"):
            # their friction needs the contact free to open (z = vn - mu |vt|): with no
            # vertical dof the normal impulse grows with the slip (measured 8.3 to 8.5 deg off)
            return (
                "backends.drake.contact_approximation",
                f"contact_approximation '{full['contact_approximation']}' needs a support free to "
                "lift; support 'pressed' has none (use 'lagged' or 'tamsi', or support = 'feet')",
            )
        obj = make_object(scenario.object, file=scenario.source)
        kind = scenario_pressure(scenario, obj).kind
        if kind != "uniform" and support not in ("feet", "pressed"):
            return (
                "plane.pressure",
                f"support '{support}' carries a uniform pressure only (use support = 'feet' for a "
                f"'{kind}' pressure)",
            )
        return None

    def _simulate(self, scenario: Scenario, settings: Mapping[str, Any]) -> Trajectory:
        pm, obj = model_for(scenario, settings)
        return _PushRun(pm, scenario, obj, settings).run()

    @classmethod
    def raw_step_seconds(cls, scenario: Scenario, steps: int | None = None, **overrides: Any) -> float:
        """CPU time (s) of one of Drake's own steps of the push of ``scenario``, the
        denominator of the scorecard's overhead: the push runs once recording what each
        step's evaluation is given (the state, with the step's finger velocity, and the
        tangent frames' poses), then Drake's discrete update is timed on those steps (the
        first ``steps``, default all) with nothing of the backend's per-step Python between
        them. The same model on the same states: the first steps of a ``Simulator`` run from
        the start, the earlier timer, cost more or less than the push's mean step by recipe
        (``reports/engines/overhead-probes``)."""
        sim = cls(**overrides)
        settings = sim.settings_for(scenario)
        pm, obj = model_for(scenario, settings)
        run = _PushRun(pm, scenario, obj, settings)
        run.st.recorded = []
        run.run()
        recorded = run.st.recorded if steps is None else run.st.recorded[:steps]
        st = _Stepper(pm)
        if not recorded:
            raise BackendError("the push recorded no step to time", kind="numerical")
        st.replay_seconds(recorded[:10])  # warm Drake's caches
        return st.replay_seconds(recorded) / len(recorded)


class _PushRun(ContactRows):
    """One push on a built model: stepping, read-out and failure checks."""

    def __init__(self, pm: DrakeModel, scenario: Scenario, obj: ObjectShape, settings: Mapping[str, Any]):
        self.pm, self.scenario, self.obj, self.settings = pm, scenario, obj, settings
        self.finger = make_finger(scenario.finger)
        self.motion = FingerMotion.from_segments(scenario.motion)
        self.st = _Stepper(pm)
        self.vtol = float(settings["vertex_tolerance"])
        self.mu_c = float(scenario.contact.mu)
        plant = pm.plant
        # the bodies whose geometry is the object's: its own, and the tangent wall's welded one
        self.obj_bodies = {plant.GetBodyByName("object").index()}
        if pm.tangent is not None and pm.tangent.wall_body is not None:
            self.obj_bodies.add(pm.tangent.wall_body.index())

    def finger_contact(self, x: Array | None = None) -> tuple[int, Array, float, float, float]:
        """The finger-wall point contacts of the step being evaluated: (count, mean contact
        point (3,) m, normal force N and tangential force N on the object, max depth m);
        ``x``: the context's state when the caller has it."""
        res = self.st.contact_results(x)
        walls, fid = self.pm.wall_ids, self.pm.finger_id
        count, point, normal, tangential, depth = 0, np.zeros(3), 0.0, 0.0, 0.0
        points, loads = [], []
        n_pairs = res.num_point_pair_contacts()
        # one wall geometry and one finger geometry have at most one point pair: look for it
        # from the end (Drake lists it after the supports') and stop there; else every pair
        single = len(walls) == 1
        for k in range(n_pairs - 1, -1, -1) if single else range(n_pairs):
            if single and count:
                break
            info = res.point_pair_contact_info(k)
            pair = info.point_pair()
            if not ((pair.id_A == fid and pair.id_B in walls) or (pair.id_B == fid and pair.id_A in walls)):
                continue
            count += 1
            points.append(0.5 * (np.asarray(pair.p_WCa) + np.asarray(pair.p_WCb)))
            f = np.asarray(info.contact_force())  # on body B, world frame
            nhat = np.asarray(pair.nhat_BA_W)  # from B into A
            if info.bodyB_index() in self.obj_bodies:  # B = object: it is pushed along -nhat
                f_obj, n = f, -nhat
            else:
                f_obj, n = -f, nhat
            normal += float(f_obj @ n)
            loads.append(max(float(f_obj @ n), 0.0))
            tangential += float(f_obj[1] * n[0] - f_obj[0] * n[1])
            depth = max(depth, float(pair.depth))
        if count:  # several pairs (a finger across two wall boxes): the load-weighted point
            w = np.asarray(loads)
            w = w / w.sum() if w.sum() > 0 else np.full(count, 1.0 / count)
            point = w @ np.asarray(points)
        return count, point, normal, tangential, depth

    def run(self) -> Trajectory:
        pm, sc, st, settings = self.pm, self.scenario, self.st, self.settings
        nq = st.nq
        fq, fv = pm.finger_q, nq + pm.finger_v
        dt_req = float(pm.plant.time_step())
        u0 = float(self.finger.u_internal(sc.start.u0))
        x = st.qv()
        set_pose(pm, x, initial_pose(self.finger, self.obj, sc.start.s0, u0))
        if pm.z_q >= 0:  # start a flat plate just below the compliant floor's surface
            x[pm.z_q] = -min_depth(pm, sc, settings)
        x[fq : fq + 3] = 0.0
        st.set_qv(x)
        # pressed feet have no vertical dof: nothing to settle
        settle_time = 0.0 if pm.support == "pressed" else float(settings["settle_time"])
        settle(st, settle_time, dt_req)
        steps = math.ceil(settle_time / dt_req - 1e-9)

        t_out = output_grid(sc.duration, sc.output_dt)
        n_out = len(t_out)
        self.start_rows(n_out, u0, self.mu_c > 0)
        max_pen = float(settings["max_penetration"])
        v_limit = speed_limit(self.motion, t_out, float(settings["max_speed"]))
        self.pen_max = 0.0
        track_max = 0.0
        h = h_min = dt_req
        for i in range(n_out):
            t_a = float(t_out[i])
            if i < n_out - 1:
                span = t_out[i + 1] - t_a
                h, n_sub = substeps(span, dt_req)
            if abs(h - float(pm.plant.time_step())) > 1e-12 * h:
                raise BackendError(
                    f"output interval {span:.6g} s is not a whole number of steps of {dt_req:.6g} s "
                    "(Drake's time step is fixed at build time; the last interval is shorter)",
                    kind="numerical",
                    t=t_a,
                )
            if i == n_out - 1:  # the last row: the velocity a next step would get
                xv = st.qv()
                xv[fv : fv + 2] = (self.motion.position(t_a + h) - xv[fq : fq + 2]) / h
                st.set_qv(xv)
                self.record(i, t_a, max_pen)
                break
            h_min = min(h_min, h)
            ts = t_a + h * np.arange(n_sub)
            targets = self.motion.position(ts + h)
            # the state is written once a step, with the finger's velocity for that step: the
            # state a step reaches is only read (never evaluated) before the next step's
            # velocity goes in, so it is set in the context at the end of the row
            xn = st.qv()
            t_next = (ts + h).tolist()  # the same values as Python floats
            set_qv, evaluate, set_time = st.set_qv, st.evaluate, st.ctx.SetTime
            for k, (tx, ty) in enumerate(targets.tolist()):
                xn[fv] = (tx - xn[fq]) / h
                xn[fv + 1] = (ty - xn[fq + 1]) / h
                xn[fv + 2] = 0.0
                set_qv(xn)
                values = evaluate(xn)
                if k == 0:
                    self.record(i, t_a, max_pen, xn)
                xn = values.get_vector(0).CopyToVector()
                set_time(t_next[k])
                steps += 1
                d = math.hypot(xn[fq] - tx, xn[fq + 1] - ty)
                if d > track_max:
                    track_max = d
            st.set_qv(xn)
            if not np.all(np.isfinite(xn)):
                raise BackendError(
                    f"the Drake state is not finite at t = {t_out[i + 1]:.6g} s",
                    kind="nan",
                    t=float(t_out[i + 1]),
                )
            vx, vy, _ = planar_v(pm, nq)
            speed = math.hypot(xn[vx], xn[vy])
            if speed > v_limit:
                raise BackendError(
                    f"object speed {speed:.3g} m/s exceeds {v_limit:.3g} m/s at t = {t_out[i + 1]:.6g} s",
                    kind="unstable",
                    t=float(t_out[i + 1]),
                )

        return self.trajectory(
            t_out,
            "drake",
            sc.name,
            {
                "engine": "drake",
                "engine_version": _drake_version(),
                "penetration_max_m": float(self.pen_max),
                "tracking_error_max_m": float(track_max),
                "support_points": int(pm.n_support),
                "support": pm.support,
                "support_pressure": scenario_pressure(sc, self.obj).kind,
                "steps": int(steps),
                "dt_min_s": float(h_min),
            },
        )

    def record(self, i: int, t: float, max_pen: float, x: Array | None = None) -> None:
        """Fill output row ``i`` (time ``t``) from the current state and the evaluated step;
        ``x``: that state [q; v] when the caller has it (read from the context otherwise)."""
        pm, sc, r = self.pm, self.scenario, self.rows
        xv = self.st.qv() if x is None else x
        fq = pm.finger_q
        fpos = np.array([xv[fq], xv[fq + 1]])
        x, y, th = get_pose(pm, xv)
        r["finger"][i] = fpos
        r["pose"][i] = (x, y, math.degrees(th))
        cnt, pos, force, tangential, depth = self.finger_contact(xv)
        if depth > self.pen_max:
            self.pen_max = depth
            if depth > max_pen:
                raise BackendError(
                    f"the finger penetrates the object by {depth:.3g} m (max_penetration {max_pen:.3g} m) "
                    f"at t = {t:.6g} s",
                    kind="penetration",
                    t=t,
                )
        r["normal_force"][i] = force if cnt else 0.0
        if self.mu_c > 0:
            r["tangential_force"][i] = tangential if cnt else 0.0
            if not cnt:
                mode = ""
            elif force > 0.0:
                mode = "slide" if abs(tangential) >= SLIDE_RATIO * self.mu_c * force else "stick"
            else:
                mode = self.friction_prev
            r["finger_contact"][i] = mode
            self.friction_prev = mode
        self.label_row(r, i, t, sc, cnt, pos, fpos, (x, y, th))
