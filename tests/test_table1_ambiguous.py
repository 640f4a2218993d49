"""A constructed ambiguous case: two different starts that give identical contact data.

An ellipse pushed straight along one of its axes, at the axis's end, by a disc finger
touching it with the finger's front point (u0 = 90 deg, normal +y = the push direction), on
a frictionless plane: the contact normal passes through the centroid, so by the mirror
symmetry of object and finger about the push line the object never turns and the contact
stays at u0 at every time. The start at the end of the major axis (s0 = 0) and the one at
the end of the minor axis (s0 = perimeter / 4) therefore feel the same u(t) = u0, while the
centroid sits a (6 cm) or b (3.5 cm) ahead of the finger: two different poses. Sensing must
say ``ambiguous`` with both among its candidates, never a unique pose.
"""

from __future__ import annotations

import math

import numpy as np

from pushpose.analytic.model import build_model
from pushpose.analytic.sensing import Candidate, same_pose, sense
from pushpose.analytic.solve import solve_push
from pushpose.scenario import (
    ContactSpec,
    FingerSpec,
    MotionSegment,
    ObjectSpec,
    PlaneSpec,
    Scenario,
    StartSpec,
)
from pushpose.studies.table1 import classify

A, B = 0.06, 0.035


def _scenario(s0: float) -> Scenario:
    return Scenario(
        name="axis-push",
        object=ObjectSpec(shape="ellipse", semi_axes=(A, B), mass=0.1),
        finger=FingerSpec(shape="disc", radius=0.01),
        plane=PlaneSpec(mu=0.0),
        contact=ContactSpec(mu=0.0),
        start=StartSpec(s0=s0, u0=90.0),
        motion=(MotionSegment(duration=1.0, acceleration=(0.0, 0.2)),),
    )


def _truth(sc: Scenario) -> Candidate:
    x, y, th = build_model(sc).pose0
    return Candidate(sc.start.s0, float(x), float(y), math.degrees(th), (0.0,))


def test_two_starts_with_identical_data_are_ambiguous():
    quarter = build_model(_scenario(0.0)).shape.perimeter / 4
    major, minor = _scenario(0.0), _scenario(quarter)
    times = np.array([0.0, 0.5, 1.0])
    u_major = solve_push(build_model(major), t_grid=times).Y[:, 6]
    u_minor = solve_push(build_model(minor), t_grid=times).Y[:, 6]
    # the premise: both pushes keep u at u0 (to rounding), so their data are the same
    assert np.max(np.abs(np.degrees(u_major) - 90.0)) < 1e-6
    assert np.max(np.abs(np.degrees(u_minor) - 90.0)) < 1e-6
    model = build_model(minor)
    assert not same_pose(_truth(major), _truth(minor), model)  # two different poses

    contacts = [(0.5, float(np.degrees(u_minor[1]))), (1.0, float(np.degrees(u_minor[2])))]
    res = sense(minor, contacts)
    assert res.status == "ambiguous", res
    assert any(same_pose(c, _truth(minor), model) for c in res.candidates)
    assert any(same_pose(c, _truth(major), model) for c in res.candidates)
    assert classify(res, model) == "ambiguous"  # Table 1's classification agrees
