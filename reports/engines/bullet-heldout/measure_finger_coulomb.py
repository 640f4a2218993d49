"""The finger-friction test's push (heldout-12 sample 1 for 0.3 s, the analytic model
sliding throughout) at wall half-heights 5 mm (before) and 1 um (now): max |f_t / f_n - mu|
over rows 12 on with a normal force, the least normal force there (N), max |du| and |dtheta_end| (deg).

Run: .venv/bin/python reports/engines/bullet-heldout/measure_finger_coulomb.py
"""

import dataclasses
from pathlib import Path

import numpy as np

import pushpose.engines.bullet.model as model
from pushpose.engines.bullet import BulletSimulator
from pushpose.registry import make_backend
from pushpose.scenario import load_scenario
from pushpose.studies.compare import agreement

GATE = Path(__file__).resolve().parents[3] / ".ci" / "gate"
sc = list(load_scenario(GATE / "heldout-12-ellipse.toml").samples())[1][1]
(seg,) = sc.motion
sc = dataclasses.replace(sc, motion=(dataclasses.replace(seg, duration=0.3),))
ref = make_backend("analytic").run(sc)
mu = float(sc.contact.mu)
for half in (0.005, 1e-6):
    model.WALL_HALF = half
    traj = BulletSimulator().run(sc)
    rows = slice(12, None)
    fn = traj.normal_force[rows]
    ok = fn > 0
    ratio = traj.extra["tangential_force"][rows][ok] / fn[ok]
    a = agreement(ref.to_dataframe(), traj.to_dataframe())
    print(
        f"WALL_HALF {half:g} m: max |f_t/f_n - mu| {np.abs(np.abs(ratio) - mu).max():.3g} (mu {mu:.4f}) "
        f"over the {int(ok.sum())} of {len(fn)} rows with f_n > 0, min f_n {fn.min():.3f} N, "
        f"u_max {a['u_max_deg']:.4f} deg, "
        f"theta_end {a['theta_end_deg']:.4f} deg"
    )
