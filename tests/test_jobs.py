"""The job layer: a Dask cluster gives the local results, an unreachable scheduler is a
one-line error, every key holds the source hash, and an edit of a kernel's callee is
recomputed (never reused from the cache, never run as stale machine code)."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from conftest import ROOT, SCENARIOS

from pushpose.fingerprint import compiled_source_hash, fingerprint, source_hash
from pushpose.jobs import Job, JsonFile, JsonLines, run_jobs

GATE = ROOT / ".ci" / "gate"
BIN = Path(sys.executable).parent
#: the columns that measure the machine, not the physics: they differ between any two runs
TIMING = ["wall_time_s"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("DASK_", "NUMBA_"))}
    return {**env, **extra}


def _cli(
    *args: str, env: dict[str, str] | None = None, timeout: float = 900, cwd: Path | None = None
) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "pushpose.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env or _env(),
        cwd=cwd,
    )


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A scheduler and two one-thread workers started with the ``dask`` command line on free
    ports (no dashboards); yields the scheduler's address."""
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    logs = tmp_path_factory.mktemp("dask")
    dask = str(BIN / "dask")
    procs = []

    def start(name: str, *args: str) -> None:
        log = (logs / f"{name}.log").open("w")
        procs.append(
            subprocess.Popen(
                [dask, *args], stdout=log, stderr=log, start_new_session=True, env=_env(), cwd=logs
            )
        )

    start("scheduler", "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard")
    for k in range(2):
        start(
            f"worker{k}",
            "worker",
            addr,
            "--nworkers",
            "1",
            "--nthreads",
            "1",
            "--no-dashboard",
            "--host",
            "127.0.0.1",
            "--local-directory",
            str(logs / f"w{k}"),
        )
    try:
        from distributed import Client

        deadline = time.time() + 90
        client = None
        while client is None:
            try:
                client = Client(addr, timeout=5, set_as_default=False)
            except OSError:
                if time.time() > deadline:
                    raise
                time.sleep(0.5)
        client.wait_for_workers(2, timeout=90)
        client.close()
        yield addr
    finally:
        for p in procs:
            os.killpg(p.pid, signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


def _two_samples(tmp_path: Path) -> Path:
    text = (GATE / "figure5.toml").read_text()
    assert "start = 0.002\nstop = 0.337\nnum = 10" in text
    path = tmp_path / "two.toml"
    path.write_text(text.replace("start = 0.002\nstop = 0.337\nnum = 10", "values = [0.08, 0.2]"))
    return path


# 17 s of `make test` (--durations, load ~4): moved out of the fast suite, still run in CI
# by .ci/run's `pytest -m slow tests/test_jobs.py` step, which starts the same cluster fixture
@pytest.mark.slow
def test_run_on_a_dask_cluster_gives_the_local_metrics(cluster, tmp_path):
    scenario = _two_samples(tmp_path)
    common = ("run", str(scenario), "--quiet", "--no-report")
    local = _cli(*common, "--out", str(tmp_path / "local"), "--workers", "2")
    assert local.returncode == 0, local.stderr
    remote = _cli(*common, "--out", str(tmp_path / "cluster"), "--scheduler", cluster)
    assert remote.returncode == 0, remote.stderr
    assert "6 pushes computed, 0 reused" in remote.stderr  # 2 samples x (analytic, pymunk, mujoco)
    a = pd.read_csv(tmp_path / "local" / "metrics.csv")
    b = pd.read_csv(tmp_path / "cluster" / "metrics.csv")
    assert len(a) == 4 and a["status"].eq("ok").all()
    pd.testing.assert_frame_equal(a.drop(columns=TIMING), b.drop(columns=TIMING))
    # the cluster's results are cached like local ones: a local rerun reuses every push
    again = _cli(*common, "--out", str(tmp_path / "cluster"), "--workers", "1")
    assert "0 pushes computed, 6 reused" in again.stderr, again.stderr


@pytest.mark.slow  # minutes: fresh workers build tables and compile (CI runs it: .ci/run)
def test_experiment_quick_on_a_dask_cluster_gives_the_local_table(cluster, tmp_path):
    env = _env(PUSHPOSE_CACHE=str(tmp_path / "cache"))  # the sensing table is built once
    common = (
        "experiment",
        "--quick",
        "--scenario",
        str(SCENARIOS / "figure5-triangle.toml"),
        "--backend",
        "analytic",
        "--backend",
        "pymunk",
        "--sigma",
        "0",
        "--sigma",
        "0.5",
        "--no-feasible",
        "--quiet",
    )
    local = _cli(*common, "--out", str(tmp_path / "local"), env=env)
    assert local.returncode == 0, local.stderr
    remote = _cli(*common, "--out", str(tmp_path / "cluster"), "--scheduler", cluster, env=env)
    assert remote.returncode == 0, remote.stderr
    assert "16 pushes (16 computed)" in remote.stderr
    a = pd.read_csv(tmp_path / "local" / "experiment.csv")
    b = pd.read_csv(tmp_path / "cluster" / "experiment.csv")
    assert len(a) == 8 * 2 * 2
    pd.testing.assert_frame_equal(a.drop(columns="push_wall_time_s"), b.drop(columns="push_wall_time_s"))
    sa = pd.read_csv(tmp_path / "local" / "experiment_summary.csv")
    sb = pd.read_csv(tmp_path / "cluster" / "experiment_summary.csv")
    pd.testing.assert_frame_equal(sa, sb)


def test_an_unreachable_scheduler_is_a_one_line_error(tmp_path):
    port = _free_port()  # nothing listens there
    res = _cli(
        "run",
        str(_two_samples(tmp_path)),
        "--out",
        str(tmp_path / "out"),
        "--scheduler",
        f"tcp://127.0.0.1:{port}",
        "--quiet",
        timeout=60,
    )
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "--scheduler" in lines[0] and str(port) in lines[0], res.stderr


def _double(x: float) -> dict[str, float]:
    return {"x": x, "twice": 2 * x}


def test_results_are_stored_under_their_key_and_reused(tmp_path):
    jobs = [
        Job(fingerprint("test-double", x=x), _double, (x,), tmp_path / f"{x}.json", label=str(x))
        for x in (1.0, 2.5)
    ]
    first = run_jobs(jobs, JsonFile(), workers=1, progress=False)
    assert (first.computed, first.reused) == (2, 0)
    again = run_jobs(jobs, JsonFile(), workers=1, progress=False)
    assert (again.computed, again.reused) == (0, 2)
    assert again.results == first.results
    # a file holding another key (other code, other inputs) is computed again
    moved = Job(fingerprint("test-double", x=1.0, v=2), _double, (1.0,), jobs[0].path)
    assert run_jobs([moved], JsonFile(), workers=1, progress=False).computed == 1
    lines = JsonLines()
    rec = Job(fingerprint("test-double", x=3.0), _double, (3.0,), tmp_path / "many.jsonl")
    assert run_jobs([rec], lines, workers=1, progress=False).computed == 1
    assert run_jobs([rec], JsonLines(), workers=1, progress=False).reused == 1


def test_every_key_holds_the_source_hash(monkeypatch):
    import pushpose.fingerprint as fp

    key = fingerprint("k", a=1)
    monkeypatch.setattr(fp, "source_hash", lambda: "0" * 64)
    assert fingerprint("k", a=1) != key  # same inputs, other code: another key
    assert len(source_hash()) == 64 and len(compiled_source_hash()) == 64


def test_numba_code_lives_only_in_the_packages_named_for_its_cache():
    """numba's cache folder is named by the hash of pushpose.analytic and pushpose.engines,
    which is only sound if no compiled function lives (so none is called) elsewhere."""
    others = [ROOT / "pushpose", ROOT / "studies", ROOT / "reports"]
    found = [str(p) for d in others for p in d.rglob("*.py") if "njit" in p.read_text(encoding="utf-8")]
    assert found == []
    assert os.environ["NUMBA_CACHE_DIR"].endswith(compiled_source_hash()[:16])


def _install_copy(dest: Path) -> Path:
    """A copy of the package laid out as an installed one: dest/pushpose/{analytic, ...}."""
    pkg = dest / "pushpose"
    shutil.copytree(ROOT / "pushpose", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    for sub in ("analytic", "engines", "studies", "reports", "scenarios"):
        shutil.copytree(ROOT / sub, pkg / sub, ignore=shutil.ignore_patterns("__pycache__"))
    return pkg


@pytest.mark.slow  # minutes: fresh workers build tables and compile (CI runs it: .ci/run)
def test_an_edit_of_a_kernels_callee_is_recomputed_not_reused(tmp_path):
    """Edit analytic/friction.py (called by the compiled integrator, whose own file does not
    change) in a temporary install: the next run misses the push cache and runs the new
    machine code, so its result differs."""
    site = tmp_path / "site"
    pkg = _install_copy(site)
    env = _env(PYTHONPATH=str(site), PUSHPOSE_CACHE=str(tmp_path / "cache"))
    text = (GATE / "figure5.toml").read_text()
    scenario = tmp_path / "one.toml"
    scenario.write_text(text.replace("start = 0.002\nstop = 0.337\nnum = 10", "values = [0.08]"))
    cmd = ("run", str(scenario), "--backend", "analytic", "--out", str(tmp_path / "out"), "--workers", "1")
    where = subprocess.run(
        [sys.executable, "-c", "import pushpose.analytic.friction as f; print(f.__file__)"],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
        timeout=120,
    )
    assert where.stdout.strip() == str(pkg / "analytic" / "friction.py"), where.stderr

    # run from tmp_path: from the repository, `python -m` would import its own pushpose
    first = _cli(*cmd, "--quiet", "--no-report", env=env, timeout=600, cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    assert "1 pushes computed, 0 reused" in first.stderr
    before = pd.read_csv(tmp_path / "out" / "samples.csv")

    # the polygon's near-field friction torque: phi / 3 -> phi / 2 (a callee of the kernels)
    friction = pkg / "analytic" / "friction.py"
    src = friction.read_text()
    start = src.index("def _polygon_near(")
    end = src.index("return gx, gy, phi / 3.0", start)
    friction.write_text(src[:end] + "return gx, gy, phi / 2.0" + src[end + len("return gx, gy, phi / 3.0") :])

    second = _cli(*cmd, "--quiet", "--no-report", env=env, timeout=600, cwd=tmp_path)
    assert second.returncode == 0, second.stderr
    assert "1 pushes computed, 0 reused" in second.stderr  # the cached push was not reused
    after = pd.read_csv(tmp_path / "out" / "samples.csv")
    # ... and the new friction ran. The code is deterministic (a rerun of unchanged code
    # reproduces its push bit for bit, and is reused above), so any change of the outcome
    # shows the edited machine code ran: a larger resisting torque turns the triangle
    # differently, or makes the push fail
    assert before["status"].iloc[0] == "ok", before["error"].iloc[0]
    b, a = before.iloc[0], after.iloc[0]
    changed = a["status"] != b["status"] or a["theta_end_deg"] != b["theta_end_deg"]
    assert changed, "the edited friction gave the old result: stale machine code ran"
    if a["status"] != "ok":  # the edit's failure, not the install's
        assert "Error" in a["error"] and "Import" not in a["error"], a["error"]
    assert len(list((tmp_path / "cache" / "numba").iterdir())) == 2  # one folder per source


def _threads_seen(_: int) -> dict[str, str | int]:
    from pushpose.jobs import thread_budget

    return {"budget": thread_budget(), "omp": os.environ.get("OMP_NUM_THREADS", "")}


def test_workers_times_threads_never_exceeds_the_cores(tmp_path):
    jobs = [
        Job(fingerprint("test-threads", i=i), _threads_seen, (i,), tmp_path / f"{i}.json") for i in range(4)
    ]
    seen = run_jobs(jobs, JsonFile(), workers=2, progress=False).results.values()
    share = max(1, (os.cpu_count() or 1) // 2)
    assert {r["budget"] for r in seen} == {share} and {r["omp"] for r in seen} == {str(share)}
