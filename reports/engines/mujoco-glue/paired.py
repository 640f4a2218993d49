"""Paired overhead: alternate two interpreters (old, new; order swapped each round) on overhead_child.py.

Usage: python paired.py ROUNDS OLD_PYTHON NEW_PYTHON OUT.json
"""

import json
import statistics
import subprocess
import sys
from pathlib import Path

CHILD = str(Path(__file__).with_name("overhead_child.py"))


def main() -> None:
    rounds = int(sys.argv[1])
    sides = {"old": sys.argv[2], "new": sys.argv[3]}
    res: dict[str, list] = {"old": [], "new": []}
    for k in range(rounds):
        for side in ("old", "new") if k % 2 == 0 else ("new", "old"):
            p = subprocess.run([sides[side], CHILD], capture_output=True, text=True, timeout=600, check=True)
            d = json.loads(p.stdout.strip().splitlines()[-1])
            res[side].append(d)
            print(k, side, "load", round(d["load"], 2), "->", round(d["load_end"], 2), flush=True)
    with open(sys.argv[4], "w") as f:
        json.dump(res, f)
    print(
        f"{'recipe/probe':34s} {'old cpu ms':>10s} {'new cpu ms':>10s} {'old ovh':>8s} {'new ovh':>8s}",
        end="",
    )
    print("  new/old cpu per round")
    for key in [k for k in res["old"][0] if "/" in k]:
        oc = [d[key]["cpu_s"] * 1e3 for d in res["old"]]
        nc = [d[key]["cpu_s"] * 1e3 for d in res["new"]]
        oo = [d[key]["overhead"] for d in res["old"]]
        no = [d[key]["overhead"] for d in res["new"]]
        ratios = " ".join(f"{n / o:.3f}" for n, o in zip(nc, oc, strict=True))
        med = statistics.median
        print(f"{key:34s} {med(oc):10.1f} {med(nc):10.1f} {med(oo):8.3f} {med(no):8.3f}  {ratios}", end="")
        print(f"   ovh old {[f'{x:.2f}' for x in oo]} new {[f'{x:.2f}' for x in no]}")


if __name__ == "__main__":
    main()
