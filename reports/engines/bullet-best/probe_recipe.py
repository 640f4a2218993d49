"""Bullet at chosen settings on the scorecard's evenly spaced samples of the bundled sweeps.

The samples are the ones ``pushpose scorecard --recipe-samples-for bullet=K`` runs
(:func:`pushpose.studies.scorecard._subsample`: K evenly spaced sweep values without the two
ends; K = 1 is each sweep's middle sample, K = 3 adds the quarter points), on the sweeps the
scorecard uses (:func:`pushpose.studies.scorecard.bundled_sweeps`) that Bullet models.
Each sample is flagged sensitive as the scorecard flags it
(:func:`pushpose.studies.compare.sensitivity`).

Per sample it prints: max |du| (deg) of Bullet against the analytic model on the true
support (what the scorecard tabulates), of Bullet against the analytic model on Bullet's own
support points and loads, and of the latter against the true support (the quadrature's
share; n/a on a shifted pressure, whose points cannot be centred on the body origin);
|dtheta_end| (deg) against the true support; the process CPU time (s) of the
Bullet push. ``--quadrature-only`` skips Bullet (the third number only, seconds per sample).

``--exclude-k K0`` drops the samples K0's subsample holds (K = 7 with ``--exclude-k 3``: the
1/8, 3/8, 5/8 and 7/8 points, between the scorecard's K = 3 samples). ``--round-robin`` runs
the samples round-robin over the sweeps (sweeps in the ``--sweeps`` order, else by name;
within a sweep the samples in the order ``--within``, e.g. ``0,2,1,3``), so a partial run
covers every sweep; ``--claim DIR`` lets processes side by side share that order: each
takes the next sample nobody has claimed (a file per sample created exclusively in DIR).

Run: .venv/bin/python reports/engines/bullet-best/probe_recipe.py K [--quadrature-only]
     [--sweeps a,b] [--skip-middle] [--skip-sensitive] [--exclude-k K0] [--round-robin]
     [--within 0,2,1,3] [--claim DIR] [key=value ...]
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import os
import time
from pathlib import Path

from pushpose.engines.bullet.support import bullet_support
from pushpose.errors import ScenarioError
from pushpose.geometry import make_object
from pushpose.pressure import scenario_pressure
from pushpose.registry import make_backend
from pushpose.scenario import PressureSpec, load_scenario
from pushpose.studies.compare import agreement, sensitivity
from pushpose.studies.scorecard import _subsample, bundled_sweeps


def _value(text: str):
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def _claim(path: Path) -> bool:
    """Create ``path`` if nobody has: True if this process now owns the sample."""
    try:
        os.close(os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        return False
    return True


def same_points(sc, n: int, rule: str):
    """``sc`` with its support replaced by the ``n``-point ``rule`` of the Bullet feet."""
    obj = make_object(sc.object, file=sc.source)
    pr = scenario_pressure(sc, obj)
    pts, w = bullet_support(obj, None if pr.kind == "uniform" else pr, n, rule)
    spec = PressureSpec(kind="points", points=tuple(map(tuple, pts)), weights=tuple(w))
    return dataclasses.replace(sc, plane=dataclasses.replace(sc.plane, pressure=spec)), len(w)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("k", type=int)
    ap.add_argument("--quadrature-only", action="store_true")
    ap.add_argument("--sweeps", default="")
    ap.add_argument("--skip-middle", action="store_true", help="with K = 3: the quarter points only")
    ap.add_argument("--skip-sensitive", action="store_true", help="no Bullet push on a sensitive sample")
    ap.add_argument("--exclude-k", type=int, default=0, help="drop the samples of this K's subsample")
    ap.add_argument("--round-robin", action="store_true", help="samples round-robin over the sweeps")
    ap.add_argument("--within", default="", help="order of the samples within a sweep, e.g. 0,2,1,3")
    ap.add_argument("--claim", default="", help="a folder where processes side by side claim samples")
    ap.add_argument("settings", nargs="*")
    args = ap.parse_intermixed_args()
    settings = {k: _value(v) for k, v in (a.split("=", 1) for a in args.settings)}
    bullet = make_backend("bullet", **settings)
    analytic = make_backend("analytic")
    order = list(filter(None, args.sweeps.split(",")))
    paths = {p.stem: p for p in bundled_sweeps()}
    if args.round_robin and order:
        unknown = [w for w in order if w not in paths]
        if unknown:
            raise SystemExit(f"--sweeps: unknown sweep {unknown[0]!r}")
        names = order
    else:
        names = [n for n in sorted(paths) if not order or n in order]
    per_sweep: list[list[tuple]] = []
    for name in names:
        full = load_scenario(paths[name])
        if bullet.unsupported(full) is not None:
            continue
        values = list(full.sweep.values)
        picked = _subsample(full, args.k).sweep.values
        middle = _subsample(full, 1).sweep.values
        skip = set(_subsample(full, args.exclude_k).sweep.values) if args.exclude_k else set()
        eff = bullet.settings_for(full)
        n, rule = int(eff["support_points"]), str(eff["quadrature"])
        samples = list(full.samples())
        mine = [v for v in picked if not (args.skip_middle and v in middle) and v not in skip]
        if args.within:
            pos = [int(i) for i in args.within.split(",")]
            mine = [mine[i] for i in pos if i < len(mine)]
        per_sweep.append([(name, values.index(v), v, samples, n, rule) for v in mine])
    if args.round_robin:
        jobs = [js[r] for r in range(max(map(len, per_sweep), default=0)) for js in per_sweep if r < len(js)]
    else:
        jobs = [j for js in per_sweep for j in js]
    claims = Path(args.claim) if args.claim else None
    if claims is not None:
        claims.mkdir(parents=True, exist_ok=True)
    for name, idx, v, samples, n, rule in jobs:
        if claims is not None and not _claim(claims / f"{name}-{idx}"):
            continue
        sc = samples[idx][1]
        sens = sensitivity(sc).sensitive
        ref = analytic.run(sc).to_dataframe()
        pts_sc, n_pts = same_points(sc, n, rule)
        try:
            pts = analytic.run(pts_sc).to_dataframe()
        except ScenarioError:  # a points pressure must be centred on the body origin
            pts = None
        quad = "n/a" if pts is None else f"{agreement(ref, pts)['u_max_deg']:.3f}"
        head = f"{name}[{idx}] s0={v:.5f} {'SENSITIVE' if sens else 'ok'} {settings} N={n_pts}:"
        if args.quadrature_only or (sens and args.skip_sensitive):
            print(f"{head} quadrature {quad} deg", flush=True)
            continue
        t0 = time.process_time()
        tr = bullet.run(sc)
        cpu = time.process_time() - t0
        eng = tr.to_dataframe()
        a = agreement(ref, eng)
        b = "n/a" if pts is None else f"{agreement(pts, eng)['u_max_deg']:.3f}"
        print(
            f"{head} max|du| bullet-vs-true {a['u_max_deg']:.3f}, bullet-vs-same-points "
            f"{b}, quadrature {quad} deg; |dtheta_end| {a['theta_end_deg']:.3f} deg; "
            f"cpu {cpu:.1f} s, steps {tr.meta['steps']}",
            flush=True,
        )


if __name__ == "__main__":
    main()
