"""``pushpose run`` and ``pushpose regress``: outputs, the gate's exit codes, resuming a
killed run."""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest
from conftest import ROOT, SCENARIOS

from pushpose.cli import main

GATE = ROOT / ".ci" / "gate"


#: the gate's Figure 5 sweep (linspace(0.002, 0.337, 10)) cut to its samples 0, 3, 6, 9: the
#: same pushes as in `make gate`, which runs all ten, at 4/10 of the cost of this fixture
GATE_SUBSET = ("num = 10", "num = 4")


@pytest.fixture(scope="module")
def gate_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("gate")
    text = (GATE / "figure5.toml").read_text()
    assert GATE_SUBSET[0] in text
    scenario = tmp_path_factory.mktemp("scenario") / "figure5.toml"
    scenario.write_text(text.replace(*GATE_SUBSET))
    code = main(["run", str(scenario), "--out", str(out), "--quiet"])
    assert code == 0
    return out


def test_run_writes_the_contract_outputs(gate_run):
    for name in ("index.html", "summary.md", "metrics.csv", "samples.csv", "data/trajectories.parquet"):
        assert (gate_run / name).stat().st_size > 0, name
    m = pd.read_csv(gate_run / "metrics.csv")
    assert list(m.columns[:8]) == [
        "scenario",
        "sample",
        "backend",
        "u_max_deg",
        "theta_end_deg",
        "position_end_m",
        "sensitive",
        "within_tolerance",
    ]
    assert set(m["backend"]) == {"pymunk", "mujoco"} and len(m) == 8
    recipes = dict(zip(m["backend"], m["recipe"], strict=True))
    assert recipes["mujoco"].startswith("MuJoCo feet (") and ", elliptic cone, N = " in recipes["mujoco"]
    assert recipes["pymunk"].startswith("pymunk contacts + implicit support friction solved by this project")
    assert (m["tolerance_contact_mismatch"] == 0.02).all() and (m["contact_mismatch_fraction"] >= 0).all()
    tidy = pd.read_parquet(gate_run / "data" / "trajectories.parquet")
    assert list(tidy.columns[:3]) == ["scenario", "sample", "backend"]
    assert set(tidy["backend"]) == {"analytic", "pymunk", "mujoco"}
    html = (gate_run / "index.html").read_text()
    assert "data:image/png;base64" in html and "data:image/gif;base64" in html
    assert f"mujoco ({recipes['mujoco']})" in html


def test_regress_passes_on_a_finished_run(gate_run, capsys, tmp_path):
    junit = tmp_path / "j.xml"
    assert main(["regress", str(gate_run), "--junit", str(junit)]) == 0
    out = capsys.readouterr().out
    assert "gate:" in out and " 0 failed" in out
    assert "<testsuite" in junit.read_text()


def test_regress_fails_on_an_impossible_tolerance(tmp_path, capsys):
    text = (GATE / "figure5.toml").read_text()
    text = text.replace("start = 0.002\nstop = 0.337\nnum = 10", "values = [0.08, 0.2]")  # not sensitive
    assert "values = [0.08, 0.2]" in text
    text = text.replace("[tolerance]\nu_max_deg = 0.5", "[tolerance]\nu_max_deg = 1e-9")
    path = tmp_path / "tight.toml"
    path.write_text(text)
    code = main(["regress", str(path), "--backend", "pymunk", "--quiet"])
    out = capsys.readouterr().out
    assert code == 1
    fails = [line for line in out.splitlines() if line.startswith("FAIL")]
    assert fails and all("u_max_deg" in line and "bound 1e-09" in line for line in fails)
    assert "gate-figure5[" in fails[0] and "pymunk" in fails[0]


def test_regress_baseline_drift_fails(gate_run, tmp_path, capsys):
    base = tmp_path / "base.json"
    assert main(["regress", str(gate_run), "--baseline", str(base), "--update-baseline"]) == 0
    text = base.read_text()
    # a baseline whose errors were 100x smaller makes today's metrics a regression
    import json

    data = json.loads(text)
    for entry in data["metrics"].values():
        for k in entry:
            entry[k] /= 100.0
    base.write_text(json.dumps(data))
    capsys.readouterr()
    code = main(["regress", str(gate_run), "--baseline", str(base)])
    out = capsys.readouterr().out
    # MuJoCo's u errors (~0.1 deg) exceed 1.5 x (1/100 of themselves) + the 0.02 deg floor
    drift = [line for line in out.splitlines() if line.startswith("FAIL") and "u_max_deg drift" in line]
    assert code == 1 and any("mujoco" in line for line in drift)
    # the unchanged baseline passes
    assert main(["regress", str(gate_run), "--baseline", str(base), "--update-baseline"]) == 0
    assert main(["regress", str(gate_run), "--baseline", str(base)]) == 0


