"""The PyBullet backend (``pip install pushpose[bullet]``): :class:`BulletSimulator`.

The package is split by concern: :mod:`.settings`, :mod:`.support` (the feet's quadrature
points), :mod:`.model` (building the world in a fresh ``p.DIRECT`` client per push),
:mod:`.stepping` (settling, the driven finger, the step loop), :mod:`.readout` (poses,
contact and forces) and :mod:`.checks` (failure detection).

Recipes (``support``):

* ``"feet"`` (default): the support points each a small sphere on its own chain of a local
  x slide, a local y slide and a z slide under the object's planar joints (x, y slides and
  a z hinge of a fixed-base multibody). The x and y slides are held at 0 by stiff position
  motors; the z slide lets each foot carry its own share ``m w_i g`` of the weight (a foot
  mass ``foot_mass`` plus the rest as a constant force down its slide), as MuJoCo's feet
  do. Cone friction (``enableConeFriction``) on. The local x and y slides are what makes
  the friction direction right: Bullet's multibody solver uses two friction rows per
  contact, each clipped with its own effective mass, so a foot rigid in the plane (the
  MuJoCo construction) gets friction off the slip direction.
* ``"feet_z"``: that MuJoCo construction, each sphere of mass ``m w_i`` on a z slide only,
  kept to show the bias.
* ``"box"``: the naive recipe, one prism standing on the ground with Bullet's default
  pyramid friction: Bullet puts the contact at the hull's corners, not a distributed load.

Finger friction (``contact.mu``) is Bullet's own contact friction (the product of the
finger's ``contact.mu`` and the walls' 1). A non-uniform support pressure changes the feet's
points and loads (explicit points: theirs; a linear density: the rule's points reweighted).
A multibody holds at most 41 ``"feet"`` (125 ``"feet_z"``): ``createMultiBody`` builds at
most :data:`~.settings.MAX_LINKS` links and pybullet's joint-state calls fail above 128
degrees of freedom even on a multibody loaded from a URDF. More feet go on further
multibodies of the same planar joints, each carrying its share of the object's mass and
inertia, whose joints follow the object's by gear constraints. What the recipes give is
measured by ``pushpose run`` on the bundled sweeps and by ``pushpose converge``;
``docs/backends.md`` has the figures with their commands.

Importing this package imports pybullet; ``import pushpose`` never does.
"""

from __future__ import annotations

from .backend import BulletSimulator
from .model import BulletModel, build_world
from .settings import SETTINGS
from .support import bullet_support, gauss_support

__all__ = ["SETTINGS", "BulletModel", "BulletSimulator", "build_world", "bullet_support", "gauss_support"]
