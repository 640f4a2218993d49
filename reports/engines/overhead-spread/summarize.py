"""Tables from the JSON lines of ``causes.py`` and ``compare.py`` (arguments: the files).

causes: per file and recipe, the first push and the first raw step over the median of the
later ones (first-call effect), each side's spread (max/min of the later timings, push CPU
and raw step separately), the pair ratios' range, the median ratio of push-first and of
raw-first pairs (order effect), the correlation of the two sides' timings over the pairs,
and the garbage collections inside the timed pushes.
compare: per recipe and probe, each method's figure in each process (tag) and how far apart
the processes are (max - min over the tags), with the loads.

    .venv/bin/python reports/engines/overhead-spread/summarize.py causes-*.jsonl compare-*.jsonl
"""

from __future__ import annotations

import json
import math
import statistics as st
import sys
from collections import defaultdict
from pathlib import Path


def _corr(a: list[float], b: list[float]) -> float:
    """Pearson correlation of log a and log b: do the two sides of a pair slow down together?"""
    la, lb = [math.log(x) for x in a], [math.log(x) for x in b]
    ma, mb = st.mean(la), st.mean(lb)
    cov = sum((x - ma) * (y - mb) for x, y in zip(la, lb, strict=True))
    return cov / math.sqrt(sum((x - ma) ** 2 for x in la) * sum((y - mb) ** 2 for y in lb))


def _causes(rows: list[dict], name: str) -> list[str]:
    out = [
        f"## {name}",
        "",
        "| recipe | probe | gc | pre | first push / median | first raw / median | push max/min | raw max/min "
        "| pair ratios min-median-max (n) | median push-first / raw-first | corr(log push, log raw) "
        "| gc in pushes (n, s) | load |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    by = defaultdict(list)
    for r in rows:
        by[(r["recipe"], r["probe"], r["gc"], r["pre"])].append(r)
    for (rec, probe, gc, pre), rs in by.items():
        push = {r["i"]: r for r in rs if r["side"] == "push"}
        raw = {r["i"]: r for r in rs if r["side"] == "raw"}
        later = [i for i in push if i > 0 and i in raw]
        p = [push[i]["cpu_s"] for i in later]
        w = [raw[i]["cpu_s"] for i in later]
        steps = push[0]["steps"]
        ratio = {i: push[i]["cpu_s"] / (steps * raw[i]["cpu_s"]) for i in later}
        pf = [ratio[i] for i in later if push[i]["order"] == "push-first"]
        rf = [ratio[i] for i in later if push[i]["order"] == "raw-first"]
        gcn = sum(push[i]["gc_n"] for i in later)
        gcs = sum(push[i]["gc_s"] for i in later)
        loads = [r["load"] for r in rs]
        rv = sorted(ratio.values())
        out.append(
            f"| {rec} | {probe} | {gc} | {pre} | {push[0]['cpu_s'] / st.median(p):.2f} "
            f"| {raw[0]['cpu_s'] / st.median(w):.2f} | {max(p) / min(p):.2f} | {max(w) / min(w):.2f} "
            f"| {rv[0]:.2f}-{st.median(rv):.2f}-{rv[-1]:.2f} ({len(rv)}) "
            f"| {st.median(pf):.2f} / {st.median(rf):.2f} | {_corr(p, w):.2f} | {gcn}, {gcs:.3f} "
            f"| {min(loads):.1f}-{max(loads):.1f} |"
        )
    return out


def _compare(rows: list[dict]) -> list[str]:
    out = [
        "## old vs new between processes",
        "",
        "old: each side's minimum in its own block; new: median of interleaved pair ratios "
        "(pair range, pairs); minima: the two sides' minima over the same interleaved pairs. "
        "Each cell lists the processes in tag order; spread: max - min over them.",
        "",
        "| recipe | probe | old | old spread | new | new spread | minima | minima spread | loads |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    by = defaultdict(list)
    for r in rows:
        by[(r["recipe"], r["probe"])].append(r)
    for (rec, probe), rs in by.items():
        old = [r["overhead"] for r in rs if r["method"] == "old"]
        new = [r for r in rs if r["method"] == "new"]
        nv = [r["overhead"] for r in new]
        mv = [r["overhead_of_minima"] for r in new]
        loads = ", ".join(f"{r['tag']} {r['load_before']:.1f}" for r in new)
        cells = ", ".join(
            f"{r['overhead']:.2f} ({r['overhead_min']:.2f}-{r['overhead_max']:.2f}, {r['pairs']})"
            for r in new
        )
        out.append(
            f"| {rec} | {probe} | {', '.join(f'{v:.2f}' for v in old)} | {max(old) - min(old):.2f} "
            f"| {cells} | {max(nv) - min(nv):.2f} | {', '.join(f'{v:.2f}' for v in mv)} "
            f"| {max(mv) - min(mv):.2f} | {loads} |"
        )
    spreads = {"old": [], "new": [], "minima": []}
    inside = total = 0
    for rs in by.values():
        new = [r for r in rs if r["method"] == "new"]
        for name, vals in (
            ("old", [r["overhead"] for r in rs if r["method"] == "old"]),
            ("new", [r["overhead"] for r in new]),
            ("minima", [r["overhead_of_minima"] for r in new]),
        ):
            spreads[name].append(max(vals) - min(vals))
        for a in new:
            for b in new:
                if a is not b:
                    total += 1
                    inside += b["overhead_min"] <= a["overhead"] <= b["overhead_max"]
    out.append("")
    for name, v in spreads.items():
        out.append(
            f"- {name}: spread between processes over the {len(v)} recipe-probes: largest "
            f"{max(v):.2f}, median {st.median(v):.2f}, mean {st.mean(v):.3f}"
        )
    out.append(f"- a process's new figure inside another process's pair range: {inside} of {total}")
    return out


def main(argv: list[str]) -> int:
    causes: dict[str, list[dict]] = {}
    compare: list[dict] = []
    for f in argv:
        rows = [json.loads(x) for x in Path(f).read_text().splitlines() if x.strip()]
        if rows and "side" in rows[0]:
            causes[Path(f).name] = rows
        else:
            compare += rows
    lines: list[str] = []
    for name, rows in causes.items():
        lines += [*_causes(rows, name), ""]
    if compare:
        lines += _compare(compare)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
