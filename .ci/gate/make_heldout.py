"""Write the held-out gate scenarios ``.ci/gate/heldout-*.toml`` (``make gate-heldout``).

The engines' settings were tuned on the Figure 5 triangle and the bundled scenarios; these
scenarios are drawn at random instead, from the seed :data:`SEED`, which no tuning run, test
or Table 1 run uses. Each shape is a random convex polygon or ellipse
(:func:`pushpose.analytic.generators.random_polygon` / ``random_ellipse``) with a random mass,
disc finger radius, plane friction, finger friction (zero for half the shapes), finger
acceleration, initial contact u0 on the finger and two initial contacts s0 on the object.
Nothing is rejected for being hard: a draw is redrawn only when the analytic reference fails
on one of its samples (then no engine can be compared), and every redraw is written down in
the file it led to. The tolerances are the gate's (``.ci/gate/figure5.toml``).

Run from the repository root: ``python .ci/gate/make_heldout.py``. Deterministic: the same
numpy and pushpose give the same files.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

SEED = 20261216
POLYGONS = 8
ELLIPSES = 6
SAMPLES_PER_SHAPE = 2
HERE = Path(__file__).resolve().parent


def _draw(rng: np.random.Generator, kind: str) -> dict:
    from pushpose.analytic.generators import random_ellipse, random_polygon
    from pushpose.geometry import make_object

    obj = random_polygon(rng) if kind == "polygon" else random_ellipse(rng)
    perimeter = make_object(obj).perimeter
    return {
        "object": obj,
        "mass": float(rng.uniform(0.05, 0.3)),
        "radius": float(rng.uniform(0.005, 0.02)),
        "mu": float(rng.uniform(0.15, 0.5)),
        "mu_c": float(rng.uniform(0.1, 0.3)) if rng.uniform() < 0.5 else 0.0,
        "acceleration": float(rng.uniform(0.1, 0.4)),
        "u0": float(rng.uniform(60.0, 120.0)),
        "s0": sorted(float(rng.uniform(0, perimeter)) for _ in range(SAMPLES_PER_SHAPE)),
    }


def _toml(name: str, d: dict, notes: list[str], tolerances: str) -> str:
    obj = d["object"]
    if obj.shape == "polygon":
        verts = ", ".join(f"[{x:.6f}, {y:.6f}]" for x, y in obj.vertices)
        geometry = f'shape = "polygon"\nvertices = [{verts}]'
    else:
        a, b = obj.semi_axes
        geometry = f'shape = "ellipse"\nsemi_axes = [{a:.6f}, {b:.6f}]'
    values = ", ".join(f"{v:.6f}" for v in d["s0"])
    lines = [
        f"# Held-out gate scenario, drawn by .ci/gate/make_heldout.py (seed {SEED}); do not edit.",
        *[f"# {n}" for n in notes],
        f'name = "{name}"',
        f'description = "Held-out engine validation: a random {obj.shape}, seed {SEED}."',
        "",
        "[object]",
        geometry,
        f"mass = {d['mass']:.6f}",
        "",
        "[finger]",
        'shape = "disc"',
        f"radius = {d['radius']:.6f}",
        "",
        "[plane]",
        f"mu = {d['mu']:.6f}",
        "",
        "[contact]",
        f"mu = {d['mu_c']:.6f}",
        "",
        "[start]",
        f"s0 = {d['s0'][0]:.6f}",
        f"u0 = {d['u0']:.6f}",
        "",
        "[motion]",
        f"acceleration = [0.0, {d['acceleration']:.6f}]",
        "duration = 1.0",
        "",
        "[output]",
        "dt = 0.01",
        "",
        "[sweep]",
        'parameter = "start.s0"',
        f"values = [{values}]",
        "",
        tolerances,
    ]
    return "\n".join(lines) + "\n"


def _reference_fails(text: str) -> str | None:
    """The analytic reference's error on the first failing sample, or None."""
    from pushpose.analytic.backend import AnalyticSimulator
    from pushpose.errors import BackendError
    from pushpose.scenario import parse_scenario

    try:
        import tomllib

        sc = parse_scenario(tomllib.loads(text), source="held-out draw")
        for value, sample in sc.samples():
            try:
                AnalyticSimulator().run(sample)
            except BackendError as exc:
                return f"s0 = {value:.6f}: {exc}"
    except Exception as exc:  # a draw the scenario parser refuses is redrawn too
        return f"{type(exc).__name__}: {exc}"
    return None


def _tolerances() -> str:
    """The [tolerance] tables of the tuned gate (figure5.toml), verbatim."""
    text = (HERE / "figure5.toml").read_text()
    return text[text.index("[tolerance]") :].strip()


def main() -> int:
    from pushpose.atomic import atomic_write_text

    tolerances = _tolerances()
    kinds = ["polygon"] * POLYGONS + ["ellipse"] * ELLIPSES
    for old in HERE.glob("heldout-*.toml"):
        old.unlink()
    for i, kind in enumerate(kinds):
        rng = np.random.default_rng(np.random.SeedSequence([SEED, i]))
        name = f"heldout-{i:02d}-{kind}"
        notes: list[str] = []
        for attempt in range(50):
            text = _toml(name, d := _draw(rng, kind), notes, tolerances)
            why = _reference_fails(text)
            if why is None:
                break
            notes.append(f"draw {attempt} redrawn: the analytic reference failed at {why}")
        else:
            print(f"{name}: no draw in 50 has an analytic reference", file=sys.stderr)
            return 1
        atomic_write_text(HERE / f"{name}.toml", text)
        s0 = ", ".join(f"{v:.3f}" for v in d["s0"])
        print(f"{name}: s0 = {s0} m, mu = {d['mu']:.2f}, mu_c = {d['mu_c']:.2f}, {len(notes)} redrawn")
    return 0


if __name__ == "__main__":
    sys.exit(main())
