"""The benchmark suite: ``make bench`` -> reports/bench/results.json and a table.

Every figure is the median of repeated runs, in seconds, with its spread (interquartile
range, min, max), all measured in this one run so the ratios compare like with like.
Compiled code is warmed up first; the cold start of ``pushpose simulate`` in a fresh
process is measured separately (``cold_start_simulate``, with the compile cache warm, and
``cold_start_import`` for ``import pushpose``).
"""

from __future__ import annotations

import dataclasses
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from numba import njit

import pushpose
from pushpose.analytic.friction import friction_data, friction_kernel
from pushpose.analytic.model import build_model
from pushpose.analytic.sensing import sense
from pushpose.analytic.table import sense_with_table, table_for
from pushpose.atomic import atomic_write_text
from pushpose.geometry import EllipseShape, PolygonShape

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "reports" / "bench" / "results.json"

#: The paper's timings on a Sparcstation 20, where they exist (s).
PAPER = {
    "friction_polygon_eval": 0.15,
    "friction_ellipse_eval": 2.0,
    "sense_direct": 65 * 3600 / 105,  # one frictional polygon test (65 h for 105 tests)
    "table1_full_run": 1000 * 1.11 * 60 + 1000 * 1.51 * 60 + 200 * 5.06 * 60 + 65 * 3600,
}


def stats(samples: list[float]) -> dict[str, float]:
    q = np.percentile(samples, [25, 75])
    return {
        "median_s": statistics.median(samples),
        "iqr_s": float(q[1] - q[0]),
        "min_s": min(samples),
        "max_s": max(samples),
        "runs": len(samples),
    }


def repeat(fn, runs: int, warmup: int = 1) -> dict[str, float]:
    for _ in range(warmup):
        fn()
    out = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return stats(out)


@njit(cache=True)
def _friction_loop(kind, verts, pts, w, radius, gx, gw, vbx, vby, omega, n):
    acc = 0.0
    for i in range(n):
        # vary the velocity field a little so nothing is hoisted out of the loop
        f = friction_kernel(kind, verts, pts, w, radius, gx, gw, vbx + 1e-9 * i, vby, omega)
        acc += f[2]
    return acc


def friction_eval(shape) -> dict[str, float]:
    """One friction-integral evaluation inside a compiled loop (rotation centre inside the
    body: the near-field closed form / graded boundary rule, the costly branch)."""
    d = friction_data(shape)
    args = (d.kind, d.verts, d.area_pts, d.area_w, d.radius, d.gl_x, d.gl_w, 0.01, -0.004, 1.0)
    n = 20000
    _friction_loop(*args, 10)
    res = repeat(lambda: _friction_loop(*args, n), runs=15)
    return {k: (v / n if k.endswith("_s") else v) for k, v in res.items()}


def table1_peak_memory() -> dict[str, float]:
    """The whole ``pushpose table1`` run in a fresh process: wall time, and the peak of the
    summed resident memory of its whole process tree (client, scheduler, workers), sampled
    every 50 ms."""
    import psutil

    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "pushpose.cli", "table1", "--out", tmp, "--quiet"]
        t0 = time.perf_counter()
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
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise RuntimeError("table1 failed")
    return {
        "median_s": wall,
        "iqr_s": 0.0,
        "min_s": wall,
        "max_s": wall,
        "runs": 1,
        "peak_memory_mb": peak / 2**20,
    }


def triangle() -> pushpose.Scenario:
    sc = pushpose.load_scenario(ROOT / "scenarios" / "figure5-triangle.toml")
    return dataclasses.replace(sc, sweep=None).replace_value("start.s0", 0.08)


