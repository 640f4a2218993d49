"""Trace of the finger contact near the end of a frictionless push (why 1e5 N/m lost it).

frictionless-triangle, sample SAMPLE, at the defaults with ``finger_stiffness`` K: for every
output row from T0 to T1 s, the finger-wall point pairs Drake reports (count, depth m), the
normal force (N) of the row and the analytic model's.

Run: .venv/bin/python reports/engines/drake-tangent/trace_frictionless.py SAMPLE K [T0 T1]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import pushpose
from pushpose.engines.drake import backend as drake_backend

ROOT = Path(__file__).resolve().parents[3]


def main(argv: list[str]) -> int:
    sample, k = int(argv[0]), float(argv[1])
    t0, t1 = (float(argv[2]), float(argv[3])) if len(argv) > 3 else (0.56, 0.74)
    sc = pushpose.load_scenario(ROOT / "scenarios" / "frictionless-triangle.toml")
    sc = sc.replace_value(sc.sweep.parameter, float(sc.sweep.values[sample]))
    ref = pushpose.simulate(sc, "analytic")
    depths: dict[float, list[float]] = {}
    original = drake_backend._PushRun.finger_contact

    def traced(self):  # the same read-out, plus the pairs' depths
        out = original(self)
        res = self.st.contact_results()
        t = round(float(self.st.ctx.get_time()), 6)
        pairs = [res.point_pair_contact_info(j).point_pair() for j in range(res.num_point_pair_contacts())]
        depths[t] = [float(p.depth) for p in pairs if self.pm.finger_id in (p.id_A, p.id_B)]
        return out

    drake_backend._PushRun.finger_contact = traced
    try:
        traj = pushpose.make_backend("drake", finger_stiffness=k, reference_check=False).run(sc)
    finally:
        drake_backend._PushRun.finger_contact = original
    print(f"frictionless-triangle sample {sample} (s0 = {sc.start.s0:.4f} m), finger_stiffness {k:g} N/m")
    print("analytic events:", [(e.kind, round(e.t, 4)) for e in ref.events])
    print("drake events:", [(e.kind, round(e.t, 4)) for e in traj.events])
    for i, t in enumerate(traj.t):
        if t0 - 1e-9 <= t <= t1 + 1e-9:
            d = depths.get(round(float(t), 6), [])
            print(
                f"t={t:.2f} s pairs={len(d)} depth={(max(d) if d else 0.0):.3g} m "
                f"N_drake={traj.normal_force[i]:.5f} N N_model={ref.normal_force[i]:.5f} N"
            )
    return 0


if __name__ == "__main__":
    np.set_printoptions(precision=4)
    sys.exit(main(sys.argv[1:]))
