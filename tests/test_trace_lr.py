"""The likelihood-ratio view of trace answers (pushpose.studies.trace_study): the interval
test against closed forms, the miss classification on hand-made rows, Wilks' coverage of
the 99 % test on noisy analytic traces, and the ``ENGINE@RECIPE`` data spec."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest
from conftest import bundled

from pushpose.analytic.batch import push_many
from pushpose.analytic.model import build_model
from pushpose.analytic.table import table_for
from pushpose.analytic.trace import lr_threshold, sense_trace
from pushpose.errors import ScenarioError
from pushpose.studies.trace_study import (
    IdealObserver,
    _lr_summary,
    analytic_trace,
    backend_spec,
    evaluate,
    lr_interval_contains,
    output_times,
)

SPACING = 1e-4


def _quadratic(s, centres, widths):
    """log L (up to a constant) with one quadratic basin per centre: the best of them."""
    return np.max([-0.5 * ((s - c) / w) ** 2 for c, w in zip(centres, widths, strict=True)], axis=0)


def test_interval_is_the_closed_form_half_width():
    """One quadratic basin, log L = -(s - c)^2 / (2 w^2): the 99 % interval is
    c +- w sqrt(chi2_0.99(1)); a start 2 % inside it is in, 2 % outside it is out (the grid
    spacing is 0.08 % of the half-width)."""
    s0 = np.arange(0.0, 1.0, SPACING) + SPACING / 2
    piece = np.zeros(s0.size, dtype=int)
    c, w = 0.4, 0.05
    keep = 2 * (0.0 - _quadratic(s0, [c], [w])) <= lr_threshold()
    half = w * math.sqrt(lr_threshold())
    kw = {"perimeter": 1.0, "wrap": False, "edge_bounds": [(0.0, 1.0)]}
    for side in (-1, 1):
        assert lr_interval_contains(s0, piece, keep, [c + side * 0.98 * half], [c], **kw)
        assert not lr_interval_contains(s0, piece, keep, [c + side * 1.02 * half], [c], **kw)
    # a candidate point anywhere in the basin gives the same interval
    assert lr_interval_contains(s0, piece, keep, [c - 0.98 * half], [c + 0.9 * half], **kw)


def test_interval_stops_at_a_rejected_dip_and_at_the_piece():
    """Two basins of equal height with a rejected dip between them: a truth in basin B is
    not in the interval of a candidate in basin A (the class 'not rejected, outside every
    candidate's interval'), and is with both candidates. A piece (polygon edge) ends an
    interval even where the next piece is kept."""
    s0 = np.arange(0.0, 1.0, SPACING) + SPACING / 2
    piece = np.zeros(s0.size, dtype=int)
    keep = 2 * (0.0 - _quadratic(s0, [0.3, 0.6], [0.02, 0.02])) <= lr_threshold()
    assert not keep[np.argmin(np.abs(s0 - 0.45))]
    kw = {"perimeter": 1.0, "wrap": False, "edge_bounds": [(0.0, 1.0)]}
    assert not lr_interval_contains(s0, piece, keep, [0.61], [0.3], **kw)
    assert lr_interval_contains(s0, piece, keep, [0.61], [0.3, 0.6], **kw)
    # the interval ends at the first rejected grid start on each side of the candidate
    i = int(np.flatnonzero(~keep & (s0 > 0.3))[0])
    assert lr_interval_contains(s0, piece, keep, [s0[i] - 0.01 * SPACING], [0.3], **kw)
    assert not lr_interval_contains(s0, piece, keep, [s0[i] + 0.01 * SPACING], [0.3], **kw)
    # two pieces, everything kept: the interval is the candidate's piece
    piece2 = (s0 > 0.5).astype(int)
    allk = np.ones(s0.size, dtype=bool)
    kw2 = {"perimeter": 1.0, "wrap": False, "edge_bounds": [(0.0, 0.5), (0.5, 1.0)]}
    assert lr_interval_contains(s0, piece2, allk, [0.49], [0.1], **kw2)
    assert not lr_interval_contains(s0, piece2, allk, [0.51], [0.1], **kw2)


def test_interval_narrower_than_the_grid():
    """A basin far narrower than the grid spacing (sigma = 0.1 deg gives s0_std of ~10 um
    against the 0.1 mm grid): no grid start is kept, and the interval is the cell between
    the two rejected grid starts around the candidate, not empty."""
    s0 = np.arange(0.0, 1.0, SPACING) + SPACING / 2
    piece = np.zeros(s0.size, dtype=int)
    c = s0[4000] + 0.4 * SPACING
    keep = 2 * (0.0 - _quadratic(s0, [c], [0.01 * SPACING])) <= lr_threshold()
    assert not keep.any()
    kw = {"perimeter": 1.0, "wrap": False, "edge_bounds": [(0.0, 1.0)]}
    assert lr_interval_contains(s0, piece, keep, [c + 0.3 * SPACING], [c], **kw)
    assert not lr_interval_contains(s0, piece, keep, [c + 2 * SPACING], [c], **kw)
    assert not lr_interval_contains(s0, piece, keep, [c - 2 * SPACING], [c], **kw)


def test_interval_wraps_round_a_closed_boundary():
    """A periodic grid (an ellipse): a basin across the seam contains starts on both sides
    of it, and not the far side of the boundary."""
    s0 = np.arange(0.0, 1.0, SPACING)
    piece = np.zeros(s0.size, dtype=int)
    d = (s0 + 0.5) % 1.0 - 0.5  # distance from the seam at 0
    keep = 2 * (0.5 * (d / 0.02) ** 2) <= lr_threshold()
    kw = {"perimeter": 1.0, "wrap": True}
    assert lr_interval_contains(s0, piece, keep, [0.97], [0.01], **kw)
    assert lr_interval_contains(s0, piece, keep, [0.03], [0.99], **kw)
    assert not lr_interval_contains(s0, piece, keep, [0.5], [0.01], **kw)
    assert lr_interval_contains(s0, piece, np.ones(s0.size, dtype=bool), [0.5], [0.01], **kw)


def test_miss_classification_counts_hand_made_rows():
    """Five ambiguous answers and one unique one, classified by hand: one found within
    1 mm, two strict misses inside an interval, one outside every interval yet not
    rejected, one rejected."""
    rows = [
        # outcome, true_found, in_interval, rejected
        ("ambiguous", True, True, False),
        ("ambiguous", False, True, False),
        ("ambiguous", False, True, False),
        ("ambiguous", False, False, False),
        ("ambiguous", False, False, True),
        ("success", True, True, False),
    ]
    g = pd.DataFrame(
        rows, columns=["trace_outcome", "trace_true_found", "trace_truth_in_interval", "trace_truth_rejected"]
    )
    g["truth_ll"] = 0.0
    g["trace_ll"] = [0.0, 0.0, 0.0, -1.0, 0.0, 0.0]
    out = _lr_summary(g, "trace", g["trace_outcome"] == "ambiguous")
    assert out["ambiguous_misses"] == 4
    assert out["misses_in_interval"] == 2
    assert out["misses_not_rejected_outside"] == 1
    assert out["misses_rejected"] == 1
    assert out["ambiguous_true_in_lr"] == pytest.approx(3 / 5)
    assert out["ambiguous_true_found_or_in_lr"] == pytest.approx(3 / 5)
    assert out["truth_not_rejected"] == pytest.approx(5 / 6)
    assert out["search_misses"] == 1


@pytest.fixture(scope="module")
def triangle(shared_tables):
    """The Figure 5 triangle pushed for its full 1 s (100 readings), table in the session's
    shared cache (conftest.py)."""
    mp = pytest.MonkeyPatch()
    mp.setenv("PUSHPOSE_CACHE", str(shared_tables))
    sc = dataclasses.replace(bundled("figure5-triangle"), sweep=None)
    model = build_model(sc)
    yield sc, model, table_for(model), output_times(sc)
    mp.undo()


def test_wilks_coverage_of_the_99_percent_test(triangle):
    """Wilks, one parameter: 2 (log L(candidate) - log L(truth)) against the candidate in
    the truth's own basin (the one nearest the truth) exceeds chi2_0.99(1) on about 1 % of
    noisy traces: 40 starts x 5 draws at sigma = 1 deg, at most 6 of 200
    (binomial(200, 0.01): P(X >= 7) = 0.5 %; measured 4). Against the best of several
    basins the statistic is a maximum over them and rejects more often (measured 6 of 200,
    the two extra ones ambiguous answers); it is printed, not bounded here. The answer's
    log-likelihood is never below the truth's by more than 0.5 (the global search)."""
    sc, model, table, times = triangle
    sweep = [v for v, _ in bundled("figure5-triangle").samples()]
    starts = [sweep[i] for i in np.round(np.linspace(0, len(sweep) - 1, 40)).astype(int)]
    traces = analytic_trace(model, starts, times)
    rng = np.random.default_rng(11)
    sig = math.radians(1.0)
    own = against_best = n = 0
    for _ in range(5):
        for s0, tr in zip(starts, traces, strict=True):
            if tr.status != "ok":
                continue
            u = tr.u + rng.normal(0, 1.0, tr.u.shape)
            res = sense_trace(sc, tr.t, u, sigma=1.0, table=table)
            assert res.candidates
            ut = push_many(model, np.array([s0]), np.concatenate([[0.0], tr.t])).u[0, 1:]
            truth_ll = -0.5 * float(np.sum((ut - np.radians(u)) ** 2)) / sig**2 - len(u) * math.log(
                sig * math.sqrt(2 * math.pi)
            )
            best = res.candidates[0].log_likelihood
            near = min(res.candidates, key=lambda c: abs(c.s0 - s0))
            assert best >= truth_ll - 0.5, (s0, best, truth_ll)
            own += 2 * (near.log_likelihood - truth_ll) > lr_threshold()
            against_best += 2 * (best - truth_ll) > lr_threshold()
            n += 1
    print(f"wilks: truth rejected on {own} of {n} (own basin), {against_best} (against the best)")
    assert n >= 190
    assert own <= 6
    assert against_best >= own


