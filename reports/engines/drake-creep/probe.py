"""Where heldout-06[0]'s remaining du comes from: the edge roll, the vertex arrival, the vertex stick.

One Drake push of one sample against the analytic model, at Drake backend settings
(``--set key=value``) and, optionally, a plant-wide stiction tolerance (``--stiction V``,
m/s) or SAP near-rigid threshold (``--near-rigid X``) that the backend does not expose: the
probe wraps ``MultibodyPlantConfig`` in ``pushpose.engines.drake.model`` before the model is
built (one value per process: the model cache does not key on it). Prints one JSON line:

* ``u_max_deg`` / ``t_max``: the gate's metric on the scenario's own 10 ms grid;
* ``cpu_s``: process CPU time of the Drake push on that grid (build included, one per
  process; ``cpu_push_s`` a second identical push, the model cached);
* on a 1 ms grid (the same Drake steps; rows only read): ``t_arrive_a`` / ``t_arrive_e``
  (first row whose contact point is at or past the vertex the analytic finger ends on),
  ``du_arrive`` (Drake's u one row after its arrival, the step that reaches the vertex done,
  minus the analytic u at the analytic arrival), ``creep_deg`` (Drake's u at the end minus
  that; ``du_arrive + creep_deg`` is the end du on a push that ends there), and
  ``slip_stick_mps`` (r |du_e/dt| over 0.85-0.95 s, the vertex's slip on the finger);
* the edge roll: ``ds_edge_m`` (Drake's s minus the analytic s at 0.75 s, both on the edge),
  ``slip_edge_mps`` its mean rate over 0.3-0.75 s (rolling without slip keeps it 0);
* ``ratio_a`` / ``ratio_e``: |f_t| / (mu_c f_n) at 0.6 s (edge) and 0.9 s (vertex),
  analytic and Drake.

Run: .venv/bin/python reports/engines/drake-creep/probe.py SCENARIO SAMPLE [--set k=v ...]
       [--stiction V] [--near-rigid X] [--label NAME]
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import sys
import time

import numpy as np
import pandas as pd

import pushpose
from pushpose.studies.compare import agreement

#: the fine read-out grid, s (Drake's step is the largest one not above dt that divides it)
FINE_DT = 1e-3


def _value(text: str):
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def patch_config(stiction: float | None, near_rigid: float | None) -> None:
    """Make the Drake model builder's plant config carry these (None: Drake's defaults)."""
    import pushpose.engines.drake.model as model

    extra = {}
    if stiction is not None:
        extra["stiction_tolerance"] = stiction
    if near_rigid is not None:
        extra["sap_near_rigid_threshold"] = near_rigid
    if extra:
        model.MultibodyPlantConfig = functools.partial(model.MultibodyPlantConfig, **extra)


def sample_scenario(path: str, sample: int):
    sc = pushpose.load_scenario(path)
    if sc.sweep is not None:
        sc = sc.replace_value(sc.sweep.parameter, float(sc.sweep.values[sample]))
    return sc


def _at(df: pd.DataFrame, t: float, col: str) -> float:
    k = int(np.argmin(np.abs(df["t"].to_numpy() - t)))
    return float(df[col].iloc[k])


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario")
    ap.add_argument("sample", type=int)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--stiction", type=float, default=None)
    ap.add_argument("--near-rigid", type=float, default=None)
    ap.add_argument("--label", default="")
    ap.add_argument("--csv", default=None, help="write the 1 ms rows of both here")
    a = ap.parse_args(argv)
    patch_config(a.stiction, a.near_rigid)
    settings = {k: _value(v) for k, v in (s.split("=", 1) for s in a.set)}
    sc = sample_scenario(a.scenario, a.sample)
    r = float(sc.finger.radius)
    mu_c = float(sc.contact.mu)
    out: dict = {"label": a.label, "settings": settings, "stiction": a.stiction, "near_rigid": a.near_rigid}
    ref = pushpose.simulate(sc, "analytic").to_dataframe()
    backend = pushpose.make_backend("drake", **settings)
    t0 = time.process_time()
    try:
        traj = backend.run(sc)
    except Exception as exc:  # a failed push is a row, never a skip
        out |= {"error": str(exc)[:300], "cpu_s": time.process_time() - t0}
        print(json.dumps(out))
        return 0
    out["cpu_s"] = time.process_time() - t0
    t0 = time.process_time()
    backend.run(sc)
    out["cpu_push_s"] = time.process_time() - t0
    eng = traj.to_dataframe()
    err = agreement(ref, eng)
    m = ref.merge(eng, on="t", suffixes=("_a", "_e"))
    both = (m["contact_a"] != "none") & (m["contact_e"] != "none")
    du = np.where(both, np.abs(m["u_e"] - m["u_a"]), -1.0)
    k = int(np.argmax(du))
    out |= {k2: err[k2] for k2 in ("u_max_deg", "theta_end_deg", "contact_mismatch_fraction")}
    out["t_max"] = float(m["t"][k])
    out["du_end"] = float(m["u_e"].iloc[-1] - m["u_a"].iloc[-1])
    out["penetration_max_m"] = float(traj.meta["penetration_max_m"])

    # the 1 ms grid
    step = float(backend.settings_for(sc)["dt"])
    fine = sc.replace_value("output.dt", max(FINE_DT, step))  # a row every step at least
    fa = pushpose.simulate(fine, "analytic").to_dataframe()
    fe = backend.run(fine).to_dataframe()
    f = fa.merge(fe, on="t", suffixes=("_a", "_e"))
    # the vertex the analytic finger ends on, as a distance along the boundary from it
    s_end = float(f["s_a"].iloc[-1])
    perim = float(pushpose.geometry.make_object(sc.object, file=sc.source).perimeter)

    def signed(s: pd.Series) -> np.ndarray:  # from that vertex along the boundary, (-P/2, P/2]
        d = np.mod(s.to_numpy() - s_end, perim)
        return np.where(d > 0.5 * perim, d - perim, d)

    t = f["t"].to_numpy()
    da, de = signed(f["s_a"]), signed(f["s_e"])
    ia = int(np.argmax(np.abs(da) < 1e-7))
    side = math.copysign(1.0, da[max(ia - 1, 0)])  # the side the analytic contact comes from
    # Drake's read-out point at a vertex sits a few um past it (the witness midpoint, half the
    # depth off the boundary): arrived once the point is no longer on the approach side
    arrived = side * de < 1e-7
    ie = int(np.argmax(arrived)) if np.any(arrived) else -1
    out["t_arrive_a"] = float(t[ia])
    out["t_arrive_e"] = float(t[ie]) if ie >= 0 else None
    if ie >= 0:
        j = min(ie + 1, len(f) - 1)  # row ie is read before the step that reaches the vertex
        out["du_arrive"] = float(f["u_e"].iloc[j] - f["u_a"].iloc[ia])
        out["creep_deg"] = float(f["u_e"].iloc[-1] - f["u_e"].iloc[j])
        out["creep_window"] = [float(t[j]), float(t[-1])]
        w = (t >= 0.85) & (t <= 0.95)
        if np.all(arrived[w]):
            slope = np.polyfit(t[w], np.radians(f["u_e"].to_numpy()[w]), 1)[0]
            out["slip_stick_mps"] = float(r * abs(slope))
    out["ds_edge_m"] = _at(f, 0.75, "s_e") - _at(f, 0.75, "s_a")
    w = (t >= 0.3) & (t <= 0.75)
    ds = (f["s_e"] - f["s_a"]).to_numpy()[w]
    out["slip_edge_mps"] = float(np.polyfit(t[w], ds, 1)[0])
    for name, tt in (("edge", 0.6), ("vertex", 0.9)):
        for side in ("a", "e"):
            fn, ft = _at(f, tt, f"normal_force_{side}"), _at(f, tt, f"tangential_force_{side}")
            out[f"ratio_{side}_{name}"] = abs(ft) / (mu_c * fn) if fn > 0 else math.nan
    if a.csv:
        cols = [
            c
            for c in f.columns
            if c.split("_")[0] in ("t", "u", "s", "contact", "normal", "tangential", "finger")
        ]
        f[cols].to_csv(a.csv, index=False)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
