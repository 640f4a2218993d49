"""Table 1 at small scale: deterministic tests, persisted results, resuming."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from table1_expected import SMALL_COUNTS, SMALL_SEED, check_small_table1

from pushpose.analytic.generators import REASONS
from pushpose.errors import ScenarioError
from pushpose.studies.table1 import (
    CSV_COLUMNS,
    _markdown,
    parse_row,
    rejection_reasons,
    run_table1,
    run_tests,
    summarise,
)


def test_tests_are_deterministic_and_classified():
    a = run_tests("ellipse-polygon", 7, [0, 1, 2])
    b = run_tests("ellipse-polygon", 7, [0, 1, 2])
    for x, y in zip(a, b, strict=True):
        assert x["outcome"] == y["outcome"] and x["s0"] == y["s0"] and x["candidates"] == y["candidates"]
    assert {r["outcome"] for r in a} <= {"success", "ambiguous", "not_found", "numerical"}


def test_table1_persists_results_and_resumes(tmp_path):
    counts = {"ellipse-ellipse": 4, "polygon-friction": 2}
    table = run_table1(tmp_path, seed=3, counts=counts, workers=1, chunk=2, progress=False)
    assert list(table.columns[:5]) == ["type", "tests", "successes", "success_ratio", "time_per_test_s"]
    assert list(pd.read_csv(tmp_path / "table1.csv").columns) == CSV_COLUMNS
    assert (tmp_path / "table1.md").read_text().startswith("# Table 1, reproduced")
    results = tmp_path / "results" / "ellipse-ellipse-seed3.jsonl"
    lines = results.read_text().splitlines()
    assert len(lines) == 4
    # a killed run leaves the lines of the tests that finished, possibly a cut last line
    results.write_text("\n".join(lines[:2]) + '\n{"row": "ellipse-ellipse", "ind')
    again = run_table1(tmp_path, seed=3, counts=counts, workers=1, chunk=2, progress=False)
    done = [json.loads(x) for x in results.read_text().splitlines() if not x.endswith('"ind')]
    assert sorted(r["index"] for r in done) == [0, 1, 2, 3]
    # the two finished tests were kept, not rerun: their records are the first two lines still
    assert [json.loads(x) for x in results.read_text().splitlines()[:2]] == [json.loads(x) for x in lines[:2]]
    pd.testing.assert_frame_equal(
        table.drop(columns=["time_per_test_s"]), again.drop(columns=["time_per_test_s"])
    )


def test_small_seeded_table1_ratios_and_draws():
    """A small seeded Table 1 (every setting's kind of row) within the bounds reasoned in
    tests/table1_expected.py; each test's draws are the used one plus its rejections."""
    results = {
        row: {r["index"]: r for r in run_tests(row, SMALL_SEED, range(n))} for row, n in SMALL_COUNTS.items()
    }
    for recs in results.values():
        for r in recs.values():
            assert r["draws"] == 1 + sum(r["rejected"].values()), r
            assert set(r["rejected"]) <= {
                *REASONS,
                *(f"failed_push:{k}" for k in ("painleve", "numerical", "lost_contact")),
            }
    table = summarise(results, SMALL_COUNTS)
    check_small_table1(table)
    assert list(table["setting"]) == ["paper"] * 4 + ["rtol1e-12", "rtol1e-12-noise0.5deg"]
    # the settings sense the same draws as their type's paper row
    same = table.set_index("type")
    assert same.loc["ellipse-ellipse+rtol1e-12", "draws"] == same.loc["ellipse-ellipse", "draws"]
    assert same.loc["ellipse-polygon+rtol1e-12-noise0.5deg", "draws"] == same.loc["ellipse-polygon", "draws"]
    # polygons are rejected for short edges or starts near a vertex; the report says so
    reasons = rejection_reasons(results, SMALL_COUNTS)
    assert sum(reasons["ellipse-polygon"].values()) == same.loc["ellipse-polygon", "rejected"] > 0
    md = _markdown(table, 1.0, SMALL_SEED, reasons, "abc123", "pushpose table1")
    assert "noise-free" in md and "Commit `abc123`" in md and "1e-3 deg" in md.replace("0.001", "1e-3")
    for key in reasons["ellipse-polygon"]:
        assert f"`{key}`" in md


def test_check_small_table1_rejects_a_wrong_table():
    """The shared check fails on a noise-free row that lost its true pose."""
    results = {"line-ellipse": {r["index"]: r for r in run_tests("line-ellipse", SMALL_SEED, range(2))}}
    table = summarise(results, {"line-ellipse": 2})
    check_small_table1(table)
    bad = table.assign(successes=1, not_found=1)
    with pytest.raises(AssertionError, match="line-ellipse: 1/2 successes"):
        check_small_table1(bad)


@pytest.mark.parametrize(
    "row,needle",
    [
        ("ellipse-circle", "unknown Table 1 row 'ellipse-circle'"),
        ("ellipse-ellipse+noisy", "unknown Table 1 setting 'noisy'"),
        ("line-ellipse+rtol1e-12-noise1deg", "does not apply to 'line-ellipse'"),
    ],
)
def test_unknown_rows_and_settings_are_refused(row, needle):
    with pytest.raises(ScenarioError, match=needle):
        parse_row(row)


def test_noise_free_start_next_to_a_vertex_is_found():
    """Seed 0, ellipse-polygon test 101 (from the committed full run): s0 1.2 mm before the
    last vertex, beyond the last scan point of its edge; noise-free, same model, so the true
    pose is consistent and must be found."""
    (rec,) = run_tests("ellipse-polygon", 0, [101])
    assert rec["outcome"] == "success", rec
