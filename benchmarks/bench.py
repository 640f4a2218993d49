"""The benchmark suite: ``make bench`` -> reports/bench/results.json, history.jsonl and a table.

Every case in :data:`CASES` (a registry: add one with :func:`case`) is timed ``runs`` times
after ``warmup`` untimed calls; every timed sample is stored (``samples_s``) beside its
median, interquartile range (only with 4 or more samples; ``null`` otherwise), min and max.
Each case also checks the answer it timed, on every call, against an independent value (a
dense quadrature, a tighter solve, the scenario's agreement tolerance, the known start of a
sensing query, Table 1 success ratios): a fast wrong answer raises :class:`CheckFailed`, the
bench writes nothing and exits 1.

``results.json`` holds the latest run; ``history.jsonl`` gains one JSON line per run (never
rewritten), with the commit, the time and the machine, so figures can be compared across
runs. Compiled code is warmed up first; the cold start of ``pushpose simulate`` in a fresh
process is measured separately (``cold_start_simulate``, with the compile cache warm, and
``cold_start_import`` for ``import pushpose``).

Usage: ``python benchmarks/bench.py [--only NAME ...] [--skip NAME ...] [--table1-full]``.
``table1_full_run`` (the whole ``pushpose table1``, many minutes) runs only when asked.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pushpose.provenance import checkout_commit

ROOT = Path(__file__).resolve().parents[1]
OUT_DIR = ROOT / "reports" / "bench"
OUT = OUT_DIR / "results.json"
HISTORY = OUT_DIR / "history.jsonl"


class CheckFailed(RuntimeError):
    """A timed call returned a wrong answer."""


@dataclass(frozen=True)
class Case:
    """A bench case: ``setup()`` (untimed) returns the call to time and a ``check(result)``
    that raises :class:`CheckFailed` on a wrong answer and returns a one-line description of
    what it verified. ``per`` divides each sample (calls inside a compiled loop).
    ``paper_s``: the paper's figure for the same job, s, where there is one."""

    name: str
    setup: Callable[[], tuple[Callable[[], Any], Callable[[Any], str]]]
    runs: int
    warmup: int = 1
    per: int = 1
    paper_s: float | None = None
    optional: bool = False


#: The registry, in run order.
CASES: dict[str, Case] = {}


def case(
    name: str,
    *,
    runs: int,
    warmup: int = 1,
    per: int = 1,
    paper_s: float | None = None,
    optional: bool = False,
):
    """Register ``setup`` as bench case ``name`` (decorator)."""

    def deco(setup):
        if name in CASES:
            raise ValueError(f"bench case {name!r} registered twice")
        CASES[name] = Case(name, setup, runs, warmup, per, paper_s, optional)
        return setup

    return deco


def stats(samples: list[float]) -> dict[str, Any]:
    """Median, IQR (None below 4 samples: a spread of fewer is not a quartile), min, max (s)."""
    iqr = None
    if len(samples) >= 4:
        q = np.percentile(samples, [25, 75])
        iqr = float(q[1] - q[0])
    return {
        "median_s": statistics.median(samples),
        "iqr_s": iqr,
        "min_s": min(samples),
        "max_s": max(samples),
        "runs": len(samples),
        "samples_s": list(samples),
    }


def run_case(c: Case) -> dict[str, Any]:
    fn, check = c.setup()
    for _ in range(c.warmup):
        check(fn())
    samples = []
    checked = ""
    for _ in range(c.runs):
        t0 = time.perf_counter()
        result = fn()
        samples.append((time.perf_counter() - t0) / c.per)
        checked = check(result)
    out = stats(samples)
    out["check"] = checked
    if isinstance(result, dict) and "extra" in result:
        out.update(result["extra"])
    return out


# ---------------------------------------------------------------- shared inputs


def triangle():
    import pushpose

    sc = pushpose.load_scenario(ROOT / "scenarios" / "figure5-triangle.toml")
    return dataclasses.replace(sc, sweep=None).replace_value("start.s0", 0.08)


def _u_tolerance(sc, backend: str) -> float:
    tol = dict(sc.tolerance)
    own = tol.get(backend)
    if isinstance(own, dict) and "u_max_deg" in own:
        return float(own["u_max_deg"])
    return float(tol["u_max_deg"])


# ---------------------------------------------------------------- friction


