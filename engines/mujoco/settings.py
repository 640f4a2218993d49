"""The MuJoCo backend's settings and the fixed dimensions of its model."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pushpose.engines.common import (
    MAX_ITERATIONS,
    MAX_PENETRATION,
    MAX_SPEED,
    MAX_SUPPORT_POINTS,
    VERTEX_TOLERANCE,
)
from pushpose.simulator import Setting

__all__ = [
    "BODY_MASS_FRACTION",
    "BODY_Z",
    "FINGER_BITS",
    "FINGER_HALF",
    "SETTINGS",
    "SLIDE_RATIO",
    "SUPPORT_RADIUS",
    "WALL_BITS",
    "WALL_HALF",
    "setting_value",
]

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
WALL_BITS = (1, 2)  # contype, conaffinity
FINGER_BITS = (2, 1)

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
        maximum=MAX_SUPPORT_POINTS,
    ),
    Setting(
        "ellipse_walls",
        "ellipsoid",
        "",
        "an ellipse's walls: 'ellipsoid' (MuJoCo's "
        "smooth primitive, touched at its equator) or 'mesh' (prism of the 128-gon, "
        "whose facet normals quantise u)",
        choices=("ellipsoid", "mesh"),
    ),
    Setting(
        "cone",
        "elliptic",
        "",
        "friction cone ('pyramidal' is anisotropic)",
        choices=("elliptic", "pyramidal"),
    ),
    Setting(
        "foot_mass_fraction",
        1.0,
        "",
        "feet: the largest fraction of its share m w_i of the mass a foot carries; the rest "
        "goes to the object body and the foot's load is made up by a constant force down its "
        "slide (smaller: a sliding foot that MuJoCo launches falls back sooner)",
        minimum=1e-6,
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
    Setting(
        "iterations", 100, "", "constraint solver (Newton) iterations", minimum=1, maximum=MAX_ITERATIONS
    ),
    Setting("tolerance", 1e-10, "", "constraint solver tolerance", minimum=0.0),
    Setting(
        "ccd_tolerance",
        1e-12,
        "m",
        "convex collision (GJK/EPA) tolerance; MuJoCo's 1e-6 gives wrong normals at near-zero depth",
        minimum=0.0,
    ),
    Setting("ccd_iterations", 200, "", "convex collision iterations", minimum=1, maximum=MAX_ITERATIONS),
    Setting("finger_mass", 1e4, "kg", "mass of the velocity-driven finger body", minimum=1e-6),
    Setting(
        "settle_time",
        0.05,
        "s",
        "time the supports settle under gravity before the push (object and finger held still)",
        minimum=0.0,
    ),
    MAX_PENETRATION,
    Setting(
        "contact_gap",
        1e-5,
        "m",
        "a finger-object gap up to this still counts as "
        "contact, with zero force (soft contacts part for a step now and then)",
        minimum=0.0,
    ),
    VERTEX_TOLERANCE,
    Setting(
        "lost_contact_steps",
        5,
        "",
        "fail (kind 'lost_contact') when MuJoCo reports no "
        "contact for more steps than this while finger and object overlap by more than "
        "contact_gap (a real separation is reported as contact 'none')",
        minimum=1,
    ),
    MAX_SPEED,
)

DEFAULTS = {s.name: s.default for s in SETTINGS}


def setting_value(settings: Mapping[str, Any], name: str) -> Any:
    return settings[name] if name in settings else DEFAULTS[name]
