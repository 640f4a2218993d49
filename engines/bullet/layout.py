"""How the feet recipes share the object's mass out: the support points, the feet's masses,
the multibody each foot is on, and the mass and inertia left to the object's links.

Pure numpy (no pybullet), so the backend can refuse settings that cannot be built, as a
scenario error naming the setting, before it connects a client
(:meth:`~pushpose.engines.bullet.backend.BulletSimulator.unsupported`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pushpose.geometry import ObjectShape
from pushpose.pressure import SupportPressure

from .settings import MAX_BODIES, MAX_LINKS, TINY_MASS
from .support import bullet_support

__all__ = ["FeetLayout", "LayoutError", "feet_layout", "feet_per_body"]

Array = NDArray[np.float64]


class LayoutError(ValueError):
    """Settings whose feet cannot be built: ``setting`` names the one to change."""

    def __init__(self, setting: str, reason: str):
        self.setting = setting
        self.reason = reason
        super().__init__(reason)


@dataclass(frozen=True)
class FeetLayout:
    """The feet of one object.

    ``points`` (N, 2) m in the body frame and ``weights`` (N,) (summing to 1) are the
    support points; ``groups`` the feet (indices into them) of each multibody;
    ``foot_masses`` (N,) kg the spheres' masses and ``feet_masses`` (N,) kg each foot's
    whole chain (the sphere and, with ``"feet"``, its two light slide links);
    ``m_obj`` kg, ``c_obj`` (2,) m and ``izz`` kg m^2 are the mass, centre of mass and
    inertia about it left to the object's hinge links, so that the object, feet included,
    has the scenario's mass, centre of mass and inertia.
    """

    points: Array
    weights: Array
    groups: list[Array]
    foot_masses: Array
    feet_masses: Array
    m_obj: float
    c_obj: Array
    izz: float


def feet_per_body(support: str) -> int:
    """Most feet one multibody carries: its 3 planar links plus 3 ("feet") or 1 link per foot
    within :data:`~.settings.MAX_LINKS`."""
    return (MAX_LINKS - 3) // (3 if support == "feet" else 1)


def feet_layout(
    shape: ObjectShape, pressure: SupportPressure | None, settings: Mapping[str, Any], mass: float
) -> FeetLayout:
    """The feet of ``shape`` (of ``mass`` kg, support ``pressure``, None: uniform) under the
    ``"feet"`` or ``"feet_z"`` recipe of ``settings``.

    Raises :class:`LayoutError` naming ``support_points`` when the feet need more than
    :data:`~.settings.MAX_BODIES` multibodies, ``foot_mass`` when the ``"feet"`` would carry
    more mass or inertia than the object has, and, for ``"feet_z"`` (whose feet carry all
    of it), ``support_points`` when its multibodies' links leave no mass and ``support`` when
    its points have more inertia than the object (points outside its radius of gyration,
    e.g. the tripod's three).
    """
    support = str(settings["support"])
    points, weights = bullet_support(
        shape, pressure, int(settings["support_points"]), str(settings["quadrature"])
    )
    n = len(weights)
    cap = feet_per_body(support)
    n_bodies = -(-n // cap)
    if n_bodies > MAX_BODIES:
        raise LayoutError(
            "support_points",
            f"{n} support points need {n_bodies} multibodies of at most {cap} feet, more than "
            f"{MAX_BODIES}; lower support_points",
        )
    groups = np.array_split(np.arange(n), n_bodies)
    com = np.zeros(2) if pressure is None else np.asarray(pressure.com, dtype=float)
    gyr = shape.gyration_sq if pressure is None else pressure.gyration_sq
    if support == "feet":
        mf = np.minimum(float(settings["foot_mass"]), mass * weights)
        chain = 2 * TINY_MASS
    else:
        mf = mass * weights * (1.0 - 1e-3)  # the object link keeps a little mass
        chain = 0.0
    m_feet = mf + chain
    m_chains = 2 * n_bodies * TINY_MASS  # every body's x and y links
    m_obj = mass - m_chains - float(m_feet.sum())
    izz = 0.0
    if m_obj > 0:
        c_obj = (mass * com - m_feet @ points) / m_obj  # the object link's centre of mass
        d = points - com
        izz = mass * gyr - float(m_feet @ (d * d).sum(1)) - m_obj * float((c_obj - com) @ (c_obj - com))
    if izz <= 0:  # also when m_obj <= 0
        if support == "feet":
            raise LayoutError(
                "foot_mass",
                f"the {n} feet carry more mass or inertia than the object; lower foot_mass "
                f"(below {mass / n:.3g} kg) or support_points",
            )
        if m_obj <= 0:
            raise LayoutError(
                "support_points",
                f"the {n} feet's {n_bodies} multibodies leave the object no mass; lower support_points",
            )
        raise LayoutError(
            "support",
            f"support = 'feet_z' puts each point's whole share of the mass in its foot, and these "
            f"{n} points carry more inertia than the object has",
        )
    return FeetLayout(points, weights, groups, mf, m_feet, m_obj, c_obj, izz)
