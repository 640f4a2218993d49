"""Shared fixtures: bundled scenarios and small scenario builders."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

import pushpose
from pushpose.scenario import Scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


def bundled(name: str) -> Scenario:
    """A bundled scenario by file stem, e.g. ``bundled("hexagon")``."""
    return pushpose.load_scenario(SCENARIOS / f"{name}.toml")


def with_plane_mu(sc: Scenario, mu: float) -> Scenario:
    return dataclasses.replace(sc, plane=dataclasses.replace(sc.plane, mu=mu))


@pytest.fixture
def triangle() -> Scenario:
    return bundled("figure5-triangle")