def test_an_ambiguous_miss_is_inside_a_candidates_interval(triangle):
    """A measured case (start 0.247667 m, sigma = 1 deg, the study's draw): ambiguous, no
    candidate within 1 mm of the truth, the truth not rejected and inside a candidate's
    99 % interval on the ideal observer's grid; the study row says so."""
    sc, model, table, times = triangle
    s0 = [v for v, _ in bundled("figure5-triangle").samples()][44]
    assert s0 == pytest.approx(0.247667, abs=1e-6)
    ideal = IdealObserver(model, times)
    (tr,) = analytic_trace(model, [s0], times)
    row = evaluate(sc, model, table, ideal, s0, tr, 1.0, 0, "analytic")
    assert row["trace_outcome"] == "ambiguous" and not row["trace_true_found"]
    assert row["trace_nearest_m"] > 1e-3
    assert not row["trace_truth_rejected"] and row["trace_truth_in_interval"]
    assert row["ideal_outcome"] == "ambiguous" and row["ideal_truth_in_interval"]
    assert row["truth_ll"] <= row["trace_ll"] + 0.5


def test_backend_spec_reads_scorecard_recipes():
    """``ENGINE@RECIPE`` is the engine's scorecard recipe; an unknown one names the known."""
    from pushpose.registry import get_backend

    assert backend_spec("pymunk") == ("pymunk", {})
    name, settings = backend_spec("pymunk@best")
    table = {r[0]: r[2] for r in get_backend("pymunk").scorecard_recipes}
    assert name == "pymunk" and settings == table["best"]
    with pytest.raises(ScenarioError, match="unknown recipe 'nope' of 'pymunk' \\(known: default, best"):
        backend_spec("pymunk@nope")