def _dense_torque(shape, vbx: float, vby: float, w: float, n: int = 1500) -> float:
    """T = int (p x v) / |v| dA on an n x n midpoint grid over the shape's bounding box
    (inside test by the shape's own outward normals: convex polygon or ellipse)."""
    from pushpose.geometry import EllipseShape

    if isinstance(shape, EllipseShape):
        a, b = shape.a, shape.b
        xs = (np.arange(n) + 0.5) / n * 2 * a - a
        ys = (np.arange(n) + 0.5) / n * 2 * b - b
        X, Y = np.meshgrid(xs, ys)
        inside = (X / a) ** 2 + (Y / b) ** 2 <= 1.0
        dA = (2 * a / n) * (2 * b / n)
    else:
        v = np.asarray(shape.vertices)
        lo, hi = v.min(axis=0), v.max(axis=0)
        xs = lo[0] + (np.arange(n) + 0.5) / n * (hi[0] - lo[0])
        ys = lo[1] + (np.arange(n) + 0.5) / n * (hi[1] - lo[1])
        X, Y = np.meshgrid(xs, ys)
        inside = np.ones_like(X, dtype=bool)
        for k in range(len(v)):
            p, q = v[k], v[(k + 1) % len(v)]
            inside &= (q[0] - p[0]) * (Y - p[1]) - (q[1] - p[1]) * (X - p[0]) >= 0.0
        dA = (hi[0] - lo[0]) / n * (hi[1] - lo[1]) / n
    vx = vbx - w * Y
    vy = vby + w * X
    sp = np.hypot(vx, vy)
    ok = inside & (sp > 0)
    return float(np.sum((X * vy - Y * vx)[ok] / sp[ok]) * dA)


#: Relative agreement of the compiled friction torque with the dense midpoint grid. The grid
#: errs by O(h) in the boundary cells and near the rotation centre (h = 1/1500 of the box);
#: measured 7e-5 (hexagon) and 1e-4 (ellipse), so 1e-3 (ten times the worst) fails only on
#: a wrong integral, not on the grid's own error.
FRICTION_RTOL = 1e-3
_N_FRICTION = 20000


def _friction_case(shape_fn):
    def setup():
        from numba import njit

        from pushpose.analytic.friction import friction_data, friction_kernel

        @njit(cache=False)
        def loop(kind, verts, pts, w, radius, gx, gw, vbx, vby, omega, n):
            acc = 0.0
            for i in range(n):
                # vary the velocity field a little so nothing is hoisted out of the loop
                f = friction_kernel(kind, verts, pts, w, radius, gx, gw, vbx + 1e-9 * i, vby, omega)
                acc += f[2]
            return acc

        shape = shape_fn()
        d = friction_data(shape)
        # rotation centre inside the body: the near-field closed form, the costly branch
        args = (d.kind, d.verts, d.area_pts, d.area_w, d.radius, d.gl_x, d.gl_w, 0.01, -0.004, 1.0)
        loop(*args, 10)
        ref = _dense_torque(shape, 0.01, -0.004, 1.0)

        def check(acc: float) -> str:
            mean = acc / _N_FRICTION
            if not abs(mean - ref) <= FRICTION_RTOL * abs(ref):
                raise CheckFailed(f"friction torque {mean:.6e} m^3, dense grid {ref:.6e} m^3")
            return f"torque within {abs(mean / ref - 1):.1e} (rel) of a 1500^2 midpoint grid"

        return (lambda: loop(*args, _N_FRICTION)), check

    return setup


def _hexagon():
    from pushpose.geometry import PolygonShape

    return PolygonShape.from_listed(
        np.array([[np.cos(k * np.pi / 3), np.sin(k * np.pi / 3)] for k in range(6)]) * 0.05
    )


def _ellipse():
    from pushpose.geometry import EllipseShape

    return EllipseShape(0.06, 0.035)


case("friction_polygon_eval", runs=15, per=_N_FRICTION, paper_s=0.15)(_friction_case(_hexagon))
case("friction_ellipse_eval", runs=15, per=_N_FRICTION, paper_s=2.0)(_friction_case(_ellipse))


# ---------------------------------------------------------------- pushes


#: The default-accuracy push against one at rtol 1e-12: the analytic model's accuracy
#: bound at its defaults is 1e-4 deg (tests/test_dynamics.py asserts it).
PUSH_U_TOL_DEG = 1e-4


