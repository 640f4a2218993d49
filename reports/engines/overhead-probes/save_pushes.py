"""Save every sample's trajectory of some bundled sweeps for one engine (default settings), to
compare two code versions push by push.

Run: .venv/bin/python reports/engines/overhead-probes/save_pushes.py ENGINE OUT.npz SWEEP...
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from pushpose.registry import make_backend
from pushpose.scenario import load_scenario


def main(argv: list[str]) -> int:
    engine, out, sweeps = argv[0], Path(argv[1]), argv[2:]
    sim = make_backend(engine)
    arrays: dict[str, np.ndarray] = {}
    for name in sweeps:
        sc = load_scenario(Path("scenarios") / f"{name}.toml")
        for i, (_, sample) in enumerate(sc.samples()):
            try:
                tr = sim._simulate(sample, sim.settings_for(sample))
            except Exception as exc:  # recorded, so both versions' failures compare too
                arrays[f"{name}/{i}/error"] = np.array(f"{type(exc).__name__}: {exc}")
                continue
            for k in ("t", "finger", "pose", "u", "s", "normal_force"):
                arrays[f"{name}/{i}/{k}"] = np.asarray(getattr(tr, k), dtype=float)
            for k, v in tr.extra.items():
                v = np.asarray(v)
                arrays[f"{name}/{i}/{k}"] = v.astype(str) if v.dtype == object else v
            arrays[f"{name}/{i}/contact"] = np.asarray(tr.contact).astype(str)
    tmp = out.with_name(out.name + ".tmp.npz")
    np.savez_compressed(tmp, **arrays)
    tmp.replace(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
