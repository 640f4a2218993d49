"""Pose from the whole tactile trace (pushpose.analytic.trace) against its oracles: the
exact zero of the residual on a noise-free trace, the ideal observer (the exact likelihood
on a dense s0 grid, direct pushes only), the calibration of s0_std, and input checks."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from conftest import bundled

from pushpose.analytic.model import build_model
from pushpose.analytic.table import table_for
from pushpose.analytic.trace import (
    grid_optima,
    read_trace_csv,
    sense_trace,
    sense_trace_joint,
    table_lookup,
)
from pushpose.cli import main
from pushpose.errors import ScenarioError
from pushpose.studies.trace_study import IdealObserver, analytic_trace, is_right, output_times

DURATION = 0.6


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    """The Figure 5 triangle pushed for 0.6 s (60 readings), its table in a private cache."""
    cache = tmp_path_factory.mktemp("tables")
    mp = pytest.MonkeyPatch()
    mp.setenv("PUSHPOSE_CACHE", str(cache))
    tri = bundled("figure5-triangle")
    sc = dataclasses.replace(tri, motion=[dataclasses.replace(tri.motion[0], duration=DURATION)], sweep=None)
    model = build_model(sc)
    table = table_for(model)
    times = output_times(sc)
    yield sc, model, table, times
    mp.undo()


def _truth(model, s0):
    x, y, th = build_model(model.scenario, s0=s0).pose0
    return (float(x), float(y), math.degrees(th))


def _starts(model, n, seed):
    """n starts at least 3 mm from every vertex."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        s = float(rng.uniform(0, model.shape.perimeter))
        if np.min(np.abs(model.shape.S - s)) > 3e-3:
            out.append(s)
    return out


def test_vectorised_lookup_is_the_tables_lookup(setup):
    table = setup[2]
    q = np.sort(np.random.default_rng(1).uniform(0.001, DURATION, 37))
    mine, theirs = table_lookup(table, q), table.lookup(q)
    both = np.isfinite(theirs)
    # where the table's stencil is defined the two are one formula: equal to rounding
    np.testing.assert_allclose(mine[both], theirs[both], rtol=0, atol=1e-13)


@pytest.mark.parametrize("wrap", [False, True])
def test_grid_optima_match_the_definition(wrap):
    rng = np.random.default_rng(3)
    v = rng.normal(size=60)
    v[[5, 17]] = -np.inf
    piece = np.repeat([0, 1, 2], 20) if not wrap else np.zeros(60, dtype=int)
    got = set(grid_optima(v, piece, wrap=wrap).tolist())
    want = set()
    for i in range(60):
        if not np.isfinite(v[i]):
            continue
        nb = []
        for j in (i - 1, i + 1):
            if wrap:
                nb.append(v[j % 60])
            elif 0 <= j < 60 and piece[j] == piece[i]:
                nb.append(v[j])
        if all(v[i] > w for w in nb):
            want.add(i)
    assert got == want


def test_noise_free_trace_gives_the_true_start(setup):
    sc, model, table, times = setup
    starts = _starts(model, 6, seed=4)
    for s0, tr in zip(starts, analytic_trace(model, starts, times), strict=True):
        res = sense_trace(sc, tr.t, tr.u, sigma=0.1, table=table)
        assert res.status != "none"
        best = res.candidates[0]
        # the true start is an exact zero of the residual: the best fit must reach it
        assert best.residual < 1e-4, (s0, best)
        assert any(is_right((c.x, c.y, c.theta), _truth(model, s0), 1) for c in res.candidates)
        assert res.chi2 < 1e-3