@case("push_analytic", runs=20, warmup=2)
def _push_analytic():
    import pushpose

    sc = triangle()
    backend = pushpose.make_backend("analytic")
    ref = pushpose.make_backend("analytic", rtol=1e-12, atol=1e-14).run(sc)

    def check(traj) -> str:
        du = float(np.nanmax(np.abs(np.asarray(traj.u) - np.asarray(ref.u))))
        if not du <= PUSH_U_TOL_DEG:
            raise CheckFailed(f"push_analytic: u differs by {du:.3g} deg from the rtol 1e-12 push")
        return f"u within {du:.1e} deg of an rtol 1e-12 push"

    return (lambda: backend.run(sc)), check


def _engine_case(name: str):
    def setup():
        import pushpose
        from pushpose.studies.compare import agreement

        sc = triangle()
        backend = pushpose.make_backend(name)
        ref = pushpose.simulate(sc, "analytic").to_dataframe()
        tol = _u_tolerance(sc, name)

        def check(traj) -> str:
            u = agreement(ref, traj.to_dataframe())["u_max_deg"]
            if not u <= tol:
                raise CheckFailed(f"push_{name}: u_max {u:.3g} deg against analytic, tolerance {tol:g}")
            return f"u_max {u:.3f} deg against analytic (tolerance {tol:g})"

        return (lambda: backend.run(sc)), check

    return setup


case("push_mujoco", runs=10)(_engine_case("mujoco"))
case("push_pymunk", runs=10)(_engine_case("pymunk"))


# ---------------------------------------------------------------- sensing


def _sensing_query():
    import pushpose

    sc = triangle()
    truth = pushpose.simulate(sc, "analytic")
    i1, i2 = len(truth) // 2, len(truth) - 1
    contacts = [(float(truth.t[i1]), float(truth.u[i1])), (float(truth.t[i2]), float(truth.u[i2]))]
    return sc, contacts


def _sense_check(sc, label: str):
    from pushpose.analytic.sensing import POSE_TOLERANCE_M

    s0 = sc.start.s0

    def check(res) -> str:
        if res.status != "unique" or abs(res.candidates[0].s0 - s0) > POSE_TOLERANCE_M:
            got = [round(c.s0, 6) for c in res.candidates]
            raise CheckFailed(f"{label}: {res.status} {got}, the push started at s0 = {s0}")
        return f"unique s0 within {abs(res.candidates[0].s0 - s0):.1e} m of the true start"

    return check


@case("sense_direct", runs=10, paper_s=65 * 3600 / 105)  # one frictional polygon test (65 h / 105)
def _sense_direct():
    from pushpose.analytic.sensing import sense

    sc, contacts = _sensing_query()
    return (lambda: sense(sc, contacts)), _sense_check(sc, "sense_direct")


@case("table_build", runs=5)
def _table_build():
    from pushpose.analytic.model import build_model
    from pushpose.analytic.sensing import sense_model
    from pushpose.analytic.table import table_for

    sc, contacts = _sensing_query()
    model = build_model(sc)
    internal = [(t, float(model.finger.u_internal(u))) for t, u in contacts]
    check_answer = _sense_check(sc, "table_build")

    def check(table) -> str:
        return "the built table senses: " + check_answer(sense_model(model, internal, table=table))

    return (lambda: table_for(model, cache=False)), check


@case("sense_table", runs=20, warmup=2)
def _sense_table():
    from pushpose.analytic.model import build_model
    from pushpose.analytic.table import sense_with_table, table_for

    sc, contacts = _sensing_query()
    tmp = tempfile.mkdtemp(prefix="pushpose-bench-")
    os.environ["PUSHPOSE_CACHE"] = tmp
    table = table_for(build_model(sc))
    return (lambda: sense_with_table(sc, contacts, table=table)), _sense_check(sc, "sense_table")


@case("sense_trace", runs=20, warmup=2)
def _sense_trace():
    """One trace query (100 readings at 10 ms, sigma = 1 deg, seeded noise) on the Figure 5
    triangle from a warm table: ``pushpose.analytic.trace.sense_trace``."""
    from pushpose.analytic.batch import push_many
    from pushpose.analytic.model import build_model
    from pushpose.analytic.sensing import POSE_TOLERANCE_M
    from pushpose.analytic.table import table_for
    from pushpose.analytic.trace import sense_trace

    sc = triangle()
    model = build_model(sc)
    os.environ["PUSHPOSE_CACHE"] = tempfile.mkdtemp(prefix="pushpose-bench-")
    table = table_for(model)
    times = np.linspace(0.01, 1.0, 100)
    pushed = push_many(model, np.array([sc.start.s0]), np.concatenate([[0.0], times]))
    u = np.degrees(pushed.u[0, 1:]) + np.random.default_rng(0).normal(0.0, 1.0, len(times))
    s0 = sc.start.s0

    def check(res) -> str:
        near = [abs(c.s0 - s0) for c in res.candidates]
        if res.status == "none" or not near or min(near) > POSE_TOLERANCE_M:
            raise CheckFailed(f"sense_trace: {res.status}, no candidate near the true s0 = {s0}")
        return f"{res.status}; a candidate within {min(near):.1e} m of the true start"

    return (lambda: sense_trace(sc, times, u, sigma=1.0, table=table)), check


