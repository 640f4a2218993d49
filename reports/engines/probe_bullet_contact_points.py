"""How many points Bullet's finger-wall manifold holds during one push, and how their normals spread.

Prints the number of steps by count of finger-wall contact points, the largest spread
(deg) of the contact normals' directions within one step, and a histogram over ten
equal spans of the step index of the steps with more than one point.

Run: .venv/bin/python reports/engines/probe_bullet_contact_points.py SCENARIO.toml SAMPLE [key=value ...]
"""

from __future__ import annotations

import ast
import collections
import math
import sys

import numpy as np

import pushpose.engines.bullet.stepping as stepping
from pushpose.engines.bullet._pybullet import pb
from pushpose.registry import make_backend
from pushpose.scenario import load_scenario


def main(argv: list[str]) -> None:
    path, idx, *kv = argv
    settings = {k: ast.literal_eval(v) for k, v in (a.split("=", 1) for a in kv)}
    counts: collections.Counter[int] = collections.Counter()
    multi: list[int] = []
    spread = 0.0
    original = stepping.contact_forces

    def counted(bm):
        nonlocal spread
        cps = pb.getContactPoints(bm.finger, bm.body, 1, bm.obj_link, physicsClientId=bm.cid)
        counts[len(cps)] += 1
        if len(cps) > 1:
            multi.append(sum(counts.values()))
            angles = [math.degrees(math.atan2(c[7][1], c[7][0])) for c in cps]
            spread = max(spread, max(angles) - min(angles))
        return original(bm)

    stepping.contact_forces = counted
    _, sc = list(load_scenario(path).samples())[int(idx)]
    make_backend("bullet", **settings).run(sc)
    steps = sum(counts.values())
    print(dict(sorted(counts.items())), "max normal spread deg", spread)
    print(np.histogram(multi, bins=10, range=(0, steps)))


if __name__ == "__main__":
    main(sys.argv[1:])
