"""Finger friction estimated jointly with s0 (``--estimate contact.mu``) against oracles:
traces from the analytic model at a known contact.mu, the noise-free exact zero, the
global maximum's likelihood against the true (s0, mu_c)'s, and the calibration of
``contact.mu_std`` over noisy traces.

The set-up: the hexagon pushed 0.6 s (60 readings) with a finger friction of 0.1, estimated
over [0.05, 0.15] (6 table nodes). Where the finger sticks for the whole push the trace
does not depend on mu_c above the sticking threshold: the likelihood is flat there, and the
reported uncertainty is infinite (JSON null). Those answers are counted, not judged, by
the calibration.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import bundled

from pushpose.analytic.batch import push_many
from pushpose.analytic.model import build_model
from pushpose.analytic.trace import param_tables, sense_trace_joint
from pushpose.studies.trace_study import analytic_trace, is_right, output_times, with_duration

MU_C = 0.1
LO, HI = 0.05, 0.15
SIGMA = 0.5  # deg
DURATION = 0.6


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("PUSHPOSE_CACHE", str(tmp_path_factory.mktemp("tables")))
    sc = with_duration(bundled("hexagon"), DURATION)
    tables = param_tables(sc, "contact.mu", LO, HI)
    truth_sc = sc.replace_value("contact.mu", MU_C)
    model = build_model(truth_sc)
    yield sc, truth_sc, model, tables, output_times(sc)
    mp.undo()


def _starts(model, n, seed):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        s = float(rng.uniform(0, model.shape.perimeter))
        if np.min(np.abs(model.shape.S - s)) > 3e-3:
            out.append(s)
    return out


def _pose(truth_sc, s0):
    x, y, th = build_model(truth_sc, s0=s0).pose0
    return (float(x), float(y), math.degrees(th))


def test_noise_free_trace_gives_the_true_finger_friction(setup):
    """The true (s0, mu_c) is an exact zero of the residual: the best fit reaches it, and
    where mu_c is identifiable (finite std) the estimate is the true 0.1."""
    sc, truth_sc, model, tables, times = setup
    starts = _starts(model, 6, seed=21)
    finite = 0
    for s0, tr in zip(starts, analytic_trace(model, starts, times), strict=True):
        res = sense_trace_joint(sc, tr.t, tr.u, sigma=0.05, estimate=[f"contact.mu={LO}:{HI}"], tables=tables)
        assert res.status != "none"
        best = res.candidates[0]
        assert best.residual < 1e-3, (s0, best)
        assert is_right((best.x, best.y, best.theta), _pose(truth_sc, s0), model.shape.symmetry_order())
        if best.extra["contact.mu_std"] < math.inf:
            finite += 1
            assert best.extra["contact.mu"] == pytest.approx(MU_C, abs=2e-3)
    assert finite >= 3  # the oracle is exercised: the finger slides on some of these starts


def test_contact_mu_uncertainty_is_calibrated(setup):
    """40 starts, one noise draw each (sigma = 0.5 deg). Every answer's likelihood reaches
    the true (s0, mu_c)'s (global search); over the unique answers with a finite
    contact.mu_std the truth is within 2 std in at least 85 % (95 % expected; with about 30
    answers 85 % is 2.5 binomial standard deviations below) and the median |error| / std is
    0.674 (a Gaussian's) within [0.36, 0.98] (2.5 standard errors of a median of 30). A
    std twice too small or too large fails the second."""
    sc, truth_sc, model, tables, times = setup
    sym = model.shape.symmetry_order()
    wrong = 0
    starts = _starts(model, 40, seed=22)
    rng = np.random.default_rng(23)
    sig = math.radians(SIGMA)
    z, infinite, unique = [], 0, 0
    for s0, tr in zip(starts, analytic_trace(model, starts, times), strict=True):
        u = tr.u + rng.normal(0, SIGMA, tr.u.shape)
        res = sense_trace_joint(sc, tr.t, u, sigma=SIGMA, estimate=[f"contact.mu={LO}:{HI}"], tables=tables)
        assert res.status != "none"
        ut = push_many(model, np.array([s0]), np.concatenate([[0.0], tr.t])).u[0, 1:]
        ll_truth = -0.5 * float(np.sum((ut - np.radians(u)) ** 2)) / sig**2 - len(u) * math.log(
            sig * math.sqrt(2 * math.pi)
        )
        best = res.candidates[0]
        assert best.log_likelihood >= ll_truth - 0.5, (s0, best)
        if res.status == "unique":
            unique += 1
            wrong += not is_right((best.x, best.y, best.theta), _pose(truth_sc, s0), sym)
            std = best.extra["contact.mu_std"]
            if std < math.inf:
                z.append((best.extra["contact.mu"] - MU_C) / std)
            else:
                infinite += 1
    z = np.abs(np.array(z))
    print(
        f"contact.mu: {unique} unique ({wrong} not the true pose), {len(z)} finite std, {infinite} flat;",
        end=" ",
    )
    print(f"within 2 std {np.mean(z <= 2):.3f}, median |z| {np.median(z):.3f}")
    assert len(z) >= 20
    assert np.mean(z <= 2) >= 0.85
    assert 0.36 <= float(np.median(z)) <= 0.98
