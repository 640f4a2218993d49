"""Compare two dumps: cmp.py A.pkl B.pkl -> bit-identity per push, else max |diff| of u, s, x, y, theta."""

import pickle
import sys

import numpy as np


def _load(path: str):
    with open(path, "rb") as fh:
        return pickle.load(fh)


A, B = (_load(p) for p in sys.argv[1:3])
worst = {}
n_same = n = 0
for key in sorted(A, key=str):
    a, b = A[key], B.get(key)
    n += 1
    if isinstance(a, str) or isinstance(b, str):
        print(key, "A:", a if isinstance(a, str) else "ok", "B:", b if isinstance(b, str) else "ok")
        continue
    diffs = []
    for f in ("t", "finger", "pose", "u", "s", "normal_force"):
        x, y = np.asarray(a[f]), np.asarray(b[f])
        if x.shape != y.shape or not np.array_equal(x, y, equal_nan=True):
            diffs.append(f)
    for f in ("contact", "events"):
        if a[f] != b[f]:
            diffs.append(f)
    for k in set(a["extra"]) | set(b["extra"]):
        x, y = a["extra"].get(k), b["extra"].get(k)
        if x is None or y is None:
            diffs.append("extra." + k)
            continue
        if isinstance(x, list):
            if x != y:
                diffs.append("extra." + k)
        elif not np.array_equal(np.asarray(x), np.asarray(y), equal_nan=True):
            diffs.append("extra." + k)
    ma = {k: v for k, v in a["meta"].items()}
    mb = {k: v for k, v in b["meta"].items()}
    if ma.keys() != mb.keys() or any(str(ma[k]) != str(mb[k]) for k in ma):
        diffs.append("meta:" + ",".join(k for k in set(ma) | set(mb) if str(ma.get(k)) != str(mb.get(k))))
    if not diffs:
        n_same += 1
        continue
    d = dict(
        u=np.nanmax(np.abs(a["u"] - b["u"])),
        s=np.nanmax(np.abs(a["s"] - b["s"])),
        x=np.max(np.abs(a["pose"][:, 0] - b["pose"][:, 0])),
        y=np.max(np.abs(a["pose"][:, 1] - b["pose"][:, 1])),
        th=np.max(np.abs(a["pose"][:, 2] - b["pose"][:, 2])),
    )
    print(key, "DIFF", diffs, {k: f"{v:.3g}" for k, v in d.items()})
    for k, v in d.items():
        worst[k] = max(worst.get(k, 0), v)
print(f"{n_same}/{n} bit-identical; worst diffs:", {k: f"{v:.3g}" for k, v in worst.items()})
