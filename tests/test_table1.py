"""Table 1 at small scale: deterministic tests, persisted results, resuming."""

from __future__ import annotations

import json

import pandas as pd

from pushpose.studies.table1 import CSV_COLUMNS, run_table1, run_tests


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
