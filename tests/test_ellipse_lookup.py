"""The read-outs' Python-float ellipse arithmetic against the numpy it stands for.

Oracle: the code it replaces, on the same inputs. :class:`EllipseLookup` and the Drake
tangent frame's scalar support function claim the same operations in the same order as the
shape's / the module's numpy versions, so the same numbers: these tests hold them to exact
equality (on a platform whose numpy trigonometry differs from its libm they fail, and the
claim does not hold there).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pushpose.engines.contact_rows import ContactRows, EllipseLookup
from pushpose.geometry import EllipseShape


@pytest.mark.parametrize("axes", [(0.05, 0.03), (0.03, 0.05), (0.04, 0.04)])
def test_the_float_ellipse_lookup_is_the_shape_s_of_point(axes):
    shape = EllipseShape(*axes)
    look = EllipseLookup(shape)
    rng = np.random.default_rng(0)
    pts = rng.normal(scale=0.05, size=(2000, 2))
    t = rng.uniform(0, 2 * math.pi, 200)  # on the boundary, and just off it
    pts[:200] = np.column_stack([shape.a * np.cos(t), shape.b * np.sin(t)]) * (
        1 + 1e-6 * rng.normal(size=(200, 1))
    )
    for p in pts:
        assert look.s_of_point(float(p[0]), float(p[1])) == float(shape.s_of_point(p))


def test_contact_rows_use_the_ellipse_lookup():
    class Host(ContactRows):
        obj = EllipseShape(0.05, 0.03)

    look = Host()._lookup()
    assert isinstance(look, EllipseLookup) and look.shape is Host.obj


def test_the_scalar_support_function_is_the_numpy_one():
    from pushpose.engines.drake.tangent import _support_h, _support_scalar, ellipse_support

    phi = np.random.default_rng(1).uniform(-10, 10, 5000)
    for a, b in ((0.05, 0.03), (0.01, 0.006)):
        h, h1, h2 = ellipse_support(a, b, phi)
        assert np.array_equal(_support_h(a, b, phi), h)
        for k in range(0, len(phi), 7):
            assert _support_scalar(a, b, float(phi[k])) == (h[k], h1[k], h2[k])