@case("report_61_samples", runs=3, warmup=0)
def _report_61():
    """The comparison report of a 61-sample sweep (the synthetic pushes of
    tests/test_report.py; the test checks its content and size, this times it)."""
    sys.path.insert(0, str(ROOT / "tests"))
    from test_report import make_inputs

    from pushpose.reports import build_report

    inputs = make_inputs(61)
    out = Path(tempfile.mkdtemp(prefix="pushpose-bench-"))

    def check(_) -> str:
        page = out / "index.html"
        if not page.is_file() or page.stat().st_size == 0:
            raise CheckFailed("report_61_samples: no index.html written")
        return f"index.html written ({page.stat().st_size / 2**20:.2f} MiB)"

    return (lambda: build_report(out, *inputs)), check


# ---------------------------------------------------------------- cold starts


@case("cold_start_simulate", runs=5)
def _cold_simulate():
    import pushpose

    sc_path = ROOT / "scenarios" / "hexagon.toml"
    ref = pushpose.simulate(pushpose.load_scenario(sc_path), "analytic")
    out = Path(tempfile.mkdtemp(prefix="pushpose-bench-")) / "o.csv"
    cmd = [sys.executable, "-m", "pushpose.cli", "simulate", str(sc_path), "--out", str(out), "--quiet"]

    def run():
        out.unlink(missing_ok=True)
        subprocess.run(cmd, check=True)
        return out

    def check(path: Path) -> str:
        import csv

        with path.open() as fh:
            rows = list(csv.DictReader(fh))
        du = abs(float(rows[-1]["u"]) - float(ref.u[-1]))
        if len(rows) != len(ref) or not du <= 1e-9:
            raise CheckFailed(f"cold_start_simulate: {len(rows)} rows, final u off by {du:.3g} deg")
        return f"{len(rows)} rows, final u equal to the in-process push ({du:.0e} deg)"

    return run, check


@case("cold_start_import", runs=5)
def _cold_import():
    cmd = [sys.executable, "-c", "import pushpose; print(pushpose.__version__)"]

    def check(proc) -> str:
        import pushpose

        if proc.stdout.strip() != pushpose.__version__:
            raise CheckFailed(f"cold_start_import printed {proc.stdout!r}")
        return "imported, version printed"

    return (lambda: subprocess.run(cmd, check=True, capture_output=True, text=True)), check


# ---------------------------------------------------------------- Table 1


def _expected():
    """tests/table1_expected.py: the small Table 1's rows and the bounds its ratios obey."""
    sys.path.insert(0, str(ROOT / "tests"))
    import table1_expected

    return table1_expected


@case("table1_small", runs=3)
def _table1_small():
    from pushpose.studies.table1 import run_table1

    expected = _expected()

    def run():
        with tempfile.TemporaryDirectory() as tmp:
            return run_table1(
                tmp, seed=expected.SMALL_SEED, counts=expected.SMALL_COUNTS, workers=2, progress=False
            )

    def check(table) -> str:
        try:
            expected.check_small_table1(table)
        except AssertionError as exc:
            raise CheckFailed(f"table1_small: {exc}") from exc
        ratios = ", ".join(f"{r['type']} {r['successes']}/{r['tests']}" for _, r in table.iterrows())
        return f"ratios within tests/table1_expected.py's bounds: {ratios}"

    return run, check


