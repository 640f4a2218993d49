"""The convergence study: the default recipes' error falls with N, the naive ones' does not.

A short (0.4 s) Figure 5 triangle push from s0 = 8 cm, N = 16 and 256 requested support
points (12 and 243 realised). Measured (deg, max |du| against the analytic backend):
pymunk implicit 0.49 -> 0.038, MuJoCo feet 0.50 -> 0.035 (ratio about 0.07, 1/N would give
0.05); pymunk pivots 3.2 -> 2.4, MuJoCo spheres 13.8 -> 15.1.
"""

from __future__ import annotations

import dataclasses

import pandas as pd
import pytest

from pushpose.cli import main
from pushpose.errors import BackendError, ScenarioError
from pushpose.scenario import MotionSegment
from pushpose.studies.convergence import figure5_scenario, run_study

N_COARSE, N_FINE = 16, 256


def _short(duration: float = 0.4):
    return dataclasses.replace(figure5_scenario(), motion=(MotionSegment(duration, (0.0, 0.2)),))


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("converge")
    df = run_study(
        out,
        samples=(0.08,),
        n_values=(N_COARSE, N_FINE),
        dt_values=(2e-3, 1e-3),
        scenario=_short(),
        progress=False,
    )
    return out, df


def _err(df: pd.DataFrame, engine: str, recipe: str, n: int) -> float:
    row = df[(df["engine"] == engine) & (df["recipe"] == recipe) & (df["sweep"] == "N")]
    row = row[row["support_points_requested"] == n]
    assert len(row) == 1 and row["status"].iloc[0] == "ok", row
    return float(row["u_max_deg"].iloc[0])


