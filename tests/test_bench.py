"""The bench's registry: every sample is kept, and a wrong answer fails the case."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import bench


def test_every_sample_is_kept_and_the_iqr_needs_four():
    calls = []

    def setup():
        return (lambda: calls.append(1) or len(calls)), (lambda r: f"call {r}")

    out = bench.run_case(bench.Case("x", setup, runs=5, warmup=2))
    assert len(calls) == 7 and out["runs"] == 5 and len(out["samples_s"]) == 5
    assert out["iqr_s"] is not None and out["check"] == "call 7"
    assert bench.stats([1.0, 2.0, 3.0])["iqr_s"] is None  # three samples have no quartiles


def test_a_wrong_answer_fails_the_case():
    def setup():
        def check(r):
            if r != 4:
                raise bench.CheckFailed(f"got {r}")
            return "ok"

        return (lambda: 5), check

    with pytest.raises(bench.CheckFailed, match="got 5"):
        bench.run_case(bench.Case("y", setup, runs=3))


def test_registered_cases_check_their_answers():
    """The sensing check refuses an answer that is not the true start."""
    import dataclasses

    from pushpose.analytic.sensing import Candidate, SenseResult

    sc = bench.triangle()
    check = bench._sense_check(sc, "sense_direct")
    right = SenseResult("unique", (Candidate(sc.start.s0, 0.0, 0.0, 0.0, (0.0,)),))
    assert "unique s0" in check(right)
    wrong = dataclasses.replace(right, candidates=(Candidate(sc.start.s0 + 0.01, 0.0, 0.0, 0.0, (0.0,)),))
    with pytest.raises(bench.CheckFailed, match="sense_direct: unique"):
        check(wrong)
    with pytest.raises(bench.CheckFailed, match="ambiguous"):
        check(dataclasses.replace(right, status="ambiguous"))
    assert {"table1_small", "sense_direct", "push_analytic", "friction_polygon_eval"} <= set(bench.CASES)


def test_unknown_case_is_refused(capsys):
    assert bench.main(["--only", "nosuch", "--out", "/nonexistent"]) == 2
    assert "unknown case(s) nosuch" in capsys.readouterr().err
