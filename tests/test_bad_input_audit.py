"""The bad inputs the outside audit (``reports/audit/bad_input_audit.py``) found answered
other than the rule asks (a traceback, exit 1 or 0, more than one line, output left
behind), each now exit 2 with one line naming the file and key or the flag, nothing
written. One cheap test each; the audit's table is ``reports/audit/bad-input.txt``."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest

from pushpose.cli import main
from pushpose.errors import ScenarioError
from pushpose.scenario import load_scenario
from pushpose.simulator import Setting

BASE = """name = "audit"
[object]
shape = "polygon"
vertices = [[0.0, 0.0], [0.12, 0.0], [0.04, 0.09]]
[finger]
shape = "disc"
radius = 0.01
[plane]
mu = 0.3
[start]
s0 = 0.05
u0 = 90.0
[motion]
acceleration = [0.0, 0.2]
duration = 0.02
"""


def _scenario(tmp_path: Path, extra: str = "", name: str = "s.toml", text: str = BASE) -> Path:
    p = tmp_path / name
    p.write_text(text + extra, encoding="utf-8")
    return p


def _run(args, capsys) -> tuple[int, str]:
    code = main([str(a) for a in args])
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    return code, lines[0]


def test_scenario_not_utf8(tmp_path, capsys):
    p = tmp_path / "s.toml"
    p.write_bytes(b'name = "\xff\xfe"\n')
    code, line = _run(["simulate", p, "--out", tmp_path / "o.csv"], capsys)
    assert code == 2 and "s.toml" in line and "UTF-8" in line
    assert not (tmp_path / "o.csv").exists()


def test_pressure_unknown_key_named_before_missing_kind(tmp_path):
    p = _scenario(tmp_path, "\n[plane.pressure]\ncolour = 1\n")
    with pytest.raises(ScenarioError, match=r"s\.toml: plane\.pressure\.colour: unknown key"):
        load_scenario(p)


def test_setting_maximum_inclusive():
    s = Setting("n", 1, "", "doc", minimum=1, maximum=10)
    assert s.coerce(10, where="backends.x.n", file="f.toml") == 10
    with pytest.raises(ScenarioError, match=r"^f\.toml: backends\.x\.n: must be <= 10, got 11$"):
        s.coerce(11, where="backends.x.n", file="f.toml")


def _setting(settings, name: str) -> Setting:
    return next(s for s in settings if s.name == name)


def test_every_engine_bounds_support_points_and_iterations():
    """Before: 1e12 support points allocated 2.43 TiB (pymunk, MuJoCo: MemoryError traceback)
    or ran past 120 s (Drake, Bullet); 1e15 pymunk iterations overflowed a C int (exit 1)."""
    from pushpose.engines.bullet.settings import MAX_SUPPORT_POINTS as BULLET_MAX
    from pushpose.engines.bullet.settings import SETTINGS as BULLET
    from pushpose.engines.common import MAX_ITERATIONS, MAX_SUPPORT_POINTS
    from pushpose.engines.drake.settings import SETTINGS as DRAKE
    from pushpose.engines.mujoco.settings import SETTINGS as MUJOCO
    from pushpose.engines.pymunk.backend import PymunkSimulator

    for settings, cap in (
        (PymunkSimulator.settings, MAX_SUPPORT_POINTS),
        (MUJOCO, MAX_SUPPORT_POINTS),
        (DRAKE, MAX_SUPPORT_POINTS),
        (BULLET, BULLET_MAX),
    ):
        s = _setting(settings, "support_points")
        assert s.default <= cap
        assert s.coerce(cap, where="k", file=None) == cap
        with pytest.raises(ScenarioError, match="must be <="):
            s.coerce(10**12, where="k", file=None)
    for settings in (PymunkSimulator.settings, MUJOCO, BULLET):
        with pytest.raises(ScenarioError, match="must be <="):
            _setting(settings, "iterations").coerce(MAX_ITERATIONS + 1, where="k", file=None)


@pytest.mark.parametrize(
    "setting",
    ["support_points = 1000000000000", "iterations = 1000000000000000"],
    ids=["points", "iterations"],
)
def test_simulate_refuses_huge_pymunk_setting(tmp_path, capsys, setting):
    p = _scenario(tmp_path, f"\n[backends.pymunk]\n{setting}\n")
    code, line = _run(["simulate", p, "--backend", "pymunk", "--out", tmp_path / "o.csv"], capsys)
    key = setting.split(" =")[0]
    assert code == 2 and f"s.toml: backends.pymunk.{key}: must be <=" in line
    assert not (tmp_path / "o.csv").exists()


def test_run_refuses_before_creating_the_folder(tmp_path, capsys):
    a = _scenario(tmp_path, name="a.toml")
    b = _scenario(tmp_path, name="b.toml", text=BASE.replace("s0 = 0.05", "s0 = 0.06"))
    out = tmp_path / "r"
    code, line = _run(["run", a, b, "--backend", "pymunk", "--out", out, "--quiet"], capsys)
    assert code == 2 and "b.toml: name: two scenarios are named 'audit'" in line
    code, line = _run(["run", a, "--backend", "havok", "--out", out, "--quiet"], capsys)
    assert code == 2 and "--backend: unknown backend 'havok'" in line
    assert not out.exists()


@pytest.mark.parametrize(
    ("baseline", "key"),
    [
        (None, "no such baseline"),
        ('{"metrics": []}', "metrics: must be a table"),
        ('{"metrics": {"audit/0/pymunk": 3}}', "metrics.audit/0/pymunk: must be a table"),
        ('{"metrics": {"audit/0/pymunk": {"u_max_deg": "big"}}}', "metrics.audit/0/pymunk.u_max_deg"),
        ("{not json", "unreadable baseline"),
    ],
    ids=["missing", "list", "entry", "value", "garbage"],
)
def test_regress_refuses_a_bad_baseline_before_any_push(tmp_path, capsys, baseline, key):
    """Before: the samples ran first (progress lines), then a list or a string crashed
    (AttributeError, ValueError tracebacks)."""
    b = tmp_path / "b.json"
    if baseline is not None:
        b.write_text(baseline, encoding="utf-8")
    out = tmp_path / "r"
    args = ["regress", _scenario(tmp_path), "--backend", "pymunk", "--baseline", b, "--out", out]
    code, line = _run(args, capsys)
    assert code == 2 and "b.json" in line and key in line
    assert not out.exists()


def test_regress_not_gated_unknown_backend(tmp_path, capsys):
    ng = tmp_path / "ng.toml"
    ng.write_text('[[not_gated]]\nscenario = "a"\nbackend = "havok"\nreason = "r"\n', encoding="utf-8")
    out = tmp_path / "r"
    code, line = _run(["regress", _scenario(tmp_path), "--not-gated", ng, "--out", out], capsys)
    assert code == 2 and "ng.toml: not_gated[0].backend: unknown backend 'havok'" in line
    assert not out.exists()


@pytest.mark.parametrize(
    ("flags", "key"),
    [
        (["--contact", "0.01:90", "--sigma", "1"], "--sigma"),
        (["--contact", "0.01:90", "--estimate", "mu"], "--estimate"),
        (["--trace", "TRACE", "--tolerance", "0.1"], "--tolerance"),
    ],
    ids=["sigma", "estimate", "tolerance"],
)
def test_sense_refuses_a_flag_it_would_ignore(tmp_path, capsys, flags, key):
    """Before: --sigma and --estimate with --contact (and --tolerance with --trace) were
    silently ignored, exit 0."""
    trace = tmp_path / "t.csv"
    trace.write_text("t,u\n0.01,90.0\n0.02,90.1\n", encoding="utf-8")
    args = ["sense", _scenario(tmp_path), *[str(trace) if f == "TRACE" else f for f in flags], "--json"]
    code, line = _run(args, capsys)
    assert code == 2 and line.startswith(f"pushpose: error: {key}: works with")


def test_table1_out_is_a_file(tmp_path, capsys):
    out = tmp_path / "t"
    out.write_text("x", encoding="utf-8")
    code, line = _run(["table1", "--out", out, "--tests", "ellipse-ellipse=1"], capsys)
    assert code == 2 and f"{out}: --out: is a file" in line
    assert out.read_text(encoding="utf-8") == "x"


def test_huge_acceleration_presses_without_overflow(tmp_path):
    """|a| = 1e300 overflowed np.linalg.norm (a RuntimeWarning on stderr) and the load then
    refused the push as not pressing, though its normal component is +1e300 m/s^2."""
    p = _scenario(tmp_path, text=BASE.replace("[0.0, 0.2]", "[0.0, 1e300]"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sc = load_scenario(p)
    assert sc.motion[0].acceleration == (0.0, 1e300)


def test_baseline_reader_keeps_a_recorded_baseline(tmp_path):
    """A baseline as --update-baseline writes it (NaN for a metric a push lacks) reads back."""
    from pushpose.studies.regress import read_baseline

    b = tmp_path / "b.json"
    b.write_text(json.dumps({"format": 2, "metrics": {"a/0/pymunk": {"u_max_deg": float("nan"), "x": 1}}}))
    entries = read_baseline(b)
    assert list(entries) == ["a/0/pymunk"] and entries["a/0/pymunk"]["x"] == 1
