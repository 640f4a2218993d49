"""The command line: the simulate contract, bad input (exit 2, one line naming file and key,
no output written) and backend failures (exit 1)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import BASE_TOML as BASE
from conftest import SCENARIOS

from pushpose.cli import main
from pushpose.trajectory import CSV_COLUMNS


def _write(tmp_path: Path, text: str, name: str = "case.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _run(args, capsys):
    code = main([str(a) for a in args])
    err = capsys.readouterr().err
    return code, err


def test_simulate_writes_the_contract_csv(tmp_path, capsys):
    out = tmp_path / "out.csv"
    code, _ = _run(["simulate", SCENARIOS / "hexagon.toml", "--backend", "analytic", "--out", out], capsys)
    assert code == 0
    df = pd.read_csv(out)
    assert list(df.columns[: len(CSV_COLUMNS)]) == list(CSV_COLUMNS)
    assert df["t"].iloc[0] == 0.0 and df["t"].iloc[-1] == pytest.approx(1.0)
    np.testing.assert_allclose(np.diff(df["t"]), 0.01, atol=1e-12)
    assert df["u"].iloc[0] == pytest.approx(90.0)
    assert set(df["contact"]) <= {"edge", "vertex", "smooth", "none"}
    assert (df["s"] >= 0).all() and (df["s"] < 0.3).all()
    assert (df["normal_force"] > 0).all()


def test_theta_and_u_are_continuous_not_wrapped(tmp_path, capsys):
    sc = BASE.replace("duration = 0.5", "duration = 3.0").replace(
        "acceleration = [0.0, 0.1]", "acceleration = [0.0, 0.3]"
    )
    sc = sc.replace("s0 = 0.05", "s0 = 0.02")
    out = tmp_path / "o.csv"
    assert _run(["simulate", _write(tmp_path, sc), "--out", out], capsys)[0] == 0
    df = pd.read_csv(out)
    assert np.abs(np.diff(df["theta"])).max() < 10
    u = df["u"].dropna()
    assert np.abs(np.diff(u)).max() < 10


BAD_CASES = [
    # (description, replace-from, replace-to, expected key)
    (
        "not convex",
        "vertices = [[0.0, 0.0], [0.10, 0.0], [0.03, 0.08]]",
        "vertices = [[0.0, 0.0], [0.10, 0.0], [0.03, 0.02], [0.0, 0.08]]",
        "object.vertices",
    ),
    (
        "self-intersecting",
        "vertices = [[0.0, 0.0], [0.10, 0.0], [0.03, 0.08]]",
        "vertices = [[0.0, 0.0], [0.10, 0.0], [0.0, 0.08], [0.1, 0.08]]",
        "object.vertices",
    ),
    (
        "pentagram",
        "vertices = [[0.0, 0.0], [0.10, 0.0], [0.03, 0.08]]",
        "vertices = "
        + str(
            [
                [round(math.cos(4 * math.pi * k / 5), 6), round(math.sin(4 * math.pi * k / 5), 6)]
                for k in range(5)
            ]
        ),
        "object.vertices",
    ),
    (
        "two vertices",
        "vertices = [[0.0, 0.0], [0.10, 0.0], [0.03, 0.08]]",
        "vertices = [[0.0, 0.0], [0.10, 0.0]]",
        "object.vertices",
    ),
    (
        "zero area",
        "vertices = [[0.0, 0.0], [0.10, 0.0], [0.03, 0.08]]",
        "vertices = [[0.0, 0.0], [0.10, 0.0], [0.05, 0.0]]",
        "object.vertices",
    ),
    ("zero radius", "radius = 0.01", "radius = 0.0", "finger.radius"),
    ("negative radius", "radius = 0.01", "radius = -0.01", "finger.radius"),
    ("zero mass", "mass = 0.1", "mass = 0", "object.mass"),
    ("negative mu", "mu = 0.3", "mu = -0.1", "plane.mu"),
    ("nan", "mu = 0.3", "mu = nan", "plane.mu"),
    ("inf", "u0 = 90.0", "u0 = inf", "start.u0"),
    ("non-finite vertex", "[0.10, 0.0]", "[inf, 0.0]", "object.vertices[1][0]"),
    ("unknown key", "mass = 0.1", "mass = 0.1\ncolour = 'red'", "object.colour"),
    ("unknown table", "[plane]", "[planet]\nx = 1\n[plane]", "planet"),
    ("wrong type", "radius = 0.01", "radius = 'big'", "finger.radius"),
    ("s0 on a vertex", "s0 = 0.05", "s0 = 0.1", "start.s0"),
    ("s0 on vertex 0", "s0 = 0.05", "s0 = 0.0", "start.s0"),
    ("s0 outside", "s0 = 0.05", "s0 = 5.0", "start.s0"),
    ("line vs polygon", 'shape = "disc"\nradius = 0.01', 'shape = "line"\nlength = 0.1', "finger.shape"),
    ("cannot touch", "acceleration = [0.0, 0.1]", "acceleration = [0.0, -0.1]", "motion.acceleration"),
    ("slides along only", "acceleration = [0.0, 0.1]", "acceleration = [0.1, 0.0]", "motion.acceleration"),
    ("bad name", 'name = "case"', 'name = "a case!"', "name"),
    ("zero duration", "duration = 0.5", "duration = 0.0", "motion.duration"),
    ("missing table", "[start]\ns0 = 0.05\nu0 = 90.0\n", "", "start"),
]


@pytest.mark.parametrize("desc,old,new,key", BAD_CASES, ids=[c[0] for c in BAD_CASES])
def test_bad_scenarios_exit_2_with_one_line_naming_file_and_key(tmp_path, capsys, desc, old, new, key):
    assert old in BASE
    path = _write(tmp_path, BASE.replace(old, new))
    out = tmp_path / "out.csv"
    code, err = _run(["simulate", path, "--out", out], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert str(path) in lines[0] and f": {key}:" in lines[0], lines[0]
    assert not out.exists()
    assert list(tmp_path.iterdir()) == [path]  # nothing half-written beside it


def test_malformed_toml(tmp_path, capsys):
    path = _write(tmp_path, BASE + "\n[object\n")
    code, err = _run(["simulate", path, "--out", tmp_path / "o.csv"], capsys)
    assert code == 2 and "malformed TOML" in err and len(err.strip().splitlines()) == 1


def test_unknown_backend_and_bad_command_line(tmp_path, capsys):
    path = _write(tmp_path, BASE)
    code, err = _run(["simulate", path, "--backend", "nope", "--out", tmp_path / "o.csv"], capsys)
    assert code == 2 and "unknown backend 'nope'" in err
    code, err = _run(["simulate", path], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    code, err = _run(["simulate", path, "--out", tmp_path / "missing" / "o.csv"], capsys)
    assert code == 2 and "does not exist" in err


def test_backend_failure_is_exit_1_without_traceback(tmp_path, capsys):
    path = _write(tmp_path, BASE + "\n[backends.analytic]\nmax_steps = 3\n")
    out = tmp_path / "o.csv"
    code, err = _run(["simulate", path, "--out", out], capsys)
    assert code == 1 and "step limit" in err and "Traceback" not in err
    assert not out.exists()


def test_bad_backend_setting_is_exit_2(tmp_path, capsys):
    path = _write(tmp_path, BASE + "\n[backends.analytic]\nrtoll = 1e-9\n")
    code, err = _run(["simulate", path, "--out", tmp_path / "o.csv"], capsys)
    assert code == 2 and "backends.analytic.rtoll" in err


def test_console_script_runs_in_a_fresh_process(tmp_path):
    out = tmp_path / "o.csv"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pushpose.cli",
            "simulate",
            str(SCENARIOS / "disc-ellipse.toml"),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert pd.read_csv(out)["contact"].eq("smooth").all()


@pytest.mark.parametrize(
    "sweep,key",
    [
        ('parameter = "start.nope"\nvalues = [1.0]', "sweep.parameter"),
        ('parameter = "name"\nvalues = [1.0]', "sweep.parameter"),
        ('parameter = "start.s0"\nvalues = [0.05, 0.1]', "sweep.values[1]"),  # 0.1 is a vertex
        ('parameter = "start.s0"\nstart = 0.01\nstop = 0.02\nnum = 0', "sweep.num"),
    ],
)
def test_bad_sweeps_name_their_key(tmp_path, capsys, sweep, key):
    path = _write(tmp_path, BASE + "\n[sweep]\n" + sweep + "\n")
    code, err = _run(["simulate", path, "--out", tmp_path / "o.csv"], capsys)
    assert code == 2 and f": {key}:" in err and len(err.strip().splitlines()) == 1
