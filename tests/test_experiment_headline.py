"""The experiment's headline ratio counts every sample: a push without data is no success."""

from __future__ import annotations

import pandas as pd
import pytest

from pushpose.studies.experiment import summarize


def test_success_is_over_all_samples_with_no_data_counted_beside_it():
    # 10 samples: 6 successes, 4 without data (an engine that loses the hard ones)
    outcomes = ["success"] * 6 + ["no_data"] * 4
    df = pd.DataFrame(
        {
            "scenario": "s",
            "backend": "pymunk",
            "sigma_deg": 0.0,
            "outcome": outcomes,
            "true_found": [True] * 6 + [False] * 4,
            "best_position_error_m": [1e-4] * 6 + [float("nan")] * 4,
            "best_theta_error_deg": [0.1] * 6 + [float("nan")] * 4,
        }
    )
    row = summarize(df).iloc[0]
    assert row["samples"] == 10 and row["no_data"] == 4 and row["with_data"] == 6
    assert row["success_ratio"] == pytest.approx(0.6)
    assert row["success_ratio_with_data"] == pytest.approx(1.0)
    assert row["loose_success_ratio"] == pytest.approx(0.6)
