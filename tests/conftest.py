"""Shared fixtures: bundled scenarios and small scenario builders."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

import pushpose
from pushpose.scenario import Scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"

# a small valid scenario file (a triangle pushed for 0.5 s) for tests that edit its text
BASE_TOML = """
name = "case"
[object]
shape = "polygon"
vertices = [[0.0, 0.0], [0.10, 0.0], [0.03, 0.08]]
mass = 0.1
[finger]
shape = "disc"
radius = 0.01
[plane]
mu = 0.3
[start]
s0 = 0.05
u0 = 90.0
[motion]
acceleration = [0.0, 0.1]
duration = 0.5
"""


def bundled(name: str) -> Scenario:
    """A bundled scenario by file stem, e.g. ``bundled("hexagon")``."""
    return pushpose.load_scenario(SCENARIOS / f"{name}.toml")


def with_plane_mu(sc: Scenario, mu: float) -> Scenario:
    return dataclasses.replace(sc, plane=dataclasses.replace(sc.plane, mu=mu))


def on_support_points(sc: Scenario, points, weights) -> Scenario:
    """``sc`` with its support pressure the given points ((N, 2) m, body frame) and weights
    ((N,), summing to 1): the analytic model then runs on an engine's very support points."""
    from pushpose.scenario import PressureSpec

    spec = PressureSpec(kind="points", points=tuple(map(tuple, points)), weights=tuple(weights))
    return dataclasses.replace(sc, plane=dataclasses.replace(sc.plane, pressure=spec))


@pytest.fixture(scope="session")
def shared_tables(tmp_path_factory) -> Path:
    """A ``PUSHPOSE_CACHE`` folder shared by the tests that only use sensing tables (not
    the ones that check the cache itself, which keep a private one): a table the suite
    needs in several modules (the Figure 5 triangle's, the hexagon's) is built once. Tables
    are keyed by everything that can change them (tests/test_sensing.py), so sharing them
    cannot change a result; the folder is private to the test session."""
    return tmp_path_factory.mktemp("shared-tables")


@pytest.fixture
def triangle() -> Scenario:
    return bundled("figure5-triangle")
