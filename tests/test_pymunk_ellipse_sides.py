"""pymunk's ellipse is the polygon it collides: its facets limit the agreement on ellipses.

Oracle: the analytic model of the true ellipse. On the disc-ellipse sweep's worst sample
with the former default 128-gon (sample 18: 0.403 deg, reports/engines/best-recipes/defaults-
metrics.csv) the best recipe's 1024-gon at dt = 0.1 ms gives 0.046 deg
(pymunk-best-disc-ellipse-1024.csv there), while the time step or the support points alone
leave the error (0.403 deg at N = 4096 and at dt = 0.1 ms with the 128-gon: README there).
The default is now the 1024-gon: 0.046 deg there at the default dt, and the 2048-gon 0.022 deg
(reports/engines/pymunk-ellipse/disc-ellipse-sides-fresh-pair.csv); the 2048-gon's bounds
(0.05 deg, an eighth of the 128-gon's) are the ones this test had before 2048 sides broke on
Chipmunk's cached vertices, restored now that each step starts the pair afresh.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from pushpose.registry import make_backend
from pushpose.scenario import load_scenario
from pushpose.studies.compare import agreement

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def worst_sample():
    sc = load_scenario(ROOT / "scenarios" / "disc-ellipse.toml")
    sample = [s for _, s in sc.samples()][18]
    return sample, make_backend("analytic").run(sample).to_dataframe()


def _u_max(sample, ref, **settings) -> float:
    return agreement(ref, make_backend("pymunk", **settings).run(sample).to_dataframe())["u_max_deg"]


def test_more_ellipse_sides_bring_pymunk_to_the_true_ellipse(worst_sample):
    sample, ref = worst_sample
    coarse = _u_max(sample, ref, ellipse_sides=128)  # the former default
    fine = _u_max(sample, ref, ellipse_sides=2048)  # measured 0.022 deg (fresh pair each step)
    best = _u_max(sample, ref, ellipse_sides=1024, dt=1e-4)  # the best recipe: 0.046 deg
    assert coarse > 0.3  # the facets' error, well above the 0.1 deg of the best recipe
    assert fine < 0.05
    assert fine < coarse / 8
    assert best < 0.08
    assert best < coarse / 5


def test_default_polygon_alone_brings_pymunk_to_the_true_ellipse(worst_sample):
    sample, ref = worst_sample
    default = _u_max(sample, ref)  # the 1024-gon at the default dt: measured 0.046 deg
    assert default < 0.08  # the bound of the best recipe above


def test_ellipse_sides_below_a_polygon_are_refused():
    with pytest.raises(Exception, match="ellipse_sides"):
        make_backend("pymunk", ellipse_sides=4)
