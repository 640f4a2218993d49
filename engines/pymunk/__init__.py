"""The pymunk (Chipmunk 2-D) backend: :class:`PymunkSimulator`.

The package is split by concern: :mod:`.model` (building the space and the support recipe),
:mod:`.friction` (the implicit support-friction solver), :mod:`.stepping` (one push: the
driven finger and the step loop), :mod:`.readout` (the contact from pymunk's arbiters),
:mod:`.checks` (failure detection) and :mod:`.backend` (:class:`PymunkSimulator`).

The world is a pymunk space seen from above, gravity 0. The finger is a kinematic disc, the
object a dynamic convex polygon (an ellipse becomes the inscribed ``ellipse_sides``-gon of
:func:`pushpose.engines.support.engine_outline`, 1024 sides by default; above 256 sides the
finger's shape is re-added before every step, because Chipmunk caches a pair's closest
vertices in 8 bits, see :data:`.model.CACHED_VERTEX_LIMIT`) with the scenario's mass and the moment of
inertia ``m * gyration_sq`` of the *true* shape. A linear support pressure
(``[plane.pressure]``, :mod:`pushpose.pressure`) is a linear density: the body's
``center_of_gravity`` is then its centre of mass (body frame, the area centroid staying the
body's origin and pose) and its moment the one about it. Finger-object friction is pymunk's own
contact friction: an arbiter's friction is the product of its two shapes', so the object
shape has friction 1 and the finger shape ``contact.mu`` (0 for the paper's frictionless
finger); elasticity is 0 and polygons have radius 0. pymunk is imported only when a push runs.

Support (object-plane) friction
-------------------------------
pymunk has no uniform-pressure Coulomb friction, so the backend adds it. The weight ``m g``
is carried by N support points ``p_i`` (body frame) with weights ``w_i``
(:func:`pushpose.engines.support.support_points`, a midpoint rule of the footprint, or
the scenario's support points and loads, or the cells weighted by a linear density:
:func:`pushpose.engines.support.pressure_support`);
point i carries the Coulomb force ``mu w_i m g`` against its own sliding velocity ``v_i``.

``support = "implicit"`` (the default) solves it *implicitly* on the body velocity, in the
object's velocity callback, which pymunk calls after the position update and collision
detection and before the contact solve (no other force acts on the object). With
``V = (v_x, v_y, omega)`` in the body frame, ``v_i(V) = (v_x - omega p_iy, v_y + omega p_ix)``,
``M = diag(m, m, I)`` and ``v*`` the velocity the callback is handed, the new velocity
minimises the strictly convex

    f(V) = 1/2 (V - v*)^T M (V - v*) + dt * sum_i mu w_i m g |v_i(V)|,

whose optimality condition ``M (V - v*) in -dt sum_i mu w_i m g J_i^T d|v_i|`` is backward
Euler of the friction law: friction acts at the end-of-step velocity, with the subgradient
(static friction) wherever a point is at rest.

* Solver (:class:`~.friction.ImplicitSupportFriction`, a numba kernel): damped Newton with
  Armijo backtracking on the smoothed ``|v| ~ sqrt(|v|^2 + eps^2)``, ``eps = 1e-6 mu g dt``,
  started from the explicit step; Cholesky on the 3x3 Hessian. The smoothing only changes
  the force of a point sliding slower than eps. ``meta['friction_solver']`` counts the
  Newton iterations.
* Exact stop: V = 0 is the minimiser exactly when ``M v*/dt`` is a friction wrench the
  points can supply (the subgradient condition at 0). Since f is convex, the solver tests
  it by comparing the *unsmoothed* f at 0 and at its Newton solution, and returns exactly
  0 when ``f(0) <= f(V)``: an object at rest stays at rest and a sliding one stops in
  finite time, without creep. A translation decelerates by exactly ``mu g dt`` per step
  (the points' centroid is the body's).
* Coupling with the finger contact (``coupling = "contact"``, the default). Friction solved
  alone before the contact impulse is a splitting: friction sees the pre-contact velocity,
  and while the object is slower than ``mu g dt`` (the first milliseconds of a push from
  rest) it stops the object every step, so the contact impulse alone (a frictionless-plane
  motion) sets the direction of motion, a first-order error much larger than the coupled
  one (see the tests). So the callback reads the step's finger contact (normal ``n`` into
  the object, point ``r`` on it) and minimises f subject to the non-penetration row
  ``a . V >= n . v_f`` (``a = (R^T n, r x n)``, ``v_f`` the finger velocity the solve sees),
  which is exactly what pymunk's solver will enforce (restitution 0; pymunk corrects overlap
  with separate bias velocities). When the row is active (its multiplier >= 0) the
  equality-constrained problem is solved by the same Newton in the row's 2-D null space.
  Only the *friction* impulse is applied; pymunk then computes the contact impulse, which
  for one frictionless contact equals the row's multiplier. The step is then backward Euler
  of friction and contact together. A frictional finger (``contact.mu > 0``) is left to
  pymunk, outside the predictor (first-order splitting there). ``coupling = "none"`` is the
  plain splitting.

The naive recipes, kept so the harness can show why they are wrong (engines.md):

* ``"pivots"``: N PivotJoints to the static body at the support points, ``max_bias = 0``,
  ``max_force = w_i mu m g``. Chipmunk clamps each joint's impulse after solving it with
  its effective-mass matrix K, so friction points along ``-K^-1 v`` rather than ``-v``,
  whatever N, iterations or dt.
* ``"pivot_gear"``: one PivotJoint (``max_force = mu m g``) and one GearJoint
  (``max_force = mu m g (1/A) int |p| dA``, the torque of uniform pressure about the
  centroid, :func:`~.model.torque_bound`) limit force and torque independently: the pushed
  triangle does not turn.

Finger motion and contact depth
-------------------------------
The kinematic finger is driven by velocity. Before step k its velocity is the mean over
the step, ``(P(t_k) - x_finger) / dt``, so pymunk's position update lands exactly on the
prescribed path P (the tracking error is measured anyway, ``tracking_error_max_m``).
Inside the step (the velocity callback) the velocity the contact solve sees is set to the
*next* step's mean velocity, so the object leaves the step with the velocity it will
move with (no one-step lag, which would make pymunk's overlap correction push the object
in a frictionless direction), plus ``0.5 * depth / dt`` along the normal, which steers the
true contact depth to 0 through the same friction-consistent solve. The finger's collision
disc is ``contact_margin`` larger than the true one, so second-order drift never opens the
contact for a step; contact depths and the readout use the true radius, and pymunk's own
overlap correction only acts beyond ``collision_slop``.
The internal step is ``dt`` rounded down so an output interval is a whole number of steps.

Readout
-------
The contact point on the object (world) and the normal come from the finger-object
arbiter, the normal force from its impulse / dt. ``u`` is the finger-frame angle of
(contact point - finger centre), continuous from ``u0``; ``s`` is ``s_of_point`` of the
contact point in the body frame. The contact is ``"vertex"`` when that point lies within
:data:`~.readout.VERTEX_TOL_M` of a polygon vertex (Chipmunk reports the vertex itself
there), else ``"edge"``. For an ellipse (``"smooth"``), u and s are read at the engine's
poses from the true ellipse's point nearest the finger centre, since the polygon's facet
normals would quantise u. It is ``"none"`` (NaN u and s, force 0) when there is no arbiter,
or the arbiter has no impulse and the true gap exceeds :data:`~.readout.CONTACT_GAP_TOL`.
Row 0 is the initial state (u = u0 exactly) with the mean normal force over the first output
interval (the first steps' impulses also carry the start from rest). For an ellipse the
object starts shifted by the (tiny) gap between its polygon and the finger, so they touch.
Events (``edge_to_vertex``, ``vertex_to_edge``, ``contact_lost``, ``recontact``,
``at_rest``, ``segment``) are detected at every step.

Failure detection (:class:`~pushpose.errors.BackendError`, :mod:`.checks`)
-------------------------------------------------------------------------
* ``"nan"``: a non-finite object position or velocity.
* ``"penetration"``: a true contact depth beyond ``max_penetration``.
* ``"unstable"``: the object's centroid speed, or its angular speed times its radius, above
  :data:`~.checks.UNSTABLE_SPEED_FACTOR` times the finger's top speed plus a floor: an
  inelastic finger and dissipative friction cannot make the object outrun the finger.
* ``"lost_contact"``: the finger's half-radius disc swept through the object during a step
  without contact (tunnelling); and, after the run, no contact on output rows where the
  analytic model still has it (:class:`pushpose.engines.common.EngineSimulator`). A contact
  that ends where the exact model's ends too (the finger slowing down, sliding off a vertex,
  the object turning away on a frictionless plane) is a legitimate ``contact_lost`` event, as
  is the finger catching the object again later.

The defaults (dt, support_points) were chosen by measured convergence in dt (first order)
and N (about 1/N) on the Figure 5 triangle; the figures are what ``pushpose converge``
reports and what the tests in ``tests/test_pymunk_backend.py`` hold to.
"""

from __future__ import annotations

from .backend import PymunkSimulator
from .checks import UNSTABLE_SPEED_FACTOR
from .friction import ImplicitSupportFriction
from .model import torque_bound
from .readout import CONTACT_GAP_TOL, VERTEX_TOL_M

__all__ = [
    "CONTACT_GAP_TOL",
    "UNSTABLE_SPEED_FACTOR",
    "VERTEX_TOL_M",
    "ImplicitSupportFriction",
    "PymunkSimulator",
    "torque_bound",
]