@case(
    "table1_full_run",
    runs=1,
    warmup=0,
    optional=True,
    paper_s=1000 * 1.11 * 60 + 1000 * 1.51 * 60 + 200 * 5.06 * 60 + 65 * 3600,
)
def _table1_full():
    """The whole ``pushpose table1`` (paper rows only, as the paper ran) in a fresh process:
    wall time, and the peak of the summed resident memory of its process tree (client,
    scheduler, workers), sampled every 50 ms."""
    import pandas as pd
    import psutil

    from pushpose.analytic.generators import ROWS

    def run():
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [sys.executable, "-m", "pushpose.cli", "table1", "--out", tmp, "--quiet"]
            for row, spec in ROWS.items():
                cmd += ["--tests", f"{row}={spec[3]}"]
            proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            root = psutil.Process(proc.pid)
            peak = 0
            while proc.poll() is None:
                try:
                    procs = [root, *root.children(recursive=True)]
                    peak = max(peak, sum(p.memory_info().rss for p in procs if p.is_running()))
                except psutil.Error:
                    pass
                time.sleep(0.05)
            if proc.returncode != 0:
                raise RuntimeError("table1 failed")
            table = pd.read_csv(Path(tmp) / "table1.csv")
        return {"table": table, "extra": {"peak_memory_mb": peak / 2**20}}

    def check(result) -> str:
        bad = result["table"][result["table"]["success_ratio"] < 0.8]
        if len(bad):
            raise CheckFailed(f"table1_full_run: success ratio below 0.8 on {list(bad['type'])}")
        return "every row's success ratio >= 0.8 (the paper's lowest is 0.895)"

    return run, check


# ---------------------------------------------------------------- driver


def ratios(results: dict[str, dict]) -> dict[str, float]:
    med = {k: v["median_s"] for k, v in results.items()}
    pairs = {
        "mujoco_over_analytic": ("push_mujoco", "push_analytic"),
        "pymunk_over_analytic": ("push_pymunk", "push_analytic"),
        "sense_direct_over_table": ("sense_direct", "sense_table"),
    }
    return {k: med[a] / med[b] for k, (a, b) in pairs.items() if a in med and b in med}


def main(argv: list[str] | None = None) -> int:
    import pushpose
    from pushpose.atomic import atomic_write_text

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="+", metavar="NAME", help="run only these cases")
    ap.add_argument("--skip", nargs="+", metavar="NAME", default=[], help="skip these cases")
    ap.add_argument("--table1-full", action="store_true", help="also time the whole pushpose table1")
    ap.add_argument("--no-table1", action="store_true", help="skip the Table 1 cases")
    ap.add_argument("--out", type=Path, default=OUT_DIR, help="folder of results.json and history.jsonl")
    args = ap.parse_args(argv)
    names = args.only or [
        n for n, c in CASES.items() if not c.optional or (n == "table1_full_run" and args.table1_full)
    ]
    unknown = [n for n in [*names, *args.skip] if n not in CASES]
    if unknown:
        print(f"bench: unknown case(s) {', '.join(unknown)} (known: {', '.join(CASES)})", file=sys.stderr)
        return 2
    names = [n for n in names if n not in args.skip and not (args.no_table1 and n.startswith("table1"))]

    started = dt.datetime.now(dt.UTC).isoformat(timespec="seconds")
    commit = checkout_commit(ROOT)  # the code that runs, before anything can change it
    load0 = os.getloadavg()[0]
    results: dict[str, dict] = {}
    for name in names:
        try:
            results[name] = run_case(CASES[name])
        except CheckFailed as exc:
            print(f"bench: check failed, nothing written: {exc}", file=sys.stderr)
            return 1
        r = results[name]
        print(f"{name:<24}{_fmt(r['median_s']):>12}{_fmt(r['iqr_s']):>11}  {r['check']}", flush=True)

    payload = {
        "started": started,
        "commit": commit,
        "command": " ".join(["python", "benchmarks/bench.py", *(argv if argv is not None else sys.argv[1:])]),
        "results": results,
        "ratios": ratios(results),
        "paper_s": {n: CASES[n].paper_s for n in results if CASES[n].paper_s is not None},
        "machine": {
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "python": sys.version.split()[0],
            # 1-min load average at the start and the end: other work sharing the machine
            "load_average": [load0, os.getloadavg()[0]],
        },
        "pushpose": pushpose.__version__,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    line = json.dumps(payload) + "\n"
    with (args.out / HISTORY.name).open("a", encoding="utf-8") as fh:
        fh.write(line)
        fh.flush()
        os.fsync(fh.fileno())
    atomic_write_text(args.out / OUT.name, json.dumps(payload, indent=1) + "\n")
    for key, value in payload["ratios"].items():
        print(f"{key:<24}{value:>11.1f}x")
    print(f"-> {args.out / OUT.name} (and a line in {HISTORY.name})")
    return 0


def _fmt(seconds: float | None) -> str:
    if seconds is None or (isinstance(seconds, float) and math.isnan(seconds)):
        return "-"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.2f} us"
    if seconds < 1:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds:.2f} s"


if __name__ == "__main__":
    sys.exit(main())
