"""MuJoCo backend: a disc or ellipse finger pushing an object on distributed support points.

The package is split by concern: :mod:`.settings` (tunables and fixed dimensions),
:mod:`.model` (building the :class:`mujoco.MjSpec`, settling the supports), :mod:`.stepping`
(one push: the driven finger and the step loop), :mod:`.readout` (output rows from the
contacts), :mod:`.checks` (failure detection) and :mod:`.backend` (:class:`MujocoSimulator`).

The model:

* **Object**: a body on x and y slide joints and a z hinge, its origin at the area centroid,
  so its ``qpos`` is the pose (x, y, theta). Its side walls, held clear of the floor at the
  height of the finger, are one convex mesh, a prism of the polygon. An ellipse is by
  default MuJoCo's ellipsoid primitive with the same semi-axes, which the finger's side
  touches at its equator, so its contact normal is the ellipse's; the prism of the 128-gon
  of :func:`pushpose.engines.support.engine_outline` (``ellipse_walls = "mesh"``) has one
  normal per facet, which quantises u. The walls collide with the finger and nothing else.
* **Support**, ``support = "feet"`` (default): the N weighted points of
  :func:`pushpose.engines.support.support_points`, each a small sphere on its *own* child
  body with a vertical slide joint and mass ``m w_i``. A foot's time-averaged load is then
  its own weight whatever the object does, so the pressure stays as prescribed; the object
  body keeps the rest of the inertia, so the total inertia about the centroid is
  ``m eta^2`` and the total mass ``m`` (plus the small mass MuJoCo needs on a moving body).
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
  normal force as the solver likes, and it loads the fastest-sliding spheres, so a spinning
  object's friction torque comes out too high (see the tests and
  ``/work/shared/notes/engines.md``).
* **Support contacts** are explicit floor-sphere pairs, with friction ``plane.mu``, condim 3
  (1 on a frictionless plane), the ``cone`` setting, normal time constant
  ``support_solref`` and friction time constant ``support_friction_solref`` (default
  ``2 dt``, the smallest MuJoCo allows). MuJoCo's friction is a velocity servo clipped by
  the cone: a point sliding slower than about ``mu g tau`` feels viscous rather than
  Coulomb friction, hence the small tau. Sliding feet still hop (soft elliptic cones push
  sliding contacts apart); their time-averaged loads are their weights.
* **Finger**: a heavy body (``finger_mass``) on x and y slides whose velocity is set before
  every step to ``(p(t + h) - q) / h``, the prescribed position one step ahead minus where it
  is: with semi-implicit Euler the position after the step is the prescribed one up to
  ``h^2 F / M``. A disc is a vertical cylinder of its radius, taller than the walls, so it
  meets them with its side (a line contact, reported as two points, averaged); an ellipse
  finger is an ellipsoid with its semi-axes, turned by the finger angle and touching at its
  equator. Line fingers are not modelled. Finger and walls both have condim 1 and friction
  0 when ``contact.mu == 0``, else condim 3 with friction ``contact.mu``; the contact itself
  is the explicit pair ``finger_walls`` with the same condim and friction (MuJoCo then skips
  the dynamic one), because only a pair takes a friction time constant. Margins are 0.
* **Finger friction** (``contact.mu > 0``; elliptic cone, condim 3, no torsion). MuJoCo's
  friction rows are a velocity servo ``a_t = -b v_t`` (``b = 2 / tau``, no position term)
  clipped by the soft cone, and two failure modes pull ``tau`` apart: a *sliding* contact
  is pushed apart (the convex soft-contact solution leaves a separating normal residual of
  about ``mu_c |b v_slip|``), so a small tau makes a fast-slipping finger chatter off the
  object; a *sticking* contact creeps (the servo has no ``J' v`` term, so a contact rolling
  with the object drifts at about ``(J' v)_t / b``), so a large tau lets the error in u
  grow over a long stick phase. The pair's friction time constant therefore follows the
  contact's zone: ``contact_friction_solref`` while its force in the step just taken was
  inside the cone (sticking), ``contact_slide_friction_solref`` while on it (sliding; the
  force there is ``mu_c N`` whatever tau, which only sets the spurious separation).
  The trajectory then carries the analytic model's two columns: ``tangential_force`` (N,
  on the object along the finger tangent z x n) and ``finger_contact``, ``"slide"`` when
  the row's force is on the cone (to :data:`~.settings.SLIDE_RATIO`), ``"stick"`` inside
  it, ``""`` without contact or before the first step; a row whose contact parted for the
  step keeps the previous mode. Both are one step's force, so they chatter with the contact.
* **Collision tolerance** ``ccd_tolerance`` is tightened from MuJoCo's 1e-6: with it the
  mesh-cylinder contact at near-zero depth now and then came back with a turned normal, a
  push in a wrong direction.

The defaults were chosen by measurement on the Figure 5 triangle; the agreement they give
is what ``pushpose run`` on the bundled sweeps and ``pushpose converge`` report, and what
the tests in ``tests/test_mujoco_backend.py`` hold to.

Importing this package imports MuJoCo; ``import pushpose`` never does (the registry loads it
by name).
"""

from __future__ import annotations

from .backend import MujocoSimulator
from .checks import ContactWatch, check_health
from .model import MujocoModel, build_model, build_spec, settle, support_normal_forces
from .settings import SETTINGS

__all__ = [
    "SETTINGS",
    "ContactWatch",
    "MujocoModel",
    "MujocoSimulator",
    "build_model",
    "build_spec",
    "check_health",
    "settle",
    "support_normal_forces",
]
