"""Markdown tables of the before/after overheads (``overhead.py``) and of the push
breakdowns (``breakdown.py``) in this directory, for its README.

Run: .venv/bin/python reports/engines/bullet-overhead/summarize.py
"""

from __future__ import annotations

import json
from pathlib import Path

HERE = Path(__file__).parent


def _rows(name: str) -> dict[tuple[str, str], dict]:
    p = HERE / name
    if not p.exists():
        return {}
    return {(r["recipe"], r["probe"]): r for r in json.loads(p.read_text())["rows"]}


def main() -> None:
    before, after = _rows("overhead-before.json"), _rows("overhead-after.json")
    again = _rows("overhead-after-cheap.json")
    print(
        "| recipe | probe | before: push CPU s / steps / raw step ms / overhead "
        "| after: push CPU s / steps / raw step ms / overhead | after, a second run |"
    )
    print("|---|---|---|---|---|")
    order = [k for k in before if k in after] + [k for k in after if k not in before]
    for k in order:
        cells = []
        for side in (before, after, again):
            r = side.get(k)
            cells.append(
                "—"
                if r is None
                else f"{r['cpu_s']:.3f} / {r['steps']} / {r['raw_step_s'] * 1e3:.4f} / "
                f"**{r['overhead']:.2f}×**"
            )
        print(f"| {k[0]} | {k[1]} | {' | '.join(cells)} |")
    bd = {**_rows("breakdown.json"), **_rows("breakdown-best.json")}
    if not bd:
        return
    print()
    print(
        "| recipe | probe | push CPU s | settle steps (CPU s) | push steps | "
        "stepSimulation ms/step: first 300 / all / last 700 | first 300 ÷ all | drive calls s | "
        "read-out calls s | Python glue s | raw step (replay) ms |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for (rec, probe), r in bd.items():
        by = r["by_call"]
        drive = sum(
            v["cpu_s"]
            for k, v in by.items()
            if k.startswith("push/")
            and k.split("/")[1]
            in ("resetJointState", "setJointMotorControlArray", "setPhysicsEngineParameter")
        )
        read = sum(
            v["cpu_s"]
            for k, v in by.items()
            if k.startswith("push/")
            and k.split("/")[1] in ("getContactPoints", "getJointStates", "getJointState")
        )
        settle = sum(v["cpu_s"] for k, v in by.items() if k.startswith("settle/"))
        glue = r["push_cpu_s"] - r["pybullet_calls_cpu_s"]
        f, a, l7 = r["step_mean_first300_s"] * 1e3, r["step_mean_all_s"] * 1e3, r["step_mean_last700_s"] * 1e3
        print(
            f"| {rec} | {probe} | {r['push_cpu_s']:.3f} | "
            f"{r['settle_stepSimulation_calls']} ({settle:.3f}) | {r['push_stepSimulation_calls']} | "
            f"{f:.4f} / {a:.4f} / {l7:.4f} | {f / a:.3f} | {drive:.3f} | {read:.3f} | {glue:.3f} | "
            f"{r['raw_step_s'] * 1e3:.4f} |"
        )


def ab_tables() -> None:
    """The alternated comparisons: old against new timer (``ab_timers.py``) and the overhead
    with push and replay alternated (``ab_overhead.py``)."""
    ab = HERE / "ab-timers.json"
    if ab.exists():
        print()
        print(
            "| recipe | probe | old raw step ms (3 runs) | replay CPU s (3 runs, steps) "
            "| old ÷ new denominator (min / median) |"
        )
        print("|---|---|---|---|---|")
        for r in json.loads(ab.read_text())["rows"]:
            old = ", ".join(f"{x * 1e3:.4f}" for x in r["old_raw_step_s"])
            new = ", ".join(f"{x:.3f}" for x in r["replay_cpu_s"])
            print(
                f"| {r['recipe']} | {r['probe']} | {old} | {new} ({r['replay_steps']}) | "
                f"{r['old_over_new_denominator_min']:.3f} / {r['old_over_new_denominator_median']:.3f} |"
            )
    for name in ("ab-overhead.json", "ab-overhead-best.json"):
        p = HERE / name
        if not p.exists():
            continue
        d = json.loads(p.read_text())
        print()
        print(f"`{d['command']}`")
        print()
        print("| recipe | probe | steps | push CPU s | replay CPU s | overhead (min / median) |")
        print("|---|---|---|---|---|---|")
        for r in d["rows"]:
            push = ", ".join(f"{x:.3f}" for x in r["push_cpu_s"])
            raw = ", ".join(f"{x:.3f}" for x in r["replay_cpu_s"])
            print(
                f"| {r['recipe']} | {r['probe']} | {r['steps']} | {push} | {raw} | "
                f"**{r['overhead_min']:.2f}×** / {r['overhead_median']:.2f}× |"
            )


if __name__ == "__main__":
    main()
    ab_tables()
