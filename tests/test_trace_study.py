"""The trace study's data sources: every available engine by default, the unavailable ones
reported as skipped, and a run on new engines merged beside the committed rows."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from pushpose import registry
from pushpose.errors import ScenarioError
from pushpose.registry import BackendInfo
from pushpose.studies.trace_study import default_backends, main, merge_sweeps, run_trace_study

HINT = "pip install nosuch-engine"


@pytest.fixture
def missing_engine(monkeypatch):
    """A registered engine whose module does not exist (the registry's own availability check
    decides; nothing is imported but that missing module)."""
    monkeypatch.setitem(registry._EXTRA, "nosuch", ("nosuch_module_for_tests:Simulator", HINT))
    registry._CACHE.pop("nosuch", None)
    return "nosuch"


@pytest.fixture
def fake_registry(monkeypatch):
    """The registry's listing replaced: analytic, pymunk and mujoco available, an engine
    named 'aardvark' available (sorted after the core ones), one unavailable."""
    infos = [
        BackendInfo("aardvark", "x:Y", True, version="1"),
        BackendInfo("analytic", "x:Y", True, version="1"),
        BackendInfo("broken", "x:Y", False, error=f"backend 'broken' is unavailable; install: {HINT}"),
        BackendInfo("mujoco", "x:Y", True, version="1"),
        BackendInfo("pymunk", "x:Y", True, version="1"),
    ]
    monkeypatch.setattr(registry, "list_backends", lambda: infos)


def test_default_backends_are_every_available_engine(fake_registry, capsys):
    names, skipped = default_backends()
    assert names == ["analytic", "pymunk", "mujoco", "mujoco@best", "aardvark"]
    assert list(skipped) == ["broken"] and HINT in skipped["broken"]
    err = capsys.readouterr().err
    assert "skipped-unavailable: broken" in err and HINT in err


def test_an_unavailable_engine_is_skipped_by_the_registrys_check(missing_engine, monkeypatch, capsys):
    # the real registry listing, with the other engines' imports stubbed out to stay cheap
    real = registry.get_backend

    def get(name):
        if name == missing_engine:
            return real(name)
        return type("Sim", (), {"version": staticmethod(lambda: "1"), "settings": ()})

    monkeypatch.setattr(registry, "get_backend", get)
    names, skipped = default_backends()
    assert missing_engine not in names and names[0] == "analytic"
    assert "nosuch_module_for_tests" in skipped[missing_engine] and HINT in skipped[missing_engine]
    assert f"skipped-unavailable: {missing_engine}" in capsys.readouterr().err


def test_an_explicit_unavailable_backend_is_refused(missing_engine, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["--backend", missing_engine, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and missing_engine in err[0] and HINT in err[0]
    assert not out.exists()


def _rows(scenario: str, backend: str, n: int, tag: float) -> pd.DataFrame:
    return pd.DataFrame({"scenario": scenario, "backend": backend, "s0": range(n), "tag": tag})


def test_merge_replaces_only_the_data_run_again():
    old = pd.concat(
        [_rows("tri", "analytic", 3, 0), _rows("tri", "pymunk", 3, 0), _rows("hex", "analytic", 2, 0)]
    )
    new = pd.concat([_rows("tri", "pymunk", 3, 1), _rows("tri", "drake", 3, 1), _rows("hex", "drake", 2, 1)])
    m = merge_sweeps(old, new)
    assert len(m) == 3 + 3 + 3 + 2 + 2
    got = m.groupby(["scenario", "backend"], sort=False)["tag"].agg(["size", "min", "max"])
    assert got.loc[("tri", "analytic")].tolist() == [3, 0, 0]  # kept
    assert got.loc[("tri", "pymunk")].tolist() == [3, 1, 1]  # replaced, not doubled
    assert got.loc[("hex", "analytic")].tolist() == [2, 0, 0]
    assert got.loc[("tri", "drake")].tolist() == [3, 1, 1]
    # each scenario's rows together, in order of first appearance
    assert list(dict.fromkeys(m["scenario"])) == ["tri", "hex"]
    assert (m["scenario"].iloc[:9] == "tri").all()


@pytest.mark.slow  # two tiny study runs (2 starts, a 0.5 s push) with an engine
def test_a_merged_run_keeps_the_earlier_rows(tmp_path, monkeypatch):
    monkeypatch.setenv("PUSHPOSE_CACHE", str(tmp_path / "tables"))
    out = tmp_path / "trace"
    small = dict(
        scenarios=("hexagon",),
        sigmas=(0.0, 1.0),
        reps=1,
        durations=(0.5,),
        duration_reps=1,
        samples=2,
        progress=False,
    )
    run_trace_study(out, backends=["analytic"], command="first", **small)
    first = pd.read_csv(out / "sweeps.csv")
    duration = (out / "duration.csv").read_text()
    run_trace_study(out, backends=["pymunk"], command="second", merge=True, **small)
    both = pd.read_csv(out / "sweeps.csv")
    kept = both[both.backend == "analytic"].reset_index(drop=True)
    pd.testing.assert_frame_equal(kept, first, check_dtype=False)  # the same values (0 read back as float)
    assert (both.backend == "pymunk").sum() == len(first)
    assert (out / "duration.csv").read_text() == duration  # analytic data, not run again
    info = json.loads((out / "info.json").read_text())
    assert [(s["command"], s["backends"]) for s in info["sources"]] == [
        ("first", ["analytic"]),
        ("second", ["pymunk"]),
    ]
    assert info["duration_source"]["command"] == "first"
    summ = pd.read_csv(out / "sweeps_summary.csv")
    assert set(summ.backend) == {"analytic", "pymunk"}
    md = (out / "summary.md").read_text()
    assert "`first`" in md and "`second`" in md
    # rows made with other settings are not merged, and nothing is written
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    with pytest.raises(ScenarioError, match="not comparable"):
        run_trace_study(out, backends=["pymunk"], merge=True, **{**small, "reps": 2})
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before


def test_calibration_is_reported_per_data_source(tmp_path):
    """Two sources counted by hand: analytic 2 of 3 unique answers within 2 s0_std, the
    engine 1 of 2 (its ambiguous row and its sigma-0 row are not counted); the summary is
    re-rendered from the files alone, with the per-source shares and the pooled 3 of 5."""
    from pushpose.studies.trace_study import calibration_by_backend, render_summary

    rows = [
        # backend, sigma, outcome, s0 error (m), s0_std (m)
        ("analytic", 0.5, "success", 0.0005, 0.001),
        ("analytic", 0.5, "wrong", 0.0030, 0.001),
        ("analytic", 1.0, "success", -0.0019, 0.001),
        ("analytic", 1.0, "ambiguous", 0.0100, 0.001),
        ("eng", 0.5, "success", 0.0001, 0.001),
        ("eng", 0.5, "success", 0.0021, 0.001),
        ("eng", 0.0, "success", 0.0050, 0.001),
    ]
    df = pd.DataFrame(rows, columns=["backend", "sigma_deg", "trace_outcome", "trace_s0_err", "trace_s0_std"])
    per = calibration_by_backend(df)
    assert per == {
        "analytic": {"unique_answers": 3, "inside_2_std": pytest.approx(2 / 3)},
        "eng": {"unique_answers": 2, "inside_2_std": 0.5},
    }
    out = tmp_path / "trace"
    out.mkdir()
    df.to_csv(out / "sweeps.csv", index=False)
    from pushpose.studies.trace_study import METHODS

    summ = pd.DataFrame(
        {
            "scenario": "s",
            "backend": "analytic",
            "sigma_deg": 0.5,
            "method": list(METHODS),
            "success_all": 0.5,
        }
    )
    for c in ("traces", "success", "ambiguous", "wrong", "none", "no_data", "wrong_all"):
        summ[c] = 1
    summ["ambiguous_true_found"] = summ["success_where_ideal_success"] = 1.0
    summ.to_csv(out / "sweeps_summary.csv", index=False)
    summ.drop(columns=["scenario", "backend", "sigma_deg"]).assign(duration=0.5).to_csv(
        out / "duration_summary.csv", index=False
    )
    info = {"command": "c", "commit": "x", "elapsed_s": 1.0, "backends": ["analytic", "eng"], "samples": None}
    info |= {"reps": 1, "sigma_floor_deg": 0.1, "calibration": {}}
    (out / "info.json").write_text(json.dumps(info))
    new = render_summary(out)
    assert new["calibration"] == {"unique_answers": 5, "inside_2_std": pytest.approx(3 / 5)}
    text = (out / "summary.md").read_text()
    assert "analytic 66.7 % of 3; eng 50.0 % of 2; all sources pooled 60.0 % of 5" in text


def test_a_recipe_gets_its_engines_noise_draws(monkeypatch, shared_tables):
    """ENGINE@RECIPE rows are a paired comparison with ENGINE's: the same noise-free trace
    evaluated under the two labels gives the same noisy readings, hence the same answers
    (every column but the label equal), while another engine's label draws other noise."""
    from dataclasses import replace

    from pushpose.analytic.model import build_model
    from pushpose.analytic.table import table_for
    from pushpose.studies.trace_study import (
        IdealObserver,
        _load,
        analytic_trace,
        evaluate,
        noise_source,
        output_times,
    )

    labels = ("bullet@best", "bullet", "analytic")
    assert [noise_source(b) for b in labels] == ["bullet", "bullet", "analytic"]
    monkeypatch.setenv("PUSHPOSE_CACHE", str(shared_tables))  # the hexagon's table, built once
    sc = _load("hexagon")
    base = replace(sc, sweep=None)
    model = build_model(base)
    times = output_times(base)
    s0 = list(sc.samples())[3][0]
    (tr,) = analytic_trace(model, [s0], times)
    table, ideal = table_for(model), IdealObserver(model, times)

    def row(label: str) -> dict:
        r = evaluate(base, model, table, ideal, s0, tr, 1.0, 0, label)
        return {k: v for k, v in r.items() if k not in ("backend", "trace_ms")}

    best, default, other = row("bullet@best"), row("bullet"), row("drake")
    pd.testing.assert_series_equal(pd.Series(best), pd.Series(default))  # NaN equal to NaN
    assert best["trace_s0"] != other["trace_s0"]


