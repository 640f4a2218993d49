"""Dump Bullet pushes of every support recipe and pressure kind the feet layout serves, to a
pickle for reports/engines/mujoco-glue/compare_pushes.py.

The feet layout (engines/bullet/layout.py: the support points, the feet's masses, the
multibody groups and the object links' remaining mass and inertia) moved out of the world
build; these cases cover what it computes: the default feet (63 on two multibodies), the
best recipe (112 feet, three multibodies), feet_z, a linear (shifted) pressure, a points
pressure (the tripod), the ellipse's polar rule, the hexagon, and the box (which does not
use it). Pushes of 0.3 s through ``run`` (which now asks ``unsupported``, and so the
layout, first; meta without its wall time) from s0 = 0.05 m (the tripod: its own start).

Usage: python reports/review-cleanups/dump_bullet_layout_pushes.py OUT.pkl
"""

import dataclasses
import pickle
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "engines" / "mujoco-glue"))
from dump_pushes import dump

from pushpose.registry import get_backend
from pushpose.scenario import load_scenario
from pushpose.scenarios import bundled_path

BEST = {"support_points": 112, "foot_mass": 3e-4, "dt": 5e-4}
CASES = (
    ("triangle", "figure5-triangle", {}),
    ("triangle-best", "figure5-triangle", BEST),
    ("triangle-feet_z", "figure5-triangle", {"support": "feet_z"}),
    ("shifted-pressure", "figure5-triangle-shifted-pressure", {}),
    ("tripod", "tripod-triangle", {}),
    ("ellipse", "disc-ellipse", {}),
    ("hexagon", "hexagon", {}),
    ("triangle-box", "figure5-triangle", {"support": "box"}),
)


def main() -> None:
    cls = get_backend("bullet")
    out = {}
    for label, name, settings in CASES:
        sc = dataclasses.replace(load_scenario(bundled_path(name + ".toml")), sweep=None)
        if name != "tripod-triangle":
            sc = sc.replace_value("start.s0", 0.05)
        sc = dataclasses.replace(sc, motion=(dataclasses.replace(sc.motion[0], duration=0.3), *sc.motion[1:]))
        try:
            out[label] = dump(cls(**settings).run(sc))  # run(): unsupported() is called too
            out[label]["meta"].pop("wall_time_s")  # the one meta entry that differs run to run
        except Exception as e:  # compared as a message
            out[label] = {"error": f"{type(e).__name__}: {e}"}
        print(label, "error" in out[label], flush=True)
    with open(sys.argv[1], "wb") as f:
        pickle.dump(out, f)


if __name__ == "__main__":
    main()