@pytest.mark.parametrize(
    "args,needle",
    [
        (["regress", "MALFORMED"], "malformed TOML"),
        (["regress", "/nonexistent/folder/metrics.csv"], "no metrics.csv"),
        (["run", str(SCENARIOS / "hexagon.toml"), "--backend", "nope", "--out", "OUT"], "unknown backend"),
    ],
)
def test_bad_input_is_exit_2(tmp_path, capsys, args, needle):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[object\n")
    args = [str(bad) if a == "MALFORMED" else str(tmp_path / "o") if a == "OUT" else a for a in args]
    assert main(args) == 2
    assert needle in capsys.readouterr().err


def test_unwritable_output_folder_is_exit_2(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        if os.access(ro, os.W_OK):  # root ignores permissions: use a file in the way instead
            target = tmp_path / "file"
            target.write_text("x")
            out = target / "sub"
        else:
            out = ro / "sub"
        code = main(
            ["run", str(SCENARIOS / "hexagon.toml"), "--backend", "analytic", "--out", str(out), "--quiet"]
        )
        assert code == 2 and "--out" in capsys.readouterr().err
    finally:
        ro.chmod(0o700)


@pytest.mark.slow  # 30 s in the measured suite (--durations at load ~22)
def test_a_killed_run_resumes_without_recomputing(tmp_path):
    scenario = tmp_path / "sweep.toml"
    scenario.write_text((GATE / "figure5.toml").read_text().replace("num = 10", "num = 12"))
    out = tmp_path / "out"
    cmd = [
        sys.executable,
        "-m",
        "pushpose.cli",
        "run",
        str(scenario),
        "--backend",
        "pymunk",
        "--out",
        str(out),
        "--workers",
        "1",
        "--quiet",
        "--no-report",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    cache = out / "data" / "cache" / "gate-figure5" / "pymunk"
    deadline = time.time() + 240
    while time.time() < deadline and len(list(cache.glob("*.parquet"))) < 3:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = sorted(cache.glob("*.parquet"))
    assert 3 <= len(finished) < 12, "the kill came too late to test resuming"
    stamps = {p.name: p.stat().st_mtime_ns for p in finished}
    rerun = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stderr
    computed, reused = (
        int(v) for v in re.search(r"(\d+) pushes computed, (\d+) reused", rerun.stderr).groups()
    )
    assert computed + reused == 24  # 12 samples on pymunk and on the analytic reference
    assert reused >= len(finished)  # at least every pymunk push that had finished
    for p in finished:
        assert p.stat().st_mtime_ns == stamps[p.name], f"{p.name} was recomputed"
    assert len(list(cache.glob("*.parquet"))) == 12
    m = pd.read_csv(out / "metrics.csv")
    assert len(m) == 12 and m["status"].eq("ok").all()
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert "0 pushes computed" in again.stderr
    shutil.rmtree(out)


def test_a_sample_that_fails_on_one_backend_is_recorded_and_the_others_go_on(tmp_path, capsys):
    text = (GATE / "figure5.toml").read_text()
    text = text.replace("start = 0.002\nstop = 0.337\nnum = 10", "values = [0.08, 0.2]")
    text += "\n[backends.mujoco]\nmax_penetration = 1e-9\n"  # MuJoCo's soft contact always exceeds it
    path = tmp_path / "failing.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    m = pd.read_csv(out / "metrics.csv")
    mj, pm = m[m.backend == "mujoco"], m[m.backend == "pymunk"]
    assert (mj.status == "failed").all() and mj.error.str.contains("penetration").all()
    assert (pm.status == "ok").all() and pm.within_tolerance.all()
    assert "penetration" in (out / "index.html").read_text()
    capsys.readouterr()
    assert main(["regress", str(out)]) == 1
    fails = [line for line in capsys.readouterr().out.splitlines() if line.startswith("FAIL")]
    assert len(fails) == 2 and all("mujoco: status" in line for line in fails)


def _single_sample(text: str) -> str:
    """A scenario file's text without its [sweep] table (one sample at its start.s0)."""
    head, _, rest = text.partition("[sweep]")
    assert rest, "no [sweep] table"
    _, _, tail = rest.partition("\n\n")
    return head + tail


def test_a_crashed_sensitive_push_fails_the_gate(tmp_path, capsys):
    # the reproduction: at s0 = 0.05 the triangle's sample is sensitive, and a pymunk
    # run that cannot meet max_penetration = 1e-12 fails; the gate used to skip it (exit 0)
    text = _single_sample((SCENARIOS / "figure5-triangle.toml").read_text())
    assert "s0 = 0.05\n" in text and "[sweep]" not in text
    path = tmp_path / "it.toml"
    path.write_text(text + "\n[backends.pymunk]\nmax_penetration = 1e-12\n")
    code = main(["regress", str(path), "--backend", "pymunk", "--quiet"])
    out = capsys.readouterr().out
    assert code == 1, out
    fails = [line for line in out.splitlines() if line.startswith("FAIL")]
    assert len(fails) == 1 and fails[0].startswith("FAIL figure5-triangle[0] pymunk: status = ")
    assert "penetration" in fails[0]
    assert out.splitlines()[-1] == "gate: 0 passed, 1 failed, 0 exempt, 0 not gated"
