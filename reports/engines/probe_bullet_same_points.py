"""Split Bullet's error on chosen samples into the support quadrature's and the rest.

For each sample, the analytic model is run twice: on the true (distributed) support, and
on the very support points and loads Bullet's feet use (``plane.pressure.kind = "points"``,
the analytic model's default torsion radius). Bullet (at the given settings) is compared
with both: against the same points, what is left is Bullet's own dynamics (time stepping,
solver, contact); the analytic same-points push against the true support is the
quadrature's share.

Run: .venv/bin/python reports/engines/probe_bullet_same_points.py SCENARIO.toml SAMPLES [key=value ...]
"""

from __future__ import annotations

import dataclasses
import sys
import time

from pushpose.engines.bullet.support import bullet_support
from pushpose.geometry import make_object
from pushpose.pressure import scenario_pressure
from pushpose.registry import make_backend
from pushpose.scenario import PressureSpec, load_scenario
from pushpose.studies.compare import agreement

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from probe_bullet import _value


def same_points(sc, n: int, rule: str):
    """``sc`` with its support replaced by the ``n``-point ``rule`` of the Bullet feet."""
    obj = make_object(sc.object, file=sc.source)
    pr = scenario_pressure(sc, obj)
    pts, w = bullet_support(obj, None if pr.kind == "uniform" else pr, n, rule)
    spec = PressureSpec(kind="points", points=tuple(map(tuple, pts)), weights=tuple(w))
    return dataclasses.replace(sc, plane=dataclasses.replace(sc.plane, pressure=spec))


def main(argv: list[str]) -> None:
    path, picks, *kv = argv
    settings = {k: _value(v) for k, v in (a.split("=", 1) for a in kv)}
    bullet = make_backend("bullet", **settings)
    eff = bullet.settings_for(load_scenario(path))
    n, rule = int(eff["support_points"]), str(eff["quadrature"])
    analytic = make_backend("analytic")
    samples = list(load_scenario(path).samples())
    for idx in (int(i) for i in picks.split(",")):
        value, sc = samples[idx]
        ref = analytic.run(sc).to_dataframe()
        pts = analytic.run(same_points(sc, n, rule)).to_dataframe()
        t0 = time.process_time()
        eng = bullet.run(sc).to_dataframe()
        cpu = time.process_time() - t0
        a, b, c = agreement(ref, eng), agreement(pts, eng), agreement(ref, pts)
        print(
            f"{path.split('/')[-1]}[{idx}] s0={value:.5f} {settings} N={n}: max|du| bullet-vs-true "
            f"{a['u_max_deg']:.3f}, bullet-vs-same-points {b['u_max_deg']:.3f}, same-points-vs-true "
            f"{c['u_max_deg']:.3f} deg; |dtheta_end| {a['theta_end_deg']:.3f} / {b['theta_end_deg']:.3f} / "
            f"{c['theta_end_deg']:.3f} deg; bullet cpu {cpu:.2f} s",
            flush=True,
        )


if __name__ == "__main__":
    main(sys.argv[1:])