def test_trace_sensing_agrees_with_the_ideal_observer(setup):
    """On noisy traces (sigma = 1 deg) the statuses and best poses agree with the exact
    likelihood on a 0.1 mm grid of direct pushes, except where the two likelihood-ratio
    statistics straddle the threshold (counted, at most one in ten measured)."""
    sc, model, table, times = setup
    ideal = IdealObserver(model, times)
    starts = _starts(model, 20, seed=5)
    rng = np.random.default_rng(6)
    agree = 0
    for s0, tr in zip(starts, analytic_trace(model, starts, times), strict=True):
        u = tr.u + rng.normal(0, 1.0, tr.u.shape)
        res = sense_trace(sc, tr.t, u, sigma=1.0, table=table)
        obs = ideal.observe(u, 1.0)
        truth = _truth(model, s0)
        best = res.candidates[0] if res.candidates else None
        ok_mine = res.status == "unique" and is_right((best.x, best.y, best.theta), truth, 1)
        ok_ideal = obs["status"] == "unique" and is_right(obs["candidates"][0], truth, 1)
        agree += ok_mine == ok_ideal
        # never confidently wrong where the ideal observer is confidently right
        if ok_ideal:
            assert res.status != "unique" or ok_mine
    assert agree >= 18


def test_calibration_of_s0_std(tmp_path_factory, monkeypatch):
    """95 % +- 3 % of unique answers hold the true s0 within 2 s0_std (sigma = 1 deg, the
    hexagon pushed for 0.6 s, 60 starts x 4 noise draws)."""
    from pushpose.studies.trace_study import _s0_error

    monkeypatch.setenv("PUSHPOSE_CACHE", str(tmp_path_factory.mktemp("hex")))
    hexa = bundled("hexagon")
    sc = dataclasses.replace(
        hexa, motion=[dataclasses.replace(hexa.motion[0], duration=DURATION)], sweep=None
    )
    model = build_model(sc)
    table = table_for(model)
    times = output_times(sc)
    starts = _starts(model, 60, seed=7)
    rng = np.random.default_rng(8)
    z = []
    traces = analytic_trace(model, starts, times)
    for _ in range(4):
        for s0, tr in zip(starts, traces, strict=True):
            if tr.status != "ok":
                continue
            u = tr.u + rng.normal(0, 1.0, tr.u.shape)
            res = sense_trace(sc, tr.t, u, sigma=1.0, table=table)
            if res.status == "unique":
                c = res.candidates[0]
                err = _s0_error(c.s0, s0, model, None, None, model.shape.symmetry_order())
                z.append(err / c.s0_std)
    z = np.abs(np.array(z))
    inside = float(np.mean(z <= 2))
    print(f"calibration: {len(z)} unique answers, {100 * inside:.1f} % within 2 s0_std")
    assert len(z) >= 180
    assert 0.92 <= inside <= 0.98, (len(z), inside)


def test_contact_lost_partway_is_used_up_to_the_loss(tmp_path, monkeypatch):
    """The finger brakes harder than friction stops the object (6 m/s^2 after 0.3 s): every
    push loses contact at about 0.31 s. The trace up to the loss senses the start."""
    from pushpose.scenario import MotionSegment

    monkeypatch.setenv("PUSHPOSE_CACHE", str(tmp_path))
    tri = bundled("figure5-triangle")
    motion = [MotionSegment(0.3, (0.0, 0.3)), MotionSegment(0.2, (0.0, -6.0))]
    sc = dataclasses.replace(tri, motion=motion, sweep=None)
    model = build_model(sc)
    table = table_for(model)
    times = output_times(sc)
    starts = _starts(model, 4, seed=11)
    for s0, tr in zip(starts, analytic_trace(model, starts, times), strict=True):
        assert 0.3 <= tr.lost_t < 0.5 and tr.t[-1] < tr.lost_t  # lost partway
        res = sense_trace(sc, tr.t, tr.u, sigma=0.1, table=table)
        assert res.status != "none" and res.readings == len(tr.t)
        assert any(is_right((c.x, c.y, c.theta), _truth(model, s0), 1) for c in res.candidates)


def test_a_trace_no_start_explains_is_none(setup):
    sc, model, table, times = setup
    (tr,) = analytic_trace(model, [0.05], times)
    res = sense_trace(sc, tr.t, tr.u + 10.0, sigma=0.5, table=table)
    assert res.status == "none" and res.chi2 > res.chi2_limit


