"""The Bullet backend's settings and the fixed dimensions of its model."""

from __future__ import annotations

from pushpose.engines.common import MAX_ITERATIONS, MAX_PENETRATION, MAX_SPEED, VERTEX_TOLERANCE
from pushpose.simulator import Setting

__all__ = [
    "BODY_Z",
    "FLAT_HALF",
    "MAX_BODIES",
    "MAX_LINKS",
    "MAX_SUPPORT_POINTS",
    "SETTINGS",
    "SUPPORT_RADIUS",
    "TINY_MASS",
    "WALL_HALF",
]

#: Height (m) of the object's frame above the floor; the walls extend WALL_HALF about it
#: and the finger sphere is centred at it. Heights do not enter the planar dynamics.
BODY_Z = 0.02
#: Half-height (m) of the tall walls (``walls = "prism"``).
WALL_HALF = 0.005
#: Half-height (m) of the flat walls (``walls = "flat"``, the default): thin on purpose. GJK
#: puts the sphere's contact point on a wall up to tens of um off the sphere's height (65 um
#: on a 512-gon, so a normal tilted 0.4 deg out of the plane), and the contact's second
#: friction row, Bullet's tangent x normal, is then not vertical: its in-plane part, along
#: the normal, takes the cone's share, and the in-plane finger friction fell as low as
#: 0.03 mu f_n. Walls 2 um high keep the tilt below FLAT_HALF / r (1e-4 for a 9 mm finger;
#: reports/engines/bullet-heldout/README.md), and in the plane GJK's normal on a 512-gon
#: is off by about 1 deg instead of 3.5 deg (reports/engines/bullet-ellipse/).
FLAT_HALF = 1e-6
#: Radius of a support sphere, m (it only sets where the floor contact is).
SUPPORT_RADIUS = 1e-3
#: Mass of the massless-in-principle links of the joint chains (x and y slides), kg.
TINY_MASS = 1e-6
#: ``createMultiBody`` quietly builds fewer joints above this many links, and pybullet's
#: joint-state calls fail on a multibody of more degrees of freedom (even one from a URDF,
#: ``reports/engines/bullet-feet-groups/urdf_build.txt``): so more feet go on more bodies.
MAX_LINKS = 128
#: Most multibodies of feet one object may have (a bound on the build, not on accuracy).
MAX_BODIES = 64
#: The most support points a request may name: MAX_BODIES multibodies of at most
#: MAX_LINKS - 3 feet ('feet_z', one link a foot; 'feet' fits a third as many, refused when
#: the model is built). A larger request could build no model, and generating its points
#: alone did not finish in 120 s (reports/audit/bad-input-before.txt).
MAX_SUPPORT_POINTS = MAX_BODIES * (MAX_LINKS - 3)

SETTINGS: tuple[Setting, ...] = (
    Setting("dt", 1e-3, "s", "time step (shortened so output times fall on steps)", minimum=1e-6),
    Setting(
        "support",
        "feet",
        "",
        "support recipe: 'feet' (each support sphere on its own local x, y and z slides, the "
        "x and y held by stiff motors), 'feet_z' (the MuJoCo construction: each sphere on a "
        "z slide only; biased in Bullet) or 'box' (naive: one prism on the ground, Bullet's "
        "default pyramid friction)",
        choices=("feet", "feet_z", "box"),
    ),
    Setting(
        "support_points",
        63,
        "",
        "requested number of support points (at most this many: 7 k_i^2 on fan triangle i of a "
        "polygon with 'radon', 3 k^2 with 'gauss', at least one sub-triangle each; the "
        "actual N is in meta['support_points']; above 41 with 'feet' (125 with 'feet_z') "
        "the feet go on several multibodies whose planar joints follow the object's by gear "
        "constraints)",
        minimum=1,
        maximum=MAX_SUPPORT_POINTS,
    ),
    Setting(
        "quadrature",
        "radon",
        "",
        "the feet's support rule: 'radon' (Radon's degree-5 7-point rule on k_i^2 sub-triangles "
        "of the fan from vertex 0; an ellipse a polar Gauss-Jacobi x equal-angle rule) or "
        "'gauss' (the earlier 3-point Gauss rule on the fan about the centroid; midpoint "
        "cells on an ellipse)",
        choices=("radon", "gauss"),
    ),
    Setting(
        "cone",
        True,
        "",
        "Bullet's cone friction (enableConeFriction) for the feet recipes; false: pyramid",
    ),
    Setting(
        "foot_mass",
        1e-3,
        "kg",
        "mass of a foot with 'feet' (the rest of its load is a constant applied force)",
        minimum=1e-9,
    ),
    Setting(
        "foot_gain",
        1.0,
        "",
        "position gain of the motors holding a foot's x and y slides at 0 ('feet')",
        minimum=0.0,
    ),
    Setting("foot_max_force", 100.0, "N", "force bound of the motors holding a foot's slides", minimum=0.0),
    Setting(
        "iterations",
        50,
        "",
        "Bullet's solver iterations per step (numSolverIterations)",
        minimum=1,
        maximum=MAX_ITERATIONS,
    ),
    Setting(
        "residual_threshold",
        1e-11,
        "",
        "Bullet's solverResidualThreshold: the solver stops iterating when the residual falls below it",
        minimum=0.0,
    ),
    Setting(
        "gear_erp",
        0.2,
        "",
        "error reduction parameter of the gear constraints tying further multibodies of feet "
        "to the object's planar joints (the share of their position drift fed back per step)",
        minimum=0.0,
    ),
    Setting("finger_mass", 1e5, "kg", "mass of the velocity-driven finger links", minimum=1e-6),
    Setting(
        "ellipse_sides",
        512,
        "",
        "sides of the inscribed polygon (equal parameter steps) that is an ellipse's walls "
        "(with prism walls, 128 facets put the normal off near the ends: 0.59 deg against 0.26 "
        "deg on disc-ellipse sample 4, reports/engines/bullet_error_split.txt)",
        minimum=8,
    ),
    Setting(
        "walls",
        "auto",
        "",
        "the height of the object's walls, a convex hull of the outline: 'flat' (half-height "
        "1 um about the finger centre: the contact normal stays in the plane, so the finger's "
        "friction rows do too; on an ellipse's 512-gon Bullet's sphere-hull GJK normal is off "
        "about 1 deg instead of 3.5 deg, disc-ellipse's worst sample 0.695 -> 0.257 deg, and "
        "an ellipse pushed by a frictional finger 17.5 -> 0.28 deg), 'prism' (half-height "
        "5 mm, the earlier walls) or 'auto' (flat for the feet recipes, every shape); "
        "reports/engines/bullet-ellipse/, reports/engines/bullet-heldout/; the 'box' recipe "
        "stands its own prism on the floor",
        choices=("auto", "prism", "flat"),
    ),
    Setting(
        "collision_margin",
        1e-6,
        "m",
        "collision margin of the object's convex walls (Bullet's default 1 mm rounds the shape)",
        minimum=0.0,
    ),
    Setting(
        "settle_time",
        0.05,
        "s",
        "time the feet settle under their loads before the push (object and finger held still)",
        minimum=0.0,
    ),
    Setting(
        "contact_breaking",
        0.02,
        "m",
        "Bullet's contactBreakingThreshold: a contact point stays in its manifold, with the "
        "normal it was made with, until it drifts this far",
        minimum=1e-9,
    ),
    MAX_PENETRATION,
    Setting(
        "contact_gap",
        1e-5,
        "m",
        "a finger-object gap up to this still counts as contact, with zero force",
        minimum=0.0,
    ),
    VERTEX_TOLERANCE,
    MAX_SPEED,
)
