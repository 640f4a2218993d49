"""Markdown tables of README.md from the raw probe and sweep results (stdout).

Run: .venv/bin/python reports/engines/drake-creep/summarize.py > reports/engines/drake-creep/summary.md
"""

from __future__ import annotations

import json
import math
from pathlib import Path

HERE = Path(__file__).resolve().parent
RAW = HERE / "raw"


def _f(x, fmt: str = ".3f") -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    return format(x, fmt)


def probes() -> list[dict]:
    return [json.loads(line) for line in (RAW / "probes.jsonl").read_text().splitlines() if line.strip()]


def probe_table(rows: list[dict]) -> None:
    print(
        "| setting | max abs du (deg) | at t (s) | du at arrival (deg) | creep at the vertex (deg) |"
        " vertex slip (m/s) | edge drift (m/s) | ft/(mu fn) at 0.9 s | depth (m) | CPU/push (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for d in rows:
        if d.get("error"):
            print(f"| {d['label']} | failed: {d['error']} |||||||||")
            continue
        print(
            f"| {d['label']} | {_f(d['u_max_deg'])} | {_f(d['t_max'], '.2f')} |"
            f" {_f(d.get('du_arrive'))} | {_f(d.get('creep_deg'))} |"
            f" {_f(d.get('slip_stick_mps'), '.2e')} | {_f(d['slip_edge_mps'], '.2e')} |"
            f" {_f(d['ratio_e_vertex'], '.3f')} | {_f(d['penetration_max_m'], '.2e')} |"
            f" {_f(d['cpu_push_s'], '.2f')} |"
        )


def tamsi_check(rows: list[dict]) -> None:
    """The vertex slip Drake's regularised friction predicts against the measured one.

    TAMSI's friction below the stiction tolerance v_s is mu fn x (2 - x), x = |v_t| / v_s
    (Castro et al. 2019's modified Stribeck function), so a contact held at
    ft / (mu fn) = rho slips at v_s (1 - sqrt(1 - rho)). The step adds a slip of its own
    (measured: it halves with dt), so the measured slip at v_s less the slip at v_s = 1e-6
    is compared with the predicted slip at v_s less that at 1e-6, each at its own rho. The
    lagged row (SAP) compares with v_s rho / sqrt(1 - rho^2), a regularisation fitted here,
    not read from Drake's source."""
    by = {d["label"]: d for d in rows}

    def tamsi(v: float, rho: float) -> float:
        return v * (1 - math.sqrt(1 - rho))

    def sap(v: float, rho: float) -> float:
        return v * rho / math.sqrt(1 - rho * rho)

    print(
        "| run | v_s (m/s) | ft/(mu fn) at 0.9 s | measured slip less at v_s = 1e-6 (m/s) |"
        " predicted (m/s) | measured / predicted |"
    )
    print("|---|---|---|---|---|---|")
    cases = [
        (f"stiction={v}", "stiction=1e-6", v, tamsi) for v in ("1e-3", "3e-4", "1e-4", "3e-5", "1e-5", "3e-6")
    ]
    cases.append(("stiction=1e-4,lagged", "stiction=1e-6,lagged", "1e-4", sap))
    for label, base_label, v, law in cases:
        d, base = by.get(label), by.get(base_label)
        if d is None or base is None or "slip_stick_mps" not in d:
            continue
        rho, rho0 = d["ratio_e_vertex"], base["ratio_e_vertex"]
        meas = d["slip_stick_mps"] - base["slip_stick_mps"]
        pred = law(float(v), rho) - law(1e-6, rho0)
        print(f"| {label} | {v} | {rho:.3f} | {meas:.3g} | {pred:.3g} | {meas / pred:.3f} |")


def sweeps(prefix: str = "sweep") -> None:
    files = sorted(RAW.glob(f"{prefix}-*.json"), key=lambda p: (p.stem != f"{prefix}-default", p.stem))
    runs = {p.stem.removeprefix(f"{prefix}-"): json.loads(p.read_text()) for p in files}
    if not runs:
        return
    names = list(runs)
    print(
        "| sweep | samples / non-sensitive | "
        + " | ".join(
            f"{n}: worst non-sensitive (sample) / median / worst all / failed / CPU (s)" for n in names
        )
        + " |"
    )
    print("|---|---|" + "---|" * len(names))
    first = runs[names[0]]
    for k, f0 in enumerate(first["files"]):
        if "unsupported" in f0:
            print(f"| {f0['name']} | unsupported: {f0['unsupported']} |" + " |" * len(names))
            continue
        cells = []
        for n in names:
            f = runs[n]["files"][k]
            cells.append(
                f"{_f(f['u_max_deg_worst'])} ({f['u_max_deg_worst_sample']}) / {_f(f['u_max_deg_median'])} /"
                f" {_f(f['u_max_deg_worst_all'])} / {len(f['failed'])} / {f['cpu_s']:.0f}"
            )
        print(f"| {f0['name']} | {f0['samples']} / {f0['non_sensitive']} | " + " | ".join(cells) + " |")
    for n in names:
        print(f"\n`{n}`: `{runs[n]['command']}` at `{runs[n]['commit'][:7]}`")


def heldout() -> None:
    sweeps("heldout")
    sweep_diff("heldout-default", "heldout-1e-5")
    sweep_diff("heldout-default", "heldout-1e-6")
    sweep_diff("heldout-default", "heldout-1e-5-dt5e-4")


def sweep_diff(base_name: str, cand_name: str) -> None:
    """Per-sample change of max |du| from one sweep run to another, per file."""
    bp, cp = RAW / f"{base_name}.json", RAW / f"{cand_name}.json"
    if not (bp.exists() and cp.exists()):
        return
    base, cand = json.loads(bp.read_text()), json.loads(cp.read_text())
    b = {(r["scenario"], r["i"]): r for r in base["rows"]}
    print(f"\n### `{cand_name}` against `{base_name}`, sample by sample\n")
    print(
        "| sweep | non-sensitive: better / worse by > 0.005 deg | largest gain (sample) |"
        " largest loss (sample) |"
        " sensitive moved by > 0.05 deg (sample: before -> after) |"
    )
    print("|---|---|---|---|---|")
    names = list(dict.fromkeys(r["scenario"] for r in cand["rows"]))
    for name in names:
        pairs = [(b[(r["scenario"], r["i"])], r) for r in cand["rows"] if r["scenario"] == name]
        ns = [(x, y) for x, y in pairs if not x["sensitive"] and not x["error"] and not y["error"]]
        d = [(y["u_max_deg"] - x["u_max_deg"], x["i"]) for x, y in ns]
        better = sum(v < -0.005 for v, _ in d)
        worse = sum(v > 0.005 for v, _ in d)
        gain, gi = min(d) if d else (math.nan, -1)
        loss, li = max(d) if d else (math.nan, -1)
        moved = [
            f"{x['i']}: {x['u_max_deg']:.3f} -> {y['u_max_deg']:.3f}"
            for x, y in pairs
            if x["sensitive"] and abs(y["u_max_deg"] - x["u_max_deg"]) > 0.05
        ]
        print(
            f"| {name} | {better} / {worse} of {len(ns)} | {gain:+.4f} ({gi}) | {loss:+.4f} ({li}) |"
            f" {'; '.join(moved) or 'none'} |"
        )


if __name__ == "__main__":
    rows = probes()
    print("## heldout-06[0] probes (`raw/probes.jsonl`)\n")
    probe_table(rows)
    print("\n## The regularised slip against the measured vertex slip (dt = 1 ms)\n")
    tamsi_check(rows)
    print("\n## Every bundled sweep (`raw/sweep-*.json`)\n")
    sweeps()
    sweep_diff("sweep-default", "sweep-stiction1e-5")
    sweep_diff("sweep-default", "sweep-stiction1e-6")
    sweep_diff("sweep-default", "sweep-stiction1e-5-dt5e-4")
    print("\n## The gate's held-out files (`raw/heldout-*.json`)\n")
    heldout()
