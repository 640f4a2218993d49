"""The agreement metrics and the gate's verdicts on constructed metrics and trajectories.

Oracles: the trajectories are built so that the answer is known by counting (rows where
exactly one side is in contact) or by construction (a turn of 360 deg is no rotation).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from pushpose.cli import main
from pushpose.studies.compare import agreement
from pushpose.studies.not_gated import NotGated
from pushpose.studies.regress import check_gate, exempt_mask, summary_lines, write_junit


def _trajectory(n: int = 101, dt: float = 0.01, theta_end: float = 30.0) -> pd.DataFrame:
    t = np.arange(n) * dt
    tau = t / t[-1]
    return pd.DataFrame(
        {
            "t": t,
            "finger_x": 0.0,
            "finger_y": 0.1 * t**2,
            "x": 0.01 * tau,
            "y": 0.1 * t**2 + 0.02,
            "theta": theta_end * tau,
            "u": 90.0 + 20.0 * tau,
            "s": 0.05,
            "contact": np.array(["edge"] * n, dtype=object),
            "normal_force": 0.02,
        }
    )


def test_an_engine_missing_contact_on_many_rows_is_measured():
    ref = _trajectory()
    eng = ref.copy()
    lost = np.zeros(len(eng), bool)
    lost[20:66] = True  # 46 of 101 rows: the example
    eng.loc[lost, "contact"] = "none"
    eng.loc[lost, ["u", "s"]] = np.nan
    a = agreement(ref, eng)
    # on the rows where both are in contact the engine is exact: u_max is 0, the old verdict
    assert a["u_max_deg"] == 0.0
    assert a["contact_mismatch_fraction"] == pytest.approx(46 / 101)
    # the other way round (the engine keeps contact the model loses) counts the same
    assert agreement(eng, ref)["contact_mismatch_fraction"] == pytest.approx(46 / 101)
    assert agreement(ref, ref)["contact_mismatch_fraction"] == 0.0


def test_theta_end_is_compared_modulo_a_turn():
    ref = _trajectory(theta_end=30.0)
    eng = _trajectory(theta_end=30.0 + 360.0 + 0.25)  # one more turn and 0.25 deg: 0.25 deg off
    assert agreement(ref, eng)["theta_end_deg"] == pytest.approx(0.25, abs=1e-9)
    eng = _trajectory(theta_end=30.0 - 719.5)  # two turns back and 0.5 deg more
    assert agreement(ref, eng)["theta_end_deg"] == pytest.approx(0.5, abs=1e-9)
    eng = _trajectory(theta_end=30.0 + 180.0)  # the largest difference there is
    assert agreement(ref, eng)["theta_end_deg"] == pytest.approx(180.0)


def _metrics(rows: list[dict]) -> pd.DataFrame:
    base = {
        "scenario": "s",
        "backend": "pymunk",
        "status": "ok",
        "error": "",
        "sensitive": False,
        "include_sensitive": False,
        "events_change": False,
        "sensitivity_deg_per_mm": 1.0,
        "u_max_deg": 0.1,
        "theta_end_deg": 0.1,
        "position_end_m": 1e-4,
        "contact_mismatch_fraction": 0.0,
        "tolerance_u_max_deg": 0.5,
        "tolerance_theta_end_deg": 0.5,
        "tolerance_position_end_m": 0.002,
        "tolerance_contact_mismatch": 0.02,
    }
    return pd.DataFrame([{**base, "sample": i, **r} for i, r in enumerate(rows)])


def test_the_gate_fails_a_contact_mismatch_beyond_its_bound():
    m = _metrics([{}, {"contact_mismatch_fraction": 46 / 101}])
    res = check_gate(m)
    assert [(f.sample, f.metric) for f in res.failures] == [(1, "contact_mismatch_fraction")]


def test_a_failed_sensitive_push_is_a_failure_and_a_sensitive_one_that_ran_is_reported():
    m = _metrics(
        [
            {},
            {"sensitive": True, "status": "failed", "error": "BackendError: penetration 3 mm\nmore"},
            {"sensitive": True, "events_change": True, "u_max_deg": 4.0},
            {"sensitive": True, "sensitivity_deg_per_mm": 12.0},
            {"sensitive": True, "include_sensitive": True, "u_max_deg": 0.7},
        ]
    )
    assert exempt_mask(m).tolist() == [False, False, True, True, False]
    res = check_gate(m)
    assert [(f.sample, f.metric, f.value) for f in res.failures] == [
        (1, "status", "BackendError: penetration 3 mm"),
        (4, "u_max_deg", 0.7),
    ]
    assert res.gated == 3 and len(res.exempt) == 2
    assert res.exempt[0].kind == "events" and res.exempt[0].violations == [("u_max_deg", 4.0, 0.5)]
    assert res.exempt[1].kind == "fast" and res.exempt[1].violations == []
    # the worst over all that ran is the exempt 4 deg, over the gated ones the included 0.7
    assert res.worst_all["u_max_deg"].value == 4.0 and res.worst_all["u_max_deg"].exempt
    assert res.worst_gated["u_max_deg"].value == 0.7 and "s[4]" in res.worst_gated["u_max_deg"].where
    lines = summary_lines(res, res.failures)
    assert lines[-1] == "gate: 1 passed, 2 failed, 2 exempt, 0 not gated"
    assert any(line.startswith("EXEMPT s[2] pymunk: sensitive") and "u_max_deg = 4" in line for line in lines)
    assert any(line.startswith("exempt: 2 of 5 samples") and "1 of them outside" in line for line in lines)
    worst = next(line for line in lines if line.startswith("worst u_max_deg"))
    assert "0.7 (s[4] pymunk)" in worst and "4 (s[2] pymunk, exempt)" in worst


def test_nan_metrics_fail_the_gate():
    res = check_gate(_metrics([{"contact_mismatch_fraction": math.nan}]))
    assert [f.metric for f in res.failures] == ["contact_mismatch_fraction"]


_PAIRS = {("s", "bullet"): NotGated("s", "bullet", "measured to miss s at its defaults")}


def _with_a_not_gated_pair() -> pd.DataFrame:
    return _metrics(
        [
            {},  # gated, passes
            {"backend": "bullet", "u_max_deg": 0.9},  # listed pair, outside tolerance
            {"backend": "bullet", "status": "failed", "error": "BackendError: lost the object"},
            {"backend": "bullet"},  # listed pair, within tolerance
            {"backend": "bullet", "sensitive": True, "sensitivity_deg_per_mm": 12.0, "u_max_deg": 0.3},
            {"scenario": "t", "backend": "bullet", "u_max_deg": 0.8},  # pair not listed: gated
        ]
    )


def test_a_not_gated_pair_is_reported_not_held_and_a_failed_push_there_still_fails(tmp_path):
    m = _with_a_not_gated_pair()
    # without the list, sample 1 fails its bound; with it, only the crash and the unlisted pair
    assert (1, "u_max_deg") in [(f.sample, f.metric) for f in check_gate(m).failures]
    res = check_gate(m, _PAIRS)
    assert [(f.sample, f.metric) for f in res.failures] == [(2, "status"), (5, "u_max_deg")]
    assert res.gated == 3 and len(res.exempt) == 1  # exempt before not gated
    assert [(u.sample, u.violations) for u in res.ungated] == [(1, [("u_max_deg", 0.9, 0.5)]), (3, [])]
    lines = summary_lines(res, res.failures)
    assert lines[-1] == "gate: 1 passed, 2 failed, 1 exempt, 2 not gated"
    assert (
        "NOT GATED s bullet: measured to miss s at its defaults; "
        "[1] outside tolerance: u_max_deg = 0.9 (bound 0.5); [3] within tolerance"
    ) in lines
    assert any(line.startswith("not gated: 2 of 6 samples") and "1 of them outside" in line for line in lines)
    worst = next(line for line in lines if line.startswith("worst u_max_deg"))
    assert "0.8 (t[5] bullet) over the gated" in worst and "0.9 (s[1] bullet, not gated)" in worst
    junit = tmp_path / "j.xml"
    write_junit(junit, m, res.failures, _PAIRS)
    xml = junit.read_text()
    assert 'failures="2" skipped="3"' in xml
    assert "not gated: measured to miss s at its defaults; outside tolerance: u_max_deg = 0.9" in xml


def test_a_not_gated_pair_within_tolerance_says_its_exclusion_can_go():
    res = check_gate(_metrics([{"backend": "bullet"}, {"backend": "bullet"}]), _PAIRS)
    (line,) = [x for x in summary_lines(res, res.failures) if x.startswith("NOT GATED")]
    assert line.endswith(
        "[0] within tolerance; [1] within tolerance (every sample within tolerance now: the exclusion can go)"
    )


def _not_gated_file(path, body: str = ""):
    f = path / "ng.toml"
    f.write_text(body or '[[not_gated]]\nscenario = "s"\nbackend = "bullet"\nreason = "measured to miss s"\n')
    return f


def test_not_gated_samples_are_still_held_to_the_baseline(tmp_path, capsys):
    m = _with_a_not_gated_pair().drop(index=[2, 5])  # no crash, no unlisted failure
    csv = tmp_path / "metrics.csv"
    m.to_csv(csv, index=False)
    ng, base = _not_gated_file(tmp_path), tmp_path / "base.json"
    assert (
        main(["regress", str(csv), "--not-gated", str(ng), "--baseline", str(base), "--update-baseline"]) == 0
    )
    assert main(["regress", str(csv), "--not-gated", str(ng), "--baseline", str(base)]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == "gate: 1 passed, 0 failed, 1 exempt, 2 not gated"
    # sample 1 grows from 0.9 to 1.5 deg: beyond 0.9 * 1.5 + 0.02, a regression though not gated
    m.loc[1, "u_max_deg"] = 1.5
    m.to_csv(csv, index=False)
    assert main(["regress", str(csv), "--not-gated", str(ng), "--baseline", str(base)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert "FAIL s[1] bullet: u_max_deg drift = 1.5 (bound 1.37)" in out
    assert out[-1] == "gate: 1 passed, 1 failed, 1 exempt, 1 not gated"


@pytest.mark.parametrize(
    "body,needle",
    [
        (
            '[[not_gated]]\nscenario = "s"\nbackend = "bullet"\n',
            "ng.toml: not_gated[0].reason: missing or empty",
        ),
        (
            '[[not_gated]]\nscenario = "s"\nbackend = "bullet"\nreason = "r"\nsample = 1\n',
            "ng.toml: not_gated[0].sample: unknown key",
        ),
        (
            '[[not_gated]]\nscenario = "s"\nbackend = "bullet"\nreason = "r"\n'
            '[[not_gated]]\nscenario = "s"\nbackend = "bullet"\nreason = "again"\n',
            "ng.toml: not_gated[1]: s on bullet is listed twice",
        ),
        ('[not_gatd]\nscenario = "s"\n', "ng.toml: not_gatd: unknown table"),
        ("[[not_gated]\n", "ng.toml: unreadable"),
    ],
)
def test_a_bad_not_gated_file_is_exit_2_naming_file_and_key(tmp_path, capsys, body, needle):
    csv = tmp_path / "metrics.csv"
    _metrics([{}]).to_csv(csv, index=False)
    ng = _not_gated_file(tmp_path, body)
    junit = tmp_path / "j.xml"
    assert main(["regress", str(csv), "--not-gated", str(ng), "--junit", str(junit)]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1
    assert not junit.exists()  # nothing half-written