def test_mismatch_tail_counts_the_starts_above_the_floor():
    """Counted by hand: engine 'e' has 4 noise-free starts with RMS 0.05, 0.08, 0.15, 0.30 deg
    (2 above 0.1 deg), and 3 wrong answers of which 2 come from those two starts; rows of
    another scenario or backend are not counted, a backend without rows gives no row."""
    from pushpose.studies.trace_study import mismatch_tail

    rms = {0.01: 0.05, 0.02: 0.08, 0.03: 0.15, 0.04: 0.30}
    rows = [("figure5-triangle", "e", 0.0, s, r, "success") for s, r in rms.items()]
    rows += [
        ("figure5-triangle", "e", 1.0, 0.03, 0.15, "wrong"),
        ("figure5-triangle", "e", 2.0, 0.04, 0.30, "wrong"),
        ("figure5-triangle", "e", 1.0, 0.01, 0.05, "wrong"),
        ("figure5-triangle", "e", 1.0, 0.02, 0.08, "ambiguous"),
        ("hexagon", "e", 0.0, 0.05, 0.90, "wrong"),
        ("figure5-triangle", "f", 0.0, 0.01, 0.50, "wrong"),
    ]
    cols = ["scenario", "backend", "sigma_deg", "s0", "model_rms_deg", "trace_outcome"]
    df = pd.DataFrame(rows, columns=cols)
    tail = mismatch_tail(df, ["e", "missing"])
    assert tail.to_dict("records") == [
        {
            "backend": "e",
            "starts": 4,
            "above": 2,
            "median": pytest.approx(0.115),
            "p90": pytest.approx(0.255),  # linear interpolation: 0.15 + 0.7 x 0.15
            "largest": 0.30,
            "wrong": 3,
            "wrong_from_above": 2,
        }
    ]


