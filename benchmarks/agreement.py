"""``make agreement``: each engine's agreement with the analytic model on the bundled sweeps,
summarised into reports/agreement/summary.json (what docs/backends.md's table is rendered from
by ``make docs-figures``).

Runs ``pushpose run`` on :data:`SCENARIOS` with the engines (or, with ``--from RUN_DIR``,
summarises a finished run's ``metrics.csv``) and writes, per scenario and engine: samples,
non-sensitive samples, failed samples (status not ``ok``, listed), worst and median
``u_max_deg`` and worst ``theta_end_deg`` over the non-sensitive samples that ran, and the
worst ``u_max_deg`` over every sample that ran (sensitive ones included). The summary names
the commit and the command. Written atomically.

Usage: ``python benchmarks/agreement.py [--from RUN_DIR | --work DIR] [--scenarios NAME ...]
[--workers N]``.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from pushpose.provenance import checkout_commit

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "reports" / "agreement" / "summary.json"

SCENARIOS = [
    "figure5-triangle",
    "figure5-triangle-finger-friction",
    "figure5-triangle-shifted-pressure",
    "tripod-triangle",
    "frictionless-triangle",
    "hexagon",
    "disc-ellipse",
    "ellipse-ellipse",
]
ENGINES = ["mujoco", "pymunk", "bullet", "drake"]


def _num(x: float) -> float | None:
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else float(x)


def summarise(metrics_csv: Path, engines: list[str] = ENGINES) -> dict[str, Any]:
    """The summary's ``scenarios`` list from one ``pushpose run`` metrics.csv, for ``engines``."""
    import pandas as pd

    m = pd.read_csv(metrics_csv)
    out = []
    for name in [s for s in SCENARIOS if s in set(m["scenario"])] + sorted(
        set(m["scenario"]) - set(SCENARIOS)
    ):
        part = m[m["scenario"] == name]
        entry: dict[str, Any] = {"name": name, "engines": {}}
        for engine in engines:
            e = part[part["backend"] == engine]
            if e.empty:
                continue
            ran = e[e["status"] == "ok"]
            gated = ran[~ran["sensitive"].astype(bool)]
            entry["samples"] = len(e)
            entry["non_sensitive"] = int((~e["sensitive"].astype(bool)).sum())
            entry["engines"][engine] = {
                "failed": int((e["status"] != "ok").sum()),
                "failed_samples": [int(i) for i in e.loc[e["status"] != "ok", "sample"]],
                "u_max_deg_worst": _num(gated["u_max_deg"].max()),
                "u_max_deg_median": _num(gated["u_max_deg"].median()),
                "theta_end_deg_worst": _num(gated["theta_end_deg"].max()),
                "u_max_deg_worst_all": _num(ran["u_max_deg"].max()),
                "within_tolerance": int(e["within_tolerance"].astype(bool).sum()),
            }
        out.append(entry)
    return {"scenarios": out}


def main(argv: list[str] | None = None) -> int:
    import pandas as pd

    from pushpose.atomic import atomic_write_text

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--from", dest="run_dir", type=Path, help="summarise this finished pushpose run")
    ap.add_argument(
        "--work",
        type=Path,
        default=None,
        help="run each scenario into WORK/SCENARIO (kept, so an interrupted run resumes); "
        "default: a temporary folder",
    )
    ap.add_argument("--scenarios", nargs="+", default=SCENARIOS, help="bundled scenario names")
    ap.add_argument("--workers", type=int, default=None, help="pushpose run --workers")
    ap.add_argument("--engines", nargs="+", default=ENGINES, help="engines to summarise (and run)")
    args = ap.parse_args(argv)
    unknown = [s for s in args.scenarios if not (ROOT / "scenarios" / f"{s}.toml").exists()]
    if unknown:
        print(f"agreement: unknown scenario(s) {', '.join(unknown)}", file=sys.stderr)
        return 2
    commit = checkout_commit(ROOT)  # the code that runs, before anything can change it
    command = "python benchmarks/agreement.py"
    if args.run_dir:
        command += f" --from {args.run_dir}"
    elif args.scenarios != SCENARIOS:
        command += " --scenarios " + " ".join(args.scenarios)
    if args.engines != ENGINES:
        command += " --engines " + " ".join(args.engines)
    with tempfile.TemporaryDirectory() as tmp:
        if args.run_dir is not None:
            metrics_files = [args.run_dir / "metrics.csv"]
        else:
            work = args.work or Path(tmp)
            metrics_files = []
            for name in args.scenarios:
                out = work / name
                cmd = [sys.executable, "-m", "pushpose.cli", "run", str(ROOT / "scenarios" / f"{name}.toml")]
                for backend in ["analytic", *args.engines]:
                    cmd += ["--backend", backend]
                cmd += ["--out", str(out), "--no-report", "--quiet"]
                if args.workers:
                    cmd += ["--workers", str(args.workers)]
                subprocess.run(cmd, check=True)
                metrics_files.append(out / "metrics.csv")
        missing = [str(m) for m in metrics_files if not m.exists()]
        if missing:
            print(f"agreement: {missing[0]}: no metrics.csv (not a pushpose run folder)", file=sys.stderr)
            return 2
        joined = Path(tmp) / "metrics.csv"
        pd.concat([pd.read_csv(m) for m in metrics_files], ignore_index=True).to_csv(joined, index=False)
        summary = {
            "commit": commit,
            "command": command,
            "engines": args.engines,
            **summarise(joined, args.engines),
        }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(OUT, json.dumps(summary, indent=1) + "\n")
    print(f"-> {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
