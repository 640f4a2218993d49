"""Every bad input the command line can get is answered with exit 2 and one line naming the
argument, or the file and key, and nothing is written (issue 12's cases, one test each)."""

from __future__ import annotations

import copy
import inspect
import socket
from pathlib import Path

import pytest
from conftest import SCENARIOS

from pushpose import progress
from pushpose.cli import _join_negative_values, build_parser, main
from pushpose.scenario import MAX_SWEEP_SAMPLES, SweepValues, load_scenario

HEXAGON = SCENARIOS / "hexagon.toml"


def _run(args, capsys) -> tuple[int, str]:
    code = main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.err


def _one_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def _files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.is_file())


def _variant(tmp_path: Path, extra: str = "", *, replace: tuple[str, str] | None = None) -> Path:
    """The hexagon with a two-sample sweep and a short push, plus ``extra`` TOML."""
    text = HEXAGON.read_text(encoding="utf-8").split("[sweep]")[0]
    text = text.replace("duration = 1.0", "duration = 0.2")
    text += '[sweep]\nparameter = "start.s0"\nvalues = [0.21, 0.23]\n' + extra
    if replace:
        text = text.replace(*replace)
    path = tmp_path / "variant.toml"
    path.write_text(text, encoding="utf-8")
    return path


# --- output paths --------------------------------------------------------------------------


def test_simulate_out_is_a_folder(tmp_path, capsys):
    code, err = _run(["simulate", HEXAGON, "--out", tmp_path], capsys)
    line = _one_line(err)
    assert code == 2 and "--out" in line and "folder" in line
    assert _files(tmp_path) == []


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc (a folder no file fits in)")
def test_simulate_out_in_an_unwritable_folder(capsys):
    code, err = _run(["simulate", HEXAGON, "--out", "/proc/x.csv"], capsys)
    line = _one_line(err)
    assert code == 2 and "--out" in line and "/proc/x.csv" in line


def test_simulate_out_in_a_missing_folder(tmp_path, capsys):
    code, err = _run(["simulate", HEXAGON, "--out", tmp_path / "nope" / "x.csv"], capsys)
    assert code == 2 and "--out" in _one_line(err)
    assert list(tmp_path.iterdir()) == []


def test_regress_junit_and_baseline_outputs_are_checked_before_running(tmp_path, capsys):
    code, err = _run(["regress", HEXAGON, "--junit", tmp_path], capsys)
    assert code == 2 and "--junit" in _one_line(err)
    code, err = _run(["regress", HEXAGON, "--update-baseline"], capsys)
    assert code == 2 and "--baseline" in _one_line(err)
    assert _files(tmp_path) == []


# --- numbers on the command line ------------------------------------------------------------


@pytest.mark.parametrize(
    "args,flag",
    [
        (["regress", "x.toml", "--drift", "-1"], "--drift"),
        (["regress", "x.toml", "--drift=nan"], "--drift"),
        (["sense", "x.toml", "--contact", "0.5:80", "--tolerance", "-1"], "--tolerance"),
        (["sense", "x.toml", "--contact", "0.5:80", "--tolerance", "0"], "--tolerance"),
        (["run", "x.toml", "--out", "o", "--workers", "0"], "--workers"),
        (["table1", "--workers", "-2"], "--workers"),
        (["table1", "--seed", "-1"], "--seed"),
        (["experiment", "--out", "o", "--samples", "0"], "--samples"),
        (["experiment", "--out", "o", "--sigma", "-0.5"], "--sigma"),
        (["experiment", "--out", "o", "--workers", "1.5"], "--workers"),
        (["assumptions", "--samples", "0"], "--samples"),
        (["assumptions", "--sigma", "inf"], "--sigma"),
    ],
)
def test_out_of_range_numbers_name_their_flag(tmp_path, capsys, monkeypatch, args, flag):
    monkeypatch.chdir(tmp_path)
    code, err = _run(args, capsys)
    line = _one_line(err)
    assert code == 2 and flag in line, line
    assert list(tmp_path.iterdir()) == []


def test_contact_with_a_negative_time_is_parsed_not_taken_for_an_option(capsys):
    args = build_parser().parse_args(_join_negative_values(["sense", "x.toml", "--contact", "-0.5:84.69"]))
    assert args.contact == ["-0.5:84.69"]
    code, err = _run(["sense", HEXAGON, "--contact", "-0.5:84.69"], capsys)
    line = _one_line(err)
    # argparse no longer answers "expected one argument": the contact itself is judged
    assert code == 2 and "--contact" in line and "-0.5" in line and "expected one argument" not in line


