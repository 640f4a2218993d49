"""pymunk with finger friction on an ellipse: modelled at dt <= 0.1 ms, refused above.

pymunk's finger friction is solved by pymunk after the implicit support-friction solve (a
splitting, first order in dt). Measured on the 1024-gon (reports/engines/pymunk-ellipse/
README.md): held-out ellipses 10-13, worst max |du| 1.14 / 0.60 / 0.27 deg at dt 0.5 /
0.25 / 0.1 ms (heldout-12 sample 1); the disc-ellipse sweep with mu_c = 0.213, 0.59 / 0.11
deg at 0.5 / 0.1 ms. So the backend refuses the combination above dt = 0.1 ms.

Oracle: the analytic model, at the gate's tolerance (0.5 deg) on the worst measured push,
and the first-order fall in dt between 0.25 and 0.1 ms (the refusal bypassed for 0.25 ms).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from pushpose.engines.pymunk import PymunkSimulator
from pushpose.registry import make_backend
from pushpose.scenario import load_scenario
from pushpose.studies.compare import agreement

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def worst():
    sc = load_scenario(ROOT / ".ci" / "gate" / "heldout-12-ellipse.toml")
    sample = [s for _, s in sc.samples()][1]
    return sample, make_backend("analytic").run(sample).to_dataframe()


def test_refused_at_the_default_dt_modelled_at_a_tenth_of_a_millisecond(worst):
    sample, _ = worst
    reason = PymunkSimulator().unsupported(sample)
    assert reason is not None and "contact.mu" in reason and "dt <=" in reason
    assert PymunkSimulator(dt=1e-4).unsupported(sample) is None
    frictionless = dataclasses.replace(sample, contact=dataclasses.replace(sample.contact, mu=0.0))
    assert PymunkSimulator().unsupported(frictionless) is None


def test_the_error_falls_first_order_in_dt_to_within_the_gate(worst, monkeypatch):
    sample, ref = worst
    fine = agreement(ref, make_backend("pymunk", dt=1e-4).run(sample).to_dataframe())
    assert fine["u_max_deg"] < 0.5  # the gate's tolerance; measured 0.267 deg
    assert fine["theta_end_deg"] < 0.5 and fine["position_end_m"] < 0.002
    monkeypatch.setattr("pushpose.engines.pymunk.backend.FINGER_FRICTION_ELLIPSE_DT", 1.0)
    coarse = agreement(ref, make_backend("pymunk", dt=2.5e-4).run(sample).to_dataframe())
    # first order: 2.5 times the dt, about 2.3 times the error (0.602 against 0.267 deg)
    assert 1.8 < coarse["u_max_deg"] / fine["u_max_deg"] < 3.2
