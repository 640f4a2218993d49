"""u(t) of Drake against the analytic model on one tripod-triangle sample around its vertex arrival.

Prints the settings, max |du| and where, then every other 10 ms row from 0.60 s: t, u and s of
both, the contact labels and the normal forces. ``V`` is the plant's stiction tolerance (m/s,
patched as in ``probe.py``) or ``default``; ``key=value`` are Drake backend settings.

Run: .venv/bin/python reports/engines/drake-creep/tripod_probe.py V SAMPLE [key=value ...]
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from probe import _value, patch_config, sample_scenario


def main(argv: list[str]) -> int:
    v = None if argv[0] == "default" else float(argv[0])
    patch_config(v, None)
    import numpy as np

    import pushpose
    from pushpose.studies.compare import agreement

    sc = sample_scenario("scenarios/tripod-triangle.toml", int(argv[1]))
    settings = {k: _value(x) for k, x in (a.split("=", 1) for a in argv[2:])}
    ref = pushpose.simulate(sc, "analytic").to_dataframe()
    eng = pushpose.make_backend("drake", **settings).run(sc).to_dataframe()
    m = ref.merge(eng, on="t", suffixes=("_a", "_e"))
    m["du"] = m.u_e - m.u_a
    both = (m.contact_a != "none") & (m.contact_e != "none")
    k = int(np.argmax(np.where(both, abs(m.du), -1)))
    print(f"# {argv}: u_max_deg {agreement(ref, eng)['u_max_deg']:.4f} at t = {m.t[k]:.2f} s")
    cols = [
        "t",
        "u_a",
        "u_e",
        "du",
        "s_a",
        "s_e",
        "contact_a",
        "contact_e",
        "normal_force_a",
        "normal_force_e",
    ]
    print(m.iloc[60:86:2][cols].to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
