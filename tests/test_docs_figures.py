"""``make docs-figures``: generated blocks come from results files, bad markers are refused."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import docs_figures


@pytest.fixture
def root(tmp_path, monkeypatch):
    monkeypatch.setattr(docs_figures, "ROOT", tmp_path)
    (tmp_path / "reports" / "table1").mkdir(parents=True)
    row = {
        "type": "ellipse-ellipse",
        "setting": "paper",
        "tests": 10,
        "draws": 25,
        "rejected": 15,
        "successes": 9,
        "success_ratio": 0.9,
        "ambiguous": 1,
        "not_found": 0,
        "numerical": 0,
        "paper_success_ratio": 0.978,
    }
    summary = {"seed": 0, "commit": "abc", "command": "pushpose table1", "wall_s": 12.0, "rows": [row]}
    (tmp_path / "reports" / "table1" / "table1.json").write_text(json.dumps(summary))
    return tmp_path


def test_blocks_are_rendered_from_the_results_file_and_checked(root):
    md = root / "doc.md"
    md.write_text("intro\n<!-- figures:begin table1 -->\nstale 42 %\n<!-- figures:end table1 -->\nend\n")
    assert docs_figures.main(["--check", str(md)]) == 1  # stale, nothing written
    assert "stale 42 %" in md.read_text()
    assert docs_figures.main([str(md)]) == 0
    text = md.read_text()
    assert "stale" not in text and "| ellipse-ellipse | paper | 10 | 25 | 15 | 9 | 90.0 % |" in text
    assert text.startswith("intro\n") and text.endswith("<!-- figures:end table1 -->\nend\n")
    assert "commit `abc`" in text
    assert docs_figures.main(["--check", str(md)]) == 0  # now current


@pytest.mark.parametrize(
    "body,needle",
    [
        ("<!-- figures:begin nosuch -->\n<!-- figures:end nosuch -->\n", "unknown figures block 'nosuch'"),
        ("<!-- figures:begin table1 -->\nno end\n", "has no '<!-- figures:end table1 -->' line"),
        (
            "<!-- figures:begin bench -->\n<!-- figures:end bench -->\n",
            "reports/bench/results.json: results file missing",
        ),
    ],
)
def test_bad_blocks_are_one_line_errors(root, body, needle, capsys):
    md = root / "doc.md"
    md.write_text(body)
    assert docs_figures.main([str(md)]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1
    assert md.read_text() == body  # nothing half-written
