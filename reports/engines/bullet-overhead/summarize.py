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
    print(
        "| recipe | probe | before: push CPU s / steps / raw step ms / overhead "
        "| after: push CPU s / steps / raw step ms / overhead |"
    )
    print("|---|---|---|---|")
    order = [k for k in before if k in after] + [k for k in after if k not in before]
    for k in order:
        cells = []
        for side in (before, after):
            r = side.get(k)
            cells.append(
                "—"
                if r is None
                else f"{r['cpu_s']:.3f} / {r['steps']} / {r['raw_step_s'] * 1e3:.4f} / "
                f"**{r['overhead']:.2f}×**"
            )
        print(f"| {k[0]} | {k[1]} | {cells[0]} | {cells[1]} |")
    bd = {**_rows("breakdown.json"), **_rows("breakdown-best.json")}
    if not bd:
        return
    print()
    print(
        "| recipe | probe | push CPU s | of which build s | settle steps (CPU s) | push steps | "
        "stepSimulation ms/step: first 300 / all / last 700 | first 300 ÷ all | drive calls s | "
        "read-out calls s | Python glue s | raw step (replay) ms |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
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
            f"| {rec} | {probe} | {r['push_cpu_s']:.3f} | {r.get('build_cpu_s', float('nan')):.3f} | "
            f"{r['settle_stepSimulation_calls']} ({settle:.3f}) | {r['push_stepSimulation_calls']} | "
            f"{f:.4f} / {a:.4f} / {l7:.4f} | {f / a:.3f} | {drive:.3f} | {read:.3f} | {glue:.3f} | "
            f"{r['raw_step_s'] * 1e3:.4f} |"
        )


if __name__ == "__main__":
    main()
