"""The Drake backend's tunables (``[backends.drake]`` in a scenario) and geometry constants.

Importing this module does not import Drake.
"""

from __future__ import annotations

from pushpose.engines.common import (
    MAX_PENETRATION,
    MAX_SPEED,
    MAX_SUPPORT_POINTS,
    REFERENCE_CHECK,
    VERTEX_TOLERANCE,
)
from pushpose.simulator import Setting

__all__ = [
    "BODY_Z",
    "FINGER_HALF",
    "PLATE_THICKNESS",
    "SETTINGS",
    "SUPPORT_RADIUS",
    "WALL_HALF",
    "WALL_THICKNESS",
]

# Heights (m): the object's body frame above the floor and the wall prism's half-height about
# it; the finger is taller than the walls, so it meets them with its side. No tilting dofs:
# heights do not enter the planar dynamics.
BODY_Z = 0.02
WALL_HALF = 0.005
#: Inward depth of a wall box ("walls" = "boxes"), m: far more than any penetration.
WALL_THICKNESS = 2e-3
FINGER_HALF = 0.01
#: Radius of a support sphere ("feet", "spheres"), m: it only sets where the floor contact is.
SUPPORT_RADIUS = 1e-3
#: Thickness of the hydroelastic base plate, m.
PLATE_THICKNESS = 1e-3

SETTINGS: tuple[Setting, ...] = (
    Setting(
        "dt",
        1e-3,
        "s",
        "time step (shortened to divide the output interval; fixed at build time)",
        minimum=1e-6,
    ),
    Setting(
        "support",
        "pressed",
        "",
        "support recipe: 'pressed' (each support sphere fixed to the planar object at the depth "
        "where Drake's point-contact force is its share of the weight: no vertical dof), 'feet' "
        "(each support sphere on its own vertical prismatic joint, "
        "point contact), 'hydroelastic' (a rigid plate with a finely triangulated base on a "
        "compliant half-space) or 'spheres' (naive: the spheres welded to one free rigid body)",
        choices=("feet", "pressed", "hydroelastic", "spheres"),
    ),
    Setting(
        "support_points",
        144,
        "",
        "requested number of support points or base triangles (actual N in meta['support_points'])",
        minimum=1,
        maximum=MAX_SUPPORT_POINTS,
    ),
    Setting(
        "support_rule",
        "gauss",
        "",
        "where the feet sit: 'midpoint' (one per cell, the MuJoCo backend's points) or 'gauss' "
        "(three per sub-triangle; polar Gauss rule on an ellipse)",
        choices=("midpoint", "gauss"),
    ),
    Setting(
        "walls",
        "tangent",
        "",
        "the walls the finger touches: 'convex' (one convex prism, or the ellipsoid of "
        "ellipse_walls; a disc finger is a cylinder; Drake's penetration query is FCL's portal "
        "refinement), 'boxes' (one thin box per edge, an ellipse's circumscribed ellipse_sides-gon; "
        "a disc finger is a sphere at wall height, whose penetration of a box is in closed form; "
        "an acute polygon vertex keeps a 1 um post; an ellipse finger always meets the convex prism) "
        "or 'tangent' (a polygon pushed by a disc: one box on the edge or vertex nearest the "
        "finger, re-posed when that changes, so the finger never touches two edges' boxes at "
        "once; an ellipse: one box on its tangent plane at the "
        "contact, re-posed before every step, and an ellipse finger a sphere re-posed so that it "
        "touches the box at the finger's contact point, so the box-sphere query gives the exact "
        "normal and depth)",
        choices=("tangent", "boxes", "convex"),
    ),
    Setting(
        "ellipse_walls",
        "mesh",
        "",
        "an ellipse's walls: 'mesh' (convex prism of the 128-gon) or 'ellipsoid' (Drake's primitive)",
        choices=("mesh", "ellipsoid"),
    ),
    Setting(
        "ellipse_sides",
        512,
        "",
        "sides of the inscribed polygon an ellipse's mesh walls are (each facet has one normal)",
        minimum=8,
    ),
    Setting(
        "contact_approximation",
        "tamsi",
        "",
        "MultibodyPlant discrete_contact_approximation: 'tamsi' (the TAMSI solver) or "
        "'lagged', 'similar', 'sap' (the SAP solver with that contact model)",
        choices=("lagged", "similar", "sap", "tamsi"),
    ),
    Setting(
        "point_stiffness",
        1e4,
        "N/m",
        "point-contact stiffness of a support sphere on the floor (series of the two geometries)",
        minimum=1e-9,
    ),
    Setting(
        "finger_stiffness",
        3e4,
        "N/m",
        "point-contact stiffness of the finger on the object's walls (1e5 lost two frictionless "
        "pushes early: as the normal force fades, its depth F/k reaches 0 and the point pair, "
        "reported only at positive depth, drops out a few steps early; 1e4 turned one Figure 5 "
        "push 1.49 deg off)",
        minimum=1e-9,
    ),
    Setting(
        "dissipation",
        1.0,
        "s/m",
        "Hunt-Crossley dissipation of every contact (tamsi, similar, lagged)",
        minimum=0.0,
    ),
    Setting(
        "relaxation_time",
        0.0,
        "s",
        "SAP's linear-model relaxation time ('sap' only); 0 means dt",
        minimum=0.0,
    ),
    Setting(
        "hydroelastic_modulus",
        1e6,
        "Pa",
        "hydroelastic modulus of the compliant floor ('hydroelastic' only)",
        minimum=1e-9,
    ),
    Setting(
        "slab_thickness",
        0.01,
        "m",
        "thickness of the compliant floor's pressure field ('hydroelastic' only)",
        minimum=1e-9,
    ),
    Setting(
        "finger_mass",
        10.0,
        "kg",
        "mass of the velocity-driven finger body (its velocity is reset every step; a heavier one "
        "loosens SAP's convergence test, which scales with the momentum: 1e5 kg made the error "
        "grow as dt shrank)",
        minimum=1e-6,
    ),
    Setting(
        "settle_time",
        0.1,
        "s",
        "time the supports settle under gravity before the push (object and finger held still; "
        "'pressed' has nothing to settle)",
        minimum=0.0,
    ),
    MAX_PENETRATION,
    VERTEX_TOLERANCE,
    MAX_SPEED,
    REFERENCE_CHECK,
)
