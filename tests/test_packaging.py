"""The distribution: a wheel built from the repo carries every module and the bundled scenarios."""

from __future__ import annotations

import subprocess
import sys
import zipfile

from conftest import ROOT, SCENARIOS


def test_the_wheel_ships_the_packages_and_the_bundled_scenarios(tmp_path):
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "-w",
            str(tmp_path),
            str(ROOT),
        ],
        check=True,
        capture_output=True,
        timeout=300,
    )
    (wheel,) = tmp_path.glob("pushpose-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for toml in SCENARIOS.glob("*.toml"):
        assert f"pushpose/scenarios/{toml.name}" in names
    templates = sorted((ROOT / "reports" / "templates").iterdir())
    assert templates and all(f"pushpose/reports/templates/{t.name}" in names for t in templates)
    for module in (
        "pushpose/cli.py",
        "pushpose/analytic/kernels.py",
        "pushpose/engines/mujoco/backend.py",
        "pushpose/engines/pymunk/friction.py",
        "pushpose/engines/bullet/model.py",
        "pushpose/reports/__init__.py",
        "pushpose/studies/runner.py",
        "pushpose/engines/drake/backend.py",
        "pushpose/example_scenario.toml",
    ):
        assert module in names
    assert not any(n.startswith(("tests/", "analytic/", "engines/")) for n in names)
    entry = next(n for n in names if n.endswith("entry_points.txt"))
    assert "pushpose = pushpose.cli:main" in zipfile.ZipFile(wheel).read(entry).decode()
