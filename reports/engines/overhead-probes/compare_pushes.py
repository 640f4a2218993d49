"""Compare two ``save_pushes.py`` files push by push: bit-identical arrays, or the largest
difference per key.

Run: .venv/bin/python reports/engines/overhead-probes/compare_pushes.py BEFORE.npz AFTER.npz
"""

from __future__ import annotations

import sys

import numpy as np


def main(argv: list[str]) -> int:
    a, b = np.load(argv[0]), np.load(argv[1])
    keys_a, keys_b = set(a.files), set(b.files)
    pushes = sorted({k.rsplit("/", 1)[0] for k in keys_a | keys_b})
    print(f"{argv[0]} vs {argv[1]}: {len(pushes)} pushes, {len(keys_a | keys_b)} arrays")
    if keys_a != keys_b:
        print("keys only in one file:", sorted(keys_a ^ keys_b))
    differ = []
    for k in sorted(keys_a & keys_b):
        x, y = a[k], b[k]
        if x.shape != y.shape or not np.array_equal(x, y, equal_nan=x.dtype.kind == "f"):
            d = float(np.nanmax(np.abs(x - y))) if x.dtype.kind == "f" and x.shape == y.shape else None
            differ.append((k, d))
    sweeps = sorted({p.split("/")[0] for p in pushes})
    for s in sweeps:
        n = sum(p.startswith(s + "/") for p in pushes)
        bad = sorted({k.rsplit("/", 1)[0] for k, _ in differ if k.startswith(s + "/")})
        print(f"  {s}: {n} pushes, {n - len(bad)} bit-identical")
    for k, d in differ:
        print(f"  differs: {k} (max |diff| {d})")
    print("bit-identical" if not differ and keys_a == keys_b else f"{len(differ)} arrays differ")
    return 0 if not differ and keys_a == keys_b else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