# --- Table 1 ---------------------------------------------------------------------------------


def test_table1_unknown_row_names_tests(tmp_path, capsys):
    code, err = _run(["table1", "--tests", "bogus=5", "--out", tmp_path / "t"], capsys)
    line = _one_line(err)
    assert code == 2 and "--tests" in line and "bogus" in line and "--rows" not in line
    assert not (tmp_path / "t").exists()


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]  # free, and closed once the socket is


def test_table1_unreachable_scheduler_is_refused_before_any_work(tmp_path, capsys):
    address = f"tcp://127.0.0.1:{_closed_port()}"
    code, err = _run(
        [
            "table1",
            "--scheduler",
            address,
            "--tests",
            "ellipse-ellipse=1",
            "--out",
            tmp_path / "t",
            "--quiet",
        ],
        capsys,
    )
    line = _one_line(err)
    assert code == 2 and "--scheduler" in line and address in line
    assert not (tmp_path / "t").exists()


def test_table1_scheduler_address_must_be_host_port(capsys):
    code, err = _run(["table1", "--scheduler", "nonsense", "--tests", "ellipse-ellipse=1"], capsys)
    assert code == 2 and "--scheduler" in _one_line(err)


# --- backend tables --------------------------------------------------------------------------


@pytest.mark.parametrize("command", ["simulate", "run", "regress"])
def test_typod_backend_table_is_refused_at_load(tmp_path, capsys, command):
    path = _variant(tmp_path, "\n[backends.mujuco]\nsupport_points = 64\n")
    out = tmp_path / "out"
    args = {
        "simulate": ["simulate", path, "--out", tmp_path / "o.csv"],
        "run": ["run", path, "--backend", "analytic", "--out", out, "--workers", "1"],
        "regress": ["regress", path, "--backend", "analytic"],
    }[command]
    code, err = _run(args, capsys)
    line = _one_line(err)
    assert code == 2 and "backends.mujuco" in line and "variant.toml" in line and "mujoco" in line
    assert _files(tmp_path) == [path]


def test_typod_tolerance_table_is_refused(tmp_path, capsys):
    path = _variant(tmp_path, "\n[tolerance.pymnuk]\nu_max_deg = 2.0\n")
    code, err = _run(["simulate", path, "--out", tmp_path / "o.csv"], capsys)
    assert code == 2 and "tolerance.pymnuk" in _one_line(err)


@pytest.mark.parametrize("backend", ["mujoco", "pymunk", "analytic"])
def test_unknown_setting_of_any_backend_is_refused_whichever_runs(tmp_path, capsys, backend):
    path = _variant(tmp_path, f"\n[backends.{backend}]\nfoo = 1\n")
    code, err = _run(["simulate", path, "--backend", "analytic", "--out", tmp_path / "o.csv"], capsys)
    line = _one_line(err)
    assert code == 2 and f"backends.{backend}.foo" in line
    assert not (tmp_path / "o.csv").exists()


def test_bad_value_of_a_known_setting_is_refused_at_load(tmp_path, capsys):
    path = _variant(tmp_path, "\n[backends.mujoco]\nsupport_points = -3\n")
    code, err = _run(["simulate", path, "--out", tmp_path / "o.csv"], capsys)
    assert code == 2 and "backends.mujoco.support_points" in _one_line(err)


# --- sweeps ----------------------------------------------------------------------------------


def test_sweep_size_is_bounded(tmp_path, capsys):
    path = _variant(
        tmp_path, replace=("values = [0.21, 0.23]", "start = 0.004\nstop = 0.296\nnum = 100000000")
    )
    code, err = _run(["run", path, "--out", tmp_path / "out", "--backend", "analytic"], capsys)
    line = _one_line(err)
    assert code == 2 and "sweep.num" in line and str(MAX_SWEEP_SAMPLES) in line
    assert not (tmp_path / "out").exists()
    values = ", ".join(["0.21"] * (MAX_SWEEP_SAMPLES + 1))
    path = _variant(tmp_path, replace=("values = [0.21, 0.23]", f"values = [{values}]"))
    code, err = _run(["simulate", path, "--out", tmp_path / "o.csv"], capsys)
    assert code == 2 and "sweep.values" in _one_line(err)


