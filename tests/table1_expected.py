"""What a small seeded Table 1 must show, shared by tests/test_table1.py and the bench's
``table1_small`` case (benchmarks/bench.py), so a fast wrong Table 1 fails both.

The bounds, row by row (``table`` is :func:`pushpose.studies.table1.summarise`'s frame):

* Noise-free rows (the paper's setting and ``+rtol1e-12``): the true start is consistent by
  construction, since its residual is only the difference between the data's solver and the
  sensing's (measured below 1e-6 deg; the tolerance is 1e-3 deg, or the default 0.05 deg),
  so *not found* and *numerical* must both be 0: the only allowed failure is an ambiguous
  test, a property of the draw (two poses that fit). The paper's rows were 89.5-97.8 %
  successes; a small run allows at most one ambiguous test per row (seed 0 measured none).
  A noise-free *not found* is a root the sensing's scan missed: the committed full run
  (reports/table1) has four, each a start within 1.2 mm of a polygon vertex or of the
  ellipse's s = 0 (seed 0: ellipse-ellipse 460, ellipse-polygon 45 and 101,
  polygon-friction 10), the scan gap issue 11 names; the small run's tests are not among them.
* Noisy rows at the default tolerance (0.05 deg) with sigma = 0.5 deg: the true pose fits
  only if the noise on u(T/2) and u(T), less what the first contact's root absorbs, stays
  within 0.05 deg, each about P(|N(0, 0.5)| < 0.05) = 0.08, both about 0.6 %: at most one
  success in a small run (seed 0 measured none).
"""

from __future__ import annotations

import pandas as pd

#: The rows and counts of the small run (seed 0): a few seconds on one core.
SMALL_COUNTS = {
    "ellipse-ellipse": 4,
    "line-ellipse": 4,
    "ellipse-polygon": 4,
    "polygon-friction": 2,
    "ellipse-ellipse+rtol1e-12": 4,
    "ellipse-polygon+rtol1e-12-noise0.5deg": 4,
}
SMALL_SEED = 0


def check_small_table1(table: pd.DataFrame) -> None:
    """AssertionError naming the row and the count when ``table`` breaks a bound above."""
    for _, r in table.iterrows():
        noise = float(r["noise_sigma_deg"])
        where = f"{r['type']}: {r['successes']}/{r['tests']} successes, {r['ambiguous']} ambiguous, "
        where += f"{r['not_found']} not found, {r['numerical']} numerical"
        assert r["draws"] >= r["tests"] and r["rejected"] == r["draws"] - r["tests"], where
        if noise == 0.0:
            assert r["not_found"] == 0 and r["numerical"] == 0, where
            assert r["ambiguous"] <= 1 and r["successes"] == r["tests"] - r["ambiguous"], where
        elif noise == 0.5 and r["setting"] == "rtol1e-12-noise0.5deg":
            assert r["successes"] <= 1, where