def test_files_written(study):
    out, df = study
    csv = pd.read_csv(out / "convergence.csv")
    assert len(csv) == len(df) == 4 * (2 + 2)  # 4 recipes, 2 N and 2 dt values, 1 sample
    assert set(csv["recipe"]) == {"implicit", "pivots", "feet", "spheres"}
    assert (csv["status"] == "ok").all()
    assert (csv["wall_time_s"] > 0).all()
    md = (out / "convergence.md").read_text(encoding="utf-8")
    assert "## Error against the number of support points" in md
    assert "## Error against the time step" in md
    assert md.count("| pymunk | pivots (naive) |") == 4
    assert (out / "convergence.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob(".*.tmp"))


def test_realised_points_and_base_configuration(study):
    _, df = study
    n = df[df["sweep"] == "N"].groupby("support_points_requested")["support_points"].unique()
    assert list(n[N_COARSE]) == [12] and list(n[N_FINE]) == [243]
    # the dt sweep runs at each recipe's base N: the engine default, 256 for pymunk pivots
    base = df[df["sweep"] == "dt"].groupby(["engine", "recipe"])["support_points_requested"].unique()
    assert {k: list(v) for k, v in base.items()} == {
        ("mujoco", "feet"): [256],
        ("mujoco", "spheres"): [256],
        ("pymunk", "implicit"): [1024],
        ("pymunk", "pivots"): [256],
    }
    # each dt divides the 10 ms output interval, so it is the step taken
    assert df["dt_effective_s"].to_numpy() == pytest.approx(df["dt_s"].to_numpy(), rel=1e-9)


@pytest.mark.parametrize("engine,recipe", [("pymunk", "implicit"), ("mujoco", "feet")])
def test_default_recipe_converges_in_n(study, engine, recipe):
    _, df = study
    coarse, fine = _err(df, engine, recipe, N_COARSE), _err(df, engine, recipe, N_FINE)
    assert coarse > 0.2  # 12 points are visibly too few
    assert fine < 0.25 * coarse  # measured 0.07; about 1/N
    assert fine < 0.1


@pytest.mark.parametrize("engine,recipe,floor", [("pymunk", "pivots", 1.0), ("mujoco", "spheres", 5.0)])
def test_naive_recipe_does_not_converge(study, engine, recipe, floor):
    _, df = study
    coarse, fine = _err(df, engine, recipe, N_COARSE), _err(df, engine, recipe, N_FINE)
    default = {"pymunk": "implicit", "mujoco": "feet"}[engine]
    assert fine > floor
    assert fine > 0.5 * coarse  # 16x the points removes at most half of the error
    assert fine > 20 * _err(df, engine, default, N_FINE)


def test_time_step_error_is_below_quadrature_error(study):
    # at base N, halving dt changes the default recipes' u by far less than their
    # analytic error, which is the support quadrature's
    _, df = study
    dt = df[(df["sweep"] == "dt") & df["default_recipe"]]
    coarse = dt[dt["dt_s"] == 2e-3]
    assert coarse["u_self_deg"].notna().all()
    assert (coarse["u_self_deg"] < 0.01).all()
    assert dt.loc[dt["dt_s"] == 1e-3, "self_reference"].all()
    assert (dt["u_max_deg"] < 0.1).all()


def test_failure_is_recorded_not_raised(tmp_path, monkeypatch):
    from pushpose.registry import get_backend

    cls = get_backend("pymunk")
    original = cls._simulate

    def flaky(self, scenario, settings):
        if settings["dt"] == 2e-3:
            raise BackendError("went unstable on purpose", kind="unstable", t=0.05)
        return original(self, scenario, settings)

    monkeypatch.setattr(cls, "_simulate", flaky)
    df = run_study(
        tmp_path,
        engines=("pymunk",),
        recipes=("implicit",),
        samples=(0.08,),
        n_values=(16,),
        dt_values=(2e-3,),
        scenario=_short(0.1),
        progress=False,
    )
    bad = df[df["dt_s"] == 2e-3]
    assert list(bad["status"]) == ["failed"]
    assert bad["failure"].iloc[0].startswith("unstable at t = 0.05 s")
    assert df.loc[df["dt_s"] != 2e-3, "status"].eq("ok").all()
    assert "1/1: unstable" in (tmp_path / "convergence.md").read_text(encoding="utf-8")


def test_settings_the_backend_refuses_are_rows_not_a_crash(tmp_path):
    # 200 asked Bullet feet of its default 1 g (175 on the triangle) would outweigh the
    # 0.1 kg object: the backend refuses to build them, and the study records that row
    pytest.importorskip("pybullet")
    df = run_study(
        tmp_path,
        engines=("bullet",),
        recipes=("feet",),
        samples=(0.08,),
        n_values=(200,),
        dt_values=(2e-3,),
        scenario=_short(0.1),
        progress=False,
    )
    refused = df[df["sweep"] == "N"]
    assert list(refused["status"]) == ["unsupported"]
    assert refused["failure"].iloc[0].startswith("not built: backends.bullet.foot_mass: the 175 feet")
    assert df.loc[df["sweep"] == "dt", "status"].eq("ok").all()
    assert "1/1: not built: backends.bullet.foot_mass" in (tmp_path / "convergence.md").read_text(
        encoding="utf-8"
    )


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"engines": ("analytic",)}, "no convergence recipes"),
        ({"recipes": ("nope",)}, "unknown recipe"),
        ({"n_values": (0,)}, "whole numbers"),
        ({"dt_values": (-1e-3,)}, "positive"),
        ({"samples": ()}, "no samples"),
    ],
)
def test_bad_arguments(tmp_path, kwargs, match):
    with pytest.raises(ScenarioError, match=match):
        run_study(tmp_path / "out", progress=False, **kwargs)
    assert not (tmp_path / "out").exists()


def test_cli_bad_input_exits_2(tmp_path, capsys):
    assert main(["converge", "--out", str(tmp_path), "--engine", "analytic"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("pushpose: error:") and "no convergence recipes" in err and "\n" not in err
    assert main(["converge", "--out", str(tmp_path), "--recipe", "nope"]) == 2
    assert main(["converge"]) == 2
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["converge", "--out", str(blocker / "sub"), "--quiet", "--quick"]) == 2


def test_cli_quick(tmp_path, capsys):
    out = tmp_path / "conv"
    code = main(
        ["converge", "--out", str(out), "--engine", "pymunk", "--recipe", "implicit", "--quick", "--quiet"]
    )
    assert code == 0
    captured = capsys.readouterr()
    assert "| pymunk | implicit |" in captured.out
    assert "convergence study:" in captured.err
    df = pd.read_csv(out / "convergence.csv")
    assert set(df["support_points_requested"][df["sweep"] == "N"]) == {16, 64, 256}
    assert (out / "convergence.png").exists()