def test_joint_support_friction(setup):
    sc, _, _, times = setup
    mu = 0.33
    m = build_model(sc.replace_value("plane.mu", mu))
    (tr,) = analytic_trace(m, [0.05], times)
    res = sense_trace_joint(sc, tr.t, tr.u, sigma=0.05, estimate=["mu=0.30:0.36"])
    assert res.status != "none"
    best = res.candidates[0]
    # noise-free: the true (s0, mu) is an exact zero of the residual
    assert best.extra["mu"] == pytest.approx(mu, abs=2e-3) and best.residual < 1e-3
    assert 0 < best.extra["mu_std"] < math.inf and best.s0 == pytest.approx(0.05, abs=2e-4)


def _write(tmp_path, text):
    p = tmp_path / "trace.csv"
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "text,needle",
    [
        ("t,v\n0.1,80\n", "missing column 'u'"),
        ("t,u\n0.2,80\n0.1,81\n", "do not increase"),
        ("t,u\n0.1,80\n0.1,81\n", "do not increase"),
        ("t,u\n-0.1,80\n", "outside the push"),
        ("t,u\n0.1,nan\n", "row 2: an empty or NaN value is not a finite number"),
        ("t,u\n0.1,\n", "row 2: an empty or NaN value is not a finite number"),
        ("t,u\n0.1,inf\n", "row 2: inf is not a finite number"),
        ("t,u\n0.1,abc\n", "row 2: 'abc' is not a finite number"),
        ("t,u\n", "no readings"),
    ],
)
@pytest.mark.parametrize("estimate", [[], ["--estimate", "mu"]], ids=["s0", "s0-mu"])
def test_bad_trace_files(tmp_path, capsys, text, needle, estimate):
    """One line, exit 2, naming the trace file (not the scenario) and the column."""
    p = _write(tmp_path, text)
    code = main(["sense", str(bundled("figure5-triangle").source), "--trace", str(p), "--json", *estimate])
    err = capsys.readouterr().err
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1
    assert err.startswith(f"pushpose: error: {p}: ") and "np.float64" not in err


def test_read_trace_csv_refuses_a_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="no such file"):
        read_trace_csv(tmp_path / "nope.csv")


def test_cli_trace_json(tmp_path, capsys, setup):
    _, model, _, times = setup
    src = bundled("figure5-triangle").source
    toml = tmp_path / "short.toml"
    with open(src, encoding="utf-8") as f:
        text = f.read()
    assert "duration = 1.0" in text
    toml.write_text(text.replace("duration = 1.0", f"duration = {DURATION}"))
    (tr,) = analytic_trace(model, [0.05], times)
    p = _write(
        tmp_path, "t,u\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(tr.t, tr.u, strict=True))
    )
    assert main(["sense", str(toml), "--trace", str(p), "--sigma", "0.2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["status"] in ("unique", "ambiguous")
    c = data["candidates"][0]
    assert {"s0", "x", "y", "theta", "residual", "s0_std", "log_likelihood"} <= set(c)
    assert c["s0"] == pytest.approx(0.05, abs=1e-4)


def test_experiment_reports_trace_sensing(tmp_path, monkeypatch, shared_tables):
    """``run_experiment`` senses every push's whole trace beside the three contacts, and
    summarises both over all samples (the analytic model's own pushes at sigma = 0)."""
    import pandas as pd

    from pushpose.studies.experiment import run_experiment

    monkeypatch.setenv("PUSHPOSE_CACHE", str(shared_tables))  # the hexagon's table, built once
    out = tmp_path / "exp"
    df = run_experiment(
        out,
        scenarios=(bundled("hexagon").source,),
        backends=("analytic",),
        sigmas_deg=(0.0, 1.0),
        samples=[0.03, 0.12],
        progress=False,
        workers=1,
    )
    assert set(df.trace_outcome) <= {"success", "ambiguous", "wrong", "not_found", "no_data"}
    exact = df[df.sigma_deg == 0.0]
    assert (exact.trace_outcome == "success").all(), exact[["s0", "trace_outcome"]]
    assert (df.trace_readings == 100).all()
    summ = pd.read_csv(out / "experiment_trace_summary.csv")
    assert set(summ.columns) >= {"three_contact_success_all", "trace_success_all"}
    assert (out / "experiment_trace_summary.md").stat().st_size > 0
