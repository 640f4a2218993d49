"""The pushes of tests/test_drake_backend.py whose bounds follow the defaults, measured at the
current defaults: max |du| and |dtheta_end| (deg) against the analytic model.

Run: .venv/bin/python reports/engines/drake-tangent/measure_test_cases.py OUT.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pushpose
from pushpose.studies.compare import agreement

ROOT = Path(__file__).resolve().parents[3]
CASES = (
    ("figure5-triangle", 0.05, {}),
    ("figure5-triangle", 0.20, {}),
    ("figure5-triangle", 0.20, {"support": "spheres"}),
    ("figure5-triangle-shifted-pressure", 0.05, {}),
    ("figure5-triangle-finger-friction", 0.05, {}),
    ("figure5-triangle", 0.05, {"dt": 3e-3}),
)


def main(argv: list[str]) -> int:
    rows = []
    for name, s0, settings in CASES:
        sc = pushpose.load_scenario(ROOT / "scenarios" / f"{name}.toml").replace_value("start.s0", s0)
        ref = pushpose.simulate(sc, "analytic").to_dataframe()
        traj = pushpose.make_backend("drake", **settings).run(sc)
        err = agreement(ref, traj.to_dataframe())
        row = {
            "scenario": name,
            "s0": s0,
            "settings": settings,
            "u_max_deg": err["u_max_deg"],
            "theta_end_deg": err["theta_end_deg"],
            "position_end_m": err["position_end_m"],
            "tracking_error_max_m": traj.meta["tracking_error_max_m"],
        }
        print(json.dumps(row), flush=True)
        rows.append(row)
    Path(argv[0]).write_text(
        json.dumps({"command": " ".join(["measure_test_cases.py", *argv]), "rows": rows}, indent=1)
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
