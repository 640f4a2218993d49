"""Exploratory measurement beside the trace study (issue 14, MuJoCo's "never confidently
wrong"): does a correlated model-error term in the likelihood stop the wrong unique answers
that MuJoCo's own error (a smooth drift from the analytic model over the push) causes,
without harming analytic data or the calibration of s0_std?

The term: reading errors with covariance C = sigma^2 I + tau^2 G G^T, G (k, q) a drift
basis of the reading times (``lin``: t / T; ``quad``: t / T and (t / T)^2; both zero at
t = 0, where u0 is known), i.e. a drift u_err(t) = G a with a ~ N(0, tau^2 I) marginalised
analytically. By Woodbury, r^T C^-1 r = (|r|^2 - (G^T r)^T (sigma^2 / tau^2 I + G^T G)^-1
(G^T r)) / sigma^2; log det C does not depend on s0. tau = 0 is the project's likelihood.

The observer is the study's ideal observer in s0 (exact pushes on a grid, here every
0.02 mm, each grid optimum refined by a parabola through its neighbours), with the same
tests (99 % likelihood ratio, 99.9 % goodness of fit with k - 1 degrees of freedom) and the
same outcomes; on the committed sweeps it is wrong on MuJoCo data as often as the trace
sensing (9 and 9 of 183 at sigma 0.5 deg, ``sweeps.csv``). Data: the Figure 5 triangle's
61 starts, analytic and MuJoCo (default) pushes, the sweep's noise draws (sigma 0: one
trace, sensed with the study's 0.1 deg floor; 0.5 and 1 deg: 3 draws). s0_std from the
parabola's curvature; "within 2 std": |s0 error| <= 2 s0_std over unique answers. Run from
the repository root:

    .venv/bin/python reports/trace/model_error_eval.py > reports/trace/model_error_eval.txt
"""

from __future__ import annotations

import math
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from pushpose.analytic.batch import push_many
from pushpose.analytic.model import build_model
from pushpose.analytic.sensing import pose_distance, scan_grid
from pushpose.analytic.trace import gof_limit, grid_optima, lr_threshold
from pushpose.studies.trace_study import (
    SIGMA_FLOOR_DEG,
    _load,
    _outcome,
    analytic_trace,
    engine_trace,
    noisy,
    output_times,
)

SPACING = 2e-5
TAUS_DEG = (0.0, 0.03, 0.067, 0.1, 0.2)
SIGMAS = (0.0, 0.5, 1.0)
REPS = 3
CACHE = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("reports/trace/pushes")


def basis(times: np.ndarray, T: float, kind: str) -> np.ndarray:
    x = times / T
    return x[:, None] if kind == "lin" else np.stack([x, x * x], axis=1)


class Observer:
    def __init__(self, model, times):
        self.model = model
        self.s0, self.piece = scan_grid(model, 1.0 / SPACING)
        b = push_many(model, self.s0, np.concatenate([[0.0], times]))
        self.U = b.u[:, 1:]
        self.poses = np.column_stack([b.x[:, 0], b.y[:, 0], np.degrees(b.theta[:, 0])])

    def observe(self, u_deg, sigma_deg, tau_deg, G):
        k = len(u_deg)
        sig, tau = math.radians(sigma_deg), math.radians(tau_deg)
        R = self.U[:, :k] - np.radians(u_deg)
        quad = np.sum(R * R, axis=1)
        if tau > 0:
            A = np.linalg.inv((sig / tau) ** 2 * np.eye(G.shape[1]) + G.T @ G)
            GR = R @ G
            quad = quad - np.einsum("ni,ij,nj->n", GR, A, GR)
        ll = np.where(np.isfinite(quad), -0.5 * quad / sig**2, -np.inf)
        opt = grid_optima(ll, self.piece)
        if opt.size == 0:
            return "none", [], []
        found = []
        for i in opt:
            s, v, std, pose = self.s0[i], ll[i], math.inf, self.poses[i]
            if 0 < i < len(ll) - 1 and self.piece[i - 1] == self.piece[i] == self.piece[i + 1]:
                a, b, c = ll[i - 1], ll[i], ll[i + 1]
                curv = (a - 2 * b + c) / SPACING**2
                if np.isfinite(curv) and curv < 0:
                    d = 0.5 * (a - c) / (a - 2 * b + c)
                    s, v, std = s + d * SPACING, b - 0.25 * (a - c) * d, math.sqrt(-1 / curv)
                    j = i + (1 if d > 0 else -1)
                    pose = self.poses[i] + abs(d) * (self.poses[j] - self.poses[i])
            found.append((v, s, std, tuple(pose)))
        found.sort(key=lambda f: -f[0])
        merged = []
        for f in found:
            if not any(
                pose_distance(f[3], m[3], 1)[0] <= 5e-4 and pose_distance(f[3], m[3], 1)[1] <= 0.5
                for m in merged
            ):
                merged.append(f)
        best = merged[0]
        keep = [m for m in merged if 2 * (best[0] - m[0]) <= lr_threshold()]
        if -2 * best[0] > gof_limit(k, 1):
            return "none", keep[:1], keep[:1]
        return ("unique" if len(keep) == 1 else "ambiguous"), [m[3] for m in keep], keep