def test_sweep_values_are_lazy_and_match_linspace():
    v = SweepValues(start=0.004, stop=0.296, num=MAX_SWEEP_SAMPLES)
    assert len(v) == MAX_SWEEP_SAMPLES
    assert v[0] == 0.004 and v[-1] == pytest.approx(0.296, abs=1e-15)
    step = (0.296 - 0.004) / (MAX_SWEEP_SAMPLES - 1)
    assert v[1234] == 0.004 + 1234 * step  # the same formula as the eager expansion had
    assert copy.deepcopy(v) is v and len(repr(v)) < 100
    assert not hasattr(v, "__dict__")  # no stored list: slots hold start, step and num only
    assert SweepValues([0.1, 0.2]) == (0.1, 0.2) and list(SweepValues(start=1.0, stop=1.0, num=1)) == [1.0]
    with pytest.raises(IndexError):
        v[MAX_SWEEP_SAMPLES]


def test_samples_are_generated_one_at_a_time():
    sc = load_scenario(HEXAGON)
    gen = sc.samples()
    assert inspect.isgenerator(gen)
    value, first = next(gen)
    assert first.start.s0 == value == sc.sweep.values[0]
    assert sc.n_samples == len(sc.sweep.values) == 24


@pytest.mark.parametrize(
    "sweep,key",
    [
        ('parameter = "plane.mu"\nvalues = [0.2, -1.0]', "sweep.values[1]"),
        ('parameter = "object.mass"\nvalues = [0.0]', "sweep.values[0]"),
        ('parameter = "output.dt"\nvalues = [1e-9]', "sweep.values[0]"),
        ('parameter = "object.shape"\nvalues = [1.0]', "sweep.parameter"),
        ('parameter = "finger.length"\nvalues = [0.1]', "sweep.parameter"),  # a disc has no length
    ],
)
def test_every_swept_value_is_checked_like_the_file(tmp_path, capsys, sweep, key):
    path = _variant(tmp_path, replace=('parameter = "start.s0"\nvalues = [0.21, 0.23]', sweep))
    code, err = _run(["simulate", path, "--out", tmp_path / "o.csv"], capsys)
    assert code == 2 and key in _one_line(err)


@pytest.mark.parametrize(
    "old,new,key",
    [
        ("duration = 0.2", "duration = 1e6", "motion.duration"),
        ("duration = 0.2", "duration = 500.0\n[output]\ndt = 1e-4", "output.dt"),
    ],
)
def test_push_length_is_bounded(tmp_path, capsys, old, new, key):
    path = _variant(tmp_path, replace=(old, new))
    code, err = _run(["simulate", path, "--out", tmp_path / "o.csv"], capsys)
    assert code == 2 and key in _one_line(err)


def test_a_long_sweep_shows_progress_while_it_is_checked(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(progress, "DELAY_S", 0.0)  # the bar's delay, not a clock in the test
    path = _variant(tmp_path, replace=("values = [0.21, 0.23]", "start = 0.004\nstop = 0.296\nnum = 60"))
    load_scenario(path)
    assert "checking variant.toml" in capsys.readouterr().err
    progress.set_enabled(False)
    try:
        load_scenario(path)
        assert capsys.readouterr().err == ""
    finally:
        progress.set_enabled(True)


# --- what simulate says ---------------------------------------------------------------------------


def test_simulate_says_it_ignores_the_sweep_and_times_the_push_apart(tmp_path, capsys):
    path = _variant(tmp_path)
    code, err = _run(["simulate", path, "--out", tmp_path / "o.csv"], capsys)
    assert code == 0
    assert "ignored its [sweep] of start.s0 (2 samples" in err
    assert "push " in err and "start-up before it" in err


def test_warmup_says_what_it_compiles(capsys):
    code, err = _run(["warmup"], capsys)
    assert code == 0
    assert "[1/6] polygon object, disc finger" in err and "[6/6]" in err


def test_a_listening_scheduler_address_passes_the_check():
    from pushpose.cli import _check_scheduler

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))  # a free port, not 8787
        s.listen()
        _check_scheduler(f"tcp://127.0.0.1:{s.getsockname()[1]}")
        _check_scheduler(f"127.0.0.1:{s.getsockname()[1]}")


def test_table1_local_cluster_needs_no_fixed_port(tmp_path, recwarn):
    """Dask's scheduler and workers take free ports (scheduler_port 0, no dashboard), so a
    taken 8787, Dask's default dashboard port, changes nothing."""
    from pushpose.studies.table1 import run_table1

    blocker = socket.socket()
    try:
        blocker.bind(("127.0.0.1", 8787))
        blocker.listen()
    except OSError:
        pass  # already taken by someone else: the same condition
    try:
        table = run_table1(tmp_path, counts={"ellipse-ellipse": 1}, workers=1, chunk=1, progress=False)
    finally:
        blocker.close()
    assert int(table["tests"].iloc[0]) == 1
    assert not [w for w in recwarn if "8787" in str(w.message)]
