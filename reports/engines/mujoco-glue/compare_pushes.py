"""Compare two push dumps (dump_pushes.py) bit for bit: every column, the labels, events and meta.

Usage: python compare_pushes.py OLD.pkl NEW.pkl
"""

import pickle
import sys

import numpy as np
from dump_pushes import COLUMNS


def main() -> None:
    dumps = []
    for name in sys.argv[1:3]:
        with open(name, "rb") as f:
            dumps.append(pickle.load(f))
    a, b = dumps
    assert a.keys() == b.keys(), set(a) ^ set(b)
    bad = []
    for k in a:
        x, y = a[k], b[k]
        if "error" in x or "error" in y:
            if x.get("error") != y.get("error"):
                bad.append((k, "error"))
            continue
        bad += [(k, f) for f in COLUMNS if not np.array_equal(x[f], y[f], equal_nan=True)]
        bad += [(k, f) for f in ("contact", "events", "meta") if x[f] != y[f]]
        bad += [(k, f) for f in x["extra"] if not np.array_equal(x["extra"][f], y["extra"][f])]
    for k, f in bad:
        print("DIFF", k, f)
    print(len(a), "pushes compared,", len(bad), "differences")


if __name__ == "__main__":
    main()