def main() -> int:
    results: dict[str, dict] = {}
    hexagon = PolygonShape.from_listed(
        np.array([[np.cos(k * np.pi / 3), np.sin(k * np.pi / 3)] for k in range(6)]) * 0.05
    )
    results["friction_polygon_eval"] = friction_eval(hexagon)
    results["friction_ellipse_eval"] = friction_eval(EllipseShape(0.06, 0.035))

    sc = triangle()
    backends = {name: pushpose.make_backend(name) for name in ("analytic", "mujoco", "pymunk")}
    results["push_analytic"] = repeat(lambda: backends["analytic"].run(sc), runs=20, warmup=2)
    results["push_mujoco"] = repeat(lambda: backends["mujoco"].run(sc), runs=10)
    results["push_pymunk"] = repeat(lambda: backends["pymunk"].run(sc), runs=10)

    # sensing: one frictional polygon query, direct and from a warm table
    truth = pushpose.simulate(sc, "analytic")
    i1, i2 = len(truth) // 2, len(truth) - 1
    contacts = [(float(truth.t[i1]), float(truth.u[i1])), (float(truth.t[i2]), float(truth.u[i2]))]
    results["sense_direct"] = repeat(lambda: sense(sc, contacts), runs=10)
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["PUSHPOSE_CACHE"] = tmp
        model = build_model(sc)
        results["table_build"] = repeat(lambda: table_for(model, cache=False), runs=5)
        table = table_for(model)
        results["sense_table"] = repeat(
            lambda: sense_with_table(sc, contacts, table=table), runs=20, warmup=2
        )

    # the comparison report of a 61-sample sweep (the synthetic pushes of tests/test_report.py);
    # the test checks its size, this measures its time
    sys.path.insert(0, str(ROOT / "tests"))
    from test_report import make_inputs

    from pushpose.reports import build_report

    inputs = make_inputs(61)
    with tempfile.TemporaryDirectory() as tmp:
        results["report_61_samples"] = repeat(lambda: build_report(Path(tmp), *inputs), runs=3, warmup=0)

    # cold starts in fresh processes (compile caches warm, as after the first run)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "o.csv"
        cmd = [
            sys.executable,
            "-m",
            "pushpose.cli",
            "simulate",
            str(ROOT / "scenarios" / "hexagon.toml"),
            "--out",
            str(out),
            "--quiet",
        ]
        results["cold_start_simulate"] = repeat(lambda: subprocess.run(cmd, check=True), runs=5)
        imp = [sys.executable, "-c", "import pushpose"]
        results["cold_start_import"] = repeat(lambda: subprocess.run(imp, check=True), runs=5)

    if "--no-table1" not in sys.argv:
        results["table1_full_run"] = table1_peak_memory()

    med = {k: v["median_s"] for k, v in results.items()}
    ratios = {
        "mujoco_over_analytic": med["push_mujoco"] / med["push_analytic"],
        "pymunk_over_analytic": med["push_pymunk"] / med["push_analytic"],
        "sense_direct_over_table": med["sense_direct"] / med["sense_table"],
    }
    payload = {
        "results": results,
        "ratios": ratios,
        "paper_s": PAPER,
        "machine": {
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "python": sys.version.split()[0],
        },
        "pushpose": pushpose.__version__,
        **results,
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(OUT, json.dumps(payload, indent=1) + "\n")

    print(f"{'benchmark':<24}{'median':>12}{'IQR':>11}{'paper':>11}{'paper/ours':>12}")
    for key, r in results.items():
        paper = PAPER.get(key)
        p = f"{paper:>10.3g}s" if paper else f"{'':>11}"
        ratio = f"{paper / r['median_s']:>11.3g}x" if paper else ""
        mem = f"   peak memory {r['peak_memory_mb']:.0f} MB" if "peak_memory_mb" in r else ""
        print(f"{key:<24}{_fmt(r['median_s']):>12}{_fmt(r['iqr_s']):>11}{p}{ratio}{mem}")
    for key, value in ratios.items():
        print(f"{key:<24}{value:>11.1f}x")
    print(f"-> {OUT}")
    return 0


def _fmt(seconds: float) -> str:
    if seconds < 1e-3:
        return f"{seconds * 1e6:.2f} us"
    if seconds < 1:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds:.2f} s"


if __name__ == "__main__":
    sys.exit(main())