def main() -> None:
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    t0 = time.perf_counter()
    tri = _load("figure5-triangle")
    base = replace(tri, sweep=None)
    values = [v for v, _ in tri.samples()]
    model = build_model(base)
    times = output_times(base)
    T = base.duration
    ref = analytic_trace(model, values, times)
    data = {
        "analytic": ref,
        "mujoco": [engine_trace(base.replace_value("start.s0", v), "mujoco", CACHE) for v in values],
    }
    obs = Observer(model, times)
    print(f"commit {commit}; figure5-triangle, {len(values)} starts, s0 grid every {1e3 * SPACING:g} mm")
    # the shape of MuJoCo's error: the share of |e|^2 along each drift basis
    for kind in ("lin", "quad"):
        shares, rms = [], []
        for tr, rf in zip(data["mujoco"], ref, strict=True):
            n = min(len(tr.t), len(rf.t))
            if n < 3:
                continue
            e = np.radians(tr.u[:n] - rf.u[:n])
            G = basis(times[:n], T, kind)
            proj = G @ np.linalg.lstsq(G, e, rcond=None)[0]
            shares.append(float(proj @ proj / (e @ e)))
            rms.append(math.degrees(math.sqrt(float(np.mean(e * e)))))
        print(
            f"MuJoCo error along {kind}: median share of |e|^2 {np.median(shares):.3f} "
            f"(quartiles {np.quantile(shares, 0.25):.3f}-{np.quantile(shares, 0.75):.3f}); "
            f"median RMS {np.median(rms):.3f} deg"
        )
    print()
    print(
        "| data | sigma_deg | basis | tau_deg | traces | success | ambiguous | wrong | none "
        "| unique within 2 std |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, traces in data.items():
        for sigma in SIGMAS:
            for kind in ("lin", "quad"):
                for tau in TAUS_DEG:
                    if tau == 0 and kind == "quad":
                        continue
                    counts = dict.fromkeys(("success", "ambiguous", "wrong", "none", "no_data"), 0)
                    within, unique = 0, 0
                    for s0, tr in zip(values, traces, strict=True):
                        x, y, th = build_model(base, s0=s0).pose0
                        truth = (float(x), float(y), math.degrees(th))
                        for rep in range(REPS if sigma > 0 else 1):
                            if tr.status != "ok" or not len(tr.t):
                                counts["no_data"] += 1
                                continue
                            u = noisy(tr.u, sigma, 0, base.name, f"{s0:.9f}", name, rep, f"{T:g}")
                            G = basis(tr.t, T, kind)
                            status, poses, keep = obs.observe(u, max(sigma, SIGMA_FLOOR_DEG), tau, G)
                            outcome, _ = _outcome(status, poses, truth, 1)
                            counts[outcome] += 1
                            if status == "unique":
                                unique += 1
                                within += abs(keep[0][1] - s0) <= 2 * keep[0][2]
                    n = sum(counts.values())
                    label = kind if tau > 0 else "-"
                    print(
                        f"| {name} | {sigma:g} | {label} | {tau:g} | {n} | {counts['success']} "
                        f"| {counts['ambiguous']} | {counts['wrong']} | {counts['none']} "
                        f"| {within / unique if unique else math.nan:.3f} of {unique} |"
                    )
    print(f"\nwall {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
