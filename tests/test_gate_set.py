"""The CI gate's scenario set (.ci/gate): held-out samples, and samples that break symmetries.

Oracles: the symmetry groups of a regular hexagon (rotations by an edge and reflections)
and of an ellipse (reflections in both axes) map boundary positions s0 onto one another by
closed forms, so two samples are mirror images exactly when their folded positions agree.
"""

from __future__ import annotations

import itertools
import tomllib

import numpy as np
import pytest
from conftest import ROOT

from pushpose.geometry import make_object
from pushpose.scenario import load_scenario

GATE = ROOT / ".ci" / "gate"


def _fold_regular_polygon(s: float, edge: float) -> float:
    """Distance along the boundary from s to the nearest vertex of a regular polygon."""
    x = s % edge
    return min(x, edge - x)


def _fold_ellipse(s: float, perimeter: float) -> float:
    """s folded by the ellipse's two reflections onto [0, perimeter / 4] (0: major axis)."""
    x = s % (perimeter / 2)
    return min(x, perimeter / 2 - x)


def test_the_hexagon_samples_are_not_images_of_one_another():
    sc = load_scenario(GATE / "hexagon.toml")
    v = np.asarray(sc.object.vertices)
    edges = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)
    assert np.allclose(edges, edges[0], rtol=1e-9)  # regular: the symmetry argument holds
    folded = [_fold_regular_polygon(s0, float(edges[0])) for s0 in sc.sweep.values]
    for a, b in itertools.combinations(folded, 2):
        assert abs(a - b) > 1e-3
    # none at an edge midpoint either: a push there is its own mirror image
    assert all(edges[0] / 2 - f > 1e-3 for f in folded)


def test_the_disc_ellipse_samples_are_off_both_axes_and_not_mirror_images():
    sc = load_scenario(GATE / "disc-ellipse.toml")
    perimeter = make_object(sc.object).perimeter
    folded = [_fold_ellipse(s0, perimeter) for s0 in sc.sweep.values]
    assert all(2e-3 < f < perimeter / 4 - 2e-3 for f in folded)  # not pushed along an axis
    for a, b in itertools.combinations(folded, 2):
        assert abs(a - b) > 1e-3


def test_the_held_out_set_has_at_least_20_random_samples_at_the_gate_tolerances():
    files = sorted(GATE.glob("heldout-*.toml"))
    scenarios = [load_scenario(f) for f in files]
    samples = sum(len(list(sc.samples())) for sc in scenarios)
    assert samples >= 20
    kinds = {sc.object.shape for sc in scenarios}
    assert kinds == {"polygon", "ellipse"}
    tuned = tomllib.loads((GATE / "figure5.toml").read_text())["tolerance"]
    seeds = set()
    for f, sc in zip(files, scenarios, strict=True):
        assert tomllib.loads(f.read_text())["tolerance"] == tuned, f.name
        first = f.read_text().splitlines()[0]
        seeds.add(first.split("seed ")[1].split(")")[0])
        if sc.object.shape == "polygon":  # convex: every turn the same way
            v = np.asarray(sc.object.vertices)
            d = np.roll(v, -1, axis=0) - v
            cross = d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1)
            assert (cross > 0).all() or (cross < 0).all(), f.name
    assert len(seeds) == 1
    # the held-out seed is not one that tuning, tests or Table 1 use
    seed = seeds.pop()
    for path in [*ROOT.glob("tests/*.py"), *ROOT.glob("analytic/*.py"), *ROOT.glob("studies/*.py")]:
        assert seed not in path.read_text(), path.name


@pytest.mark.parametrize("mu_c,refused", [(0.0, False), (0.2, True)])
def test_pymunk_refuses_finger_friction_on_an_ellipse(mu_c, refused):
    import dataclasses

    from pushpose.engines.pymunk import PymunkSimulator

    sc = load_scenario(GATE / "disc-ellipse.toml")
    sc = dataclasses.replace(sc, contact=dataclasses.replace(sc.contact, mu=mu_c))
    reason = PymunkSimulator().unsupported(sc)
    assert (reason is not None) == refused
    if refused:
        assert "contact.mu" in reason and "held-out" in reason


def _gate_engines() -> set[str]:
    """The engines `make gate` names (the Makefile's GATE_ENGINES)."""
    line = next(x for x in (ROOT / "Makefile").read_text().splitlines() if x.startswith("GATE_ENGINES"))
    words = line.split(":=", 1)[1].split()
    assert words[::2] == ["--backend"] * (len(words) // 2) and len(words) % 2 == 0, line
    return set(words[1::2])


def test_the_gate_runs_every_engine_pushpose_ships():
    from pushpose.registry import _BUILTIN, _OPTIONAL  # the project's own, not plugins

    engines = (set(_BUILTIN) | set(_OPTIONAL)) - {"analytic"}
    assert {"mujoco", "pymunk", "drake", "bullet"} <= engines
    assert _gate_engines() == engines


def test_every_not_gated_pair_names_a_gate_scenario_and_a_gated_engine():
    from pushpose.studies.not_gated import load_not_gated

    pairs = load_not_gated(ROOT / ".ci" / "not-gated.toml")
    names = {load_scenario(f).name for f in GATE.glob("*.toml")}
    engines = _gate_engines()
    for sc, backend in pairs:
        assert sc in names and backend in engines, (sc, backend)
