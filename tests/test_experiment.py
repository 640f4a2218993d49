"""The closed-loop sensing experiment: engine pushes sensed by the analytic model."""

from __future__ import annotations

import math

import pandas as pd
import pytest
from conftest import SCENARIOS

from pushpose.cli import main
from pushpose.errors import ScenarioError
from pushpose.studies.experiment import (
    feasible_poses,
    noise_tolerance_deg,
    run_experiment,
    summarize,
    sweep_values,
)

TRIANGLE = SCENARIOS / "figure5-triangle.toml"
# well away from vertices and unstable starts: the analytic model's own pushes sense
# uniquely there (measured; near a vertex u(s0, T/2) changes by degrees per mm)
S0 = [0.05, 0.08, 0.2, 0.3]


@pytest.fixture
def cache(shared_tables, monkeypatch):
    """The session's shared table cache (conftest.py): the Figure 5 triangle's sensing
    table is built once for these tests, not once per test."""
    monkeypatch.setenv("PUSHPOSE_CACHE", str(shared_tables))


@pytest.mark.slow  # 68 s in the measured suite (--durations at load ~22)
def test_small_experiment_is_persisted_and_reused(tmp_path, cache):
    out = tmp_path / "exp"
    kwargs = dict(
        scenarios=(TRIANGLE,),
        backends=("analytic", "pymunk"),
        sigmas_deg=(0.0, 1.0),
        samples=S0,
        progress=False,
        workers=2,
    )
    df = run_experiment(out, **kwargs)
    assert len(df) == len(S0) * 2 * 2
    assert df.attrs["pushes_computed"] == len(S0) * 2 and df.attrs["pushes_reused"] == 0
    exact = df[(df.backend == "analytic") & (df.sigma_deg == 0.0)]
    assert (exact.outcome == "success").all(), exact[["s0", "outcome", "n_candidates"]]
    assert set(df.outcome) <= {"success", "ambiguous", "wrong", "not_found", "no_data"}
    assert (df[df.sigma_deg == 1.0].tolerance_deg == 3.0).all()
    assert noise_tolerance_deg(0.0) == 0.05
    # noise is drawn per (scenario, sample, backend, sigma) and added to u1, u2 only
    noisy = df[df.sigma_deg == 1.0]
    assert (noisy.u1_sensed != noisy.u1).all() and (exact.u1_sensed == exact.u1).all()

    for name in ("experiment.csv", "experiment_summary.csv", "experiment_summary.md", "experiment.png"):
        assert (out / name).stat().st_size > 0, name
    assert len(list((out / "pushes").rglob("*.json"))) == len(S0) * 2
    summary = pd.read_csv(out / "experiment_summary.csv")
    row = summary[(summary.backend == "analytic") & (summary.sigma_deg == 0.0)].iloc[0]
    assert row.success_ratio == 1.0 and row.samples == len(S0)
    assert not list(out.rglob("*.tmp"))

    again = run_experiment(out, **kwargs)
    assert again.attrs["pushes_computed"] == 0 and again.attrs["pushes_reused"] == len(S0) * 2
    pd.testing.assert_frame_equal(again.drop(columns="push_wall_time_s"), df.drop(columns="push_wall_time_s"))
    assert summarize(again).equals(summarize(df))


def test_lost_contact_is_no_data(tmp_path, cache):
    # from s0 = 2 mm the triangle slides off the finger before T on every backend
    df = run_experiment(
        tmp_path,
        scenarios=(TRIANGLE,),
        backends=("analytic",),
        sigmas_deg=(0.0,),
        samples=[0.002],
        progress=False,
        workers=1,
    )
    assert df.outcome.tolist() == ["no_data"] and math.isfinite(df.lost_contact_t.iloc[0])


def test_hexagon_samples_avoid_vertices():
    import dataclasses

    from pushpose.geometry import make_object
    from pushpose.scenario import load_scenario

    sc = dataclasses.replace(load_scenario(SCENARIOS / "hexagon.toml"), sweep=None)
    values = sweep_values(sc)
    S = make_object(sc.object).S
    assert len(values) == 60
    assert min(min(abs(v - s) for s in S) for v in values) >= 0.002 - 1e-12


def test_feasible_poses_of_figure5(tmp_path, cache):
    poses = feasible_poses(tmp_path, backends=("analytic",))
    assert len(poses) >= 2 and poses.true.sum() == 1
    assert abs(poses[poses.true].s0.iloc[0] - 0.11) < 1e-6
    assert (poses.residual < 0.05).all()
    assert (tmp_path / "feasible_poses.png").stat().st_size > 0
    text = (tmp_path / "feasible_poses.md").read_text()
    assert "0.11000" in text and f"{len(poses)} feasible poses" in text


@pytest.mark.parametrize(
    "kwargs,needle",
    [
        ({"sigmas_deg": (-1.0,)}, "sigma"),
        ({"sigmas_deg": (math.nan,)}, "sigma"),
        ({"backends": ("nosuch",)}, "unknown backend"),
        ({"samples": 0}, "samples"),
        ({"samples": [0.0]}, "vertex"),
        ({"scenarios": ("nosuch.toml",)}, "no such scenario"),
    ],
)
def test_bad_input(tmp_path, kwargs, needle):
    args = {"scenarios": (TRIANGLE,), "backends": ("analytic",), "progress": False, **kwargs}
    with pytest.raises(ScenarioError, match=needle):
        run_experiment(tmp_path, **args)


def test_cli_experiment(tmp_path, cache, capsys):
    code = main(
        [
            "experiment",
            "--out",
            str(tmp_path),
            "--scenario",
            str(TRIANGLE),
            "--backend",
            "analytic",
            "--sigma",
            "0",
            "--samples",
            "2",
            "--quiet",
            "--workers",
            "1",
        ]
    )
    out = capsys.readouterr().out
    assert code == 0 and "figure5-triangle" in out and "feasible poses" in out
    assert (tmp_path / "experiment_summary.md").exists()
    assert main(["experiment", "--out", str(tmp_path), "--sigma", "-1", "--quiet"]) == 2
    assert main(["experiment", "--out", str(tmp_path), "--samples", "0", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "sigma" in err and "--samples" in err


def test_default_backends_skip_the_unavailable(tmp_path, cache, monkeypatch, capsys):
    """Without ``backends`` the experiment runs analytic and every available engine of the
    registry; an unavailable one is printed and listed as skipped, with its install hint."""
    from pushpose import registry
    from pushpose.registry import BackendInfo

    hint = "install it with: pip install nosuch"
    infos = [
        BackendInfo("analytic", "x:Y", True, version="1"),
        BackendInfo("nosuch", "x:Y", False, error=f"backend 'nosuch' is unavailable; {hint}"),
    ]
    monkeypatch.setattr(registry, "list_backends", lambda: infos)
    df = run_experiment(
        tmp_path, scenarios=(TRIANGLE,), sigmas_deg=(0.0,), samples=[0.002], progress=False, workers=1
    )
    assert df.attrs["backends"] == ["analytic"] and set(df.backend) == {"analytic"}
    assert hint in df.attrs["skipped"]["nosuch"]
    assert f"skipped-unavailable: nosuch: backend 'nosuch' is unavailable; {hint}" in capsys.readouterr().err
    md = (tmp_path / "experiment_summary.md").read_text()
    assert "Backends: analytic." in md and "Skipped (unavailable here): nosuch" in md
