"""Backends as plugins: the conformance checker on every backend, and an example plugin
package installed, discovered, checked and run; a broken plugin never breaks pushpose."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT, SCENARIOS

from pushpose.conformance import ConformanceError, check_backend
from pushpose.simulator import PushSimulator
from pushpose.trajectory import Trajectory

PLUGIN = Path(__file__).parent / "plugin_example"


@pytest.mark.parametrize("name", ["analytic", "pymunk", "mujoco"])
def test_every_builtin_backend_conforms(name):
    report = check_backend(name)
    assert "agrees loosely with the analytic model" in report.passed


def test_the_checker_catches_a_broken_backend():
    class Wrong(PushSimulator):
        name = "wrong"

        def _simulate(self, scenario, settings):
            from pushpose.analytic.backend import AnalyticSimulator

            good = AnalyticSimulator().run(scenario)
            # rows off the output grid and u not starting at u0
            return Trajectory(
                t=good.t * 1.01,
                finger=good.finger,
                pose=good.pose,
                u=good.u + 3.0,
                s=good.s,
                contact=good.contact,
                normal_force=good.normal_force,
                backend="wrong",
                scenario=good.scenario,
            )

    with pytest.raises(ConformanceError) as err:
        check_backend(Wrong)
    text = str(err.value)
    assert "output grid" in text and "u0" in text


@pytest.fixture(scope="module")
def plugin_path(tmp_path_factory):
    target = tmp_path_factory.mktemp("plugin")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(target),
            str(PLUGIN),
        ],
        check=True,
        capture_output=True,
        timeout=300,
    )
    return target


def _py(code: str, plugin_path: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(plugin_path))
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300, cwd=ROOT
    )


def test_plugin_is_discovered_and_a_broken_one_is_reported(plugin_path):
    proc = _py(
        "import json, sys, pushpose\n"
        "assert 'mujoco' not in sys.modules and 'pymunk' not in sys.modules\n"
        "from pushpose.registry import list_backends\n"
        "print(json.dumps({b.name: [b.available, b.error, b.origin] for b in list_backends()}))\n",
        plugin_path,
    )
    assert proc.returncode == 0, proc.stderr
    infos = json.loads(proc.stdout)
    assert infos["example"][:1] == [True] and infos["example"][2] == "plugin"
    assert infos["broken-example"][0] is False
    assert "pushpose_dependency_that_is_not_installed" in infos["broken-example"][1]
    assert "pip install pushpose-example-backend" in infos["broken-example"][1]


def test_plugin_passes_the_checker_and_runs_from_the_cli(plugin_path, tmp_path):
    proc = _py(
        "from pushpose.conformance import check_backend; print(check_backend('example').passed)", plugin_path
    )
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "o.csv"
    env = dict(os.environ, PYTHONPATH=str(plugin_path))
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "pushpose.cli",
            "simulate",
            str(SCENARIOS / "hexagon.toml"),
            "--backend",
            "example",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    assert out.read_text().startswith("t,finger_x")
    listed = subprocess.run(
        [sys.executable, "-m", "pushpose.cli", "backends"],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert listed.returncode == 0
    assert "broken-example UNAVAILABLE" in listed.stdout.replace("  ", " ")
