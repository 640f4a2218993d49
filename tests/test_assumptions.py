"""The assumption-cost study: a model that knows the world senses its own data; one that
keeps the paper's frictionless-finger assumption does not."""

from __future__ import annotations

import pandas as pd
import pytest

from pushpose.studies.assumptions import run_assumption_costs


@pytest.mark.slow  # 55 s in the measured suite (--durations at load ~22)
def test_knowing_the_finger_friction_recovers_poses_the_paper_model_misses(tmp_path, monkeypatch):
    monkeypatch.setenv("PUSHPOSE_CACHE", str(tmp_path / "cache"))
    summary = run_assumption_costs(tmp_path, samples=6, sigmas_deg=(0.0,), progress=False)
    ff = summary[summary["case"] == "finger-friction"].set_index("model")
    assert ff.loc["knows 0.213", "success_ratio"] >= 0.5
    assert ff.loc["assumes 0", "success_ratio"] < ff.loc["knows 0.213", "success_ratio"]
    for name in ("assumptions.csv", "assumptions_summary.csv", "assumptions_summary.md", "assumptions.png"):
        assert (tmp_path / name).stat().st_size > 0
    per_sample = pd.read_csv(tmp_path / "assumptions.csv")
    assert set(per_sample["case"]) == {"finger-friction", "pressure"}