def test_the_friction_study_reuses_its_ideal_observer_only_on_the_same_run(
    tmp_path, monkeypatch, shared_tables
):
    """``--reuse-ideal`` runs the joint trace sensing again and takes the ideal observer's
    columns (and the commit that computed them) from the earlier CSV of the same run: on
    unchanged code every column but the timing equals the first run's; a run with other
    noise draws is refused (exit 2) and leaves the earlier files as they were."""
    from pushpose.studies.trace_study import run_mu_study

    monkeypatch.setenv("PUSHPOSE_CACHE", str(shared_tables))  # the triangle's mu tables, built once
    # mu in [0.30, 0.34]: the fewest tables (4), ideal observer on 3 mu values x 0.5 mm
    kw = dict(samples=2, reps=1, sigmas=(1.0,), mu_range=(0.30, 0.34), ideal_step=0.02, ideal_spacing=5e-4)
    first = run_mu_study(tmp_path, **kw)
    assert set(first["ideal_outcome"]) <= {"success", "ambiguous", "wrong", "none"} and len(first) == 2
    again = run_mu_study(tmp_path, reuse_ideal=True, **kw)
    pd.testing.assert_frame_equal(first.drop(columns="trace_s"), again.drop(columns="trace_s"))
    summary = (tmp_path / "mu_summary.md").read_text(encoding="utf-8")
    assert f"computed at commit `{first['ideal_commit'].iloc[0]}` and reused by `--reuse-ideal`" in summary
    before = (tmp_path / "mu.csv").read_bytes()
    code = main(
        [
            "--part",
            "mu",
            "--samples",
            "2",
            "--reps",
            "2",
            "--ideal-step",
            "0.05",
            "--reuse-ideal",
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 2 and (tmp_path / "mu.csv").read_bytes() == before
