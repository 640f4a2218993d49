"""Wall time of the README's long commands: ``python benchmarks/time_commands.py NAME...``.

NAME is ``demo`` (``make demo``: the Figure 5 comparison from an empty output folder),
``test`` (``make test``), ``test-all`` (``make test-all``) or ``table1`` (``pushpose table1``,
every row, into a fresh folder). Each run is recorded in ``reports/bench/timings.json`` (kept
in git) with its exit status, and the 1-minute load average before and after, because the
machine is shared: a figure measured under load says so.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "reports" / "bench" / "timings.json"


def _commands(tmp: Path) -> dict[str, list[str]]:
    pushpose = str(ROOT / ".venv" / "bin" / "pushpose")
    return {
        "demo": ["make", "demo"],
        "test": ["make", "test"],
        "test-all": ["make", "test-all"],
        "table1": [pushpose, "table1", "--out", str(tmp / "table1"), "--quiet"],
    }


def main(names: list[str]) -> int:
    sys.path.insert(0, str(ROOT))
    from pushpose.atomic import atomic_write_text

    records = json.loads(OUT.read_text()) if OUT.exists() else {}
    status = 0
    for name in names:
        with tempfile.TemporaryDirectory() as tmp:
            commands = _commands(Path(tmp))
            if name not in commands:
                print(f"unknown command {name!r} (known: {', '.join(commands)})", file=sys.stderr)
                return 2
            if name == "demo":  # from nothing: no cached pushes
                subprocess.run(["rm", "-rf", str(ROOT / "reports" / "figure5")], check=True)
            load0 = os.getloadavg()[0]
            t0 = time.perf_counter()
            proc = subprocess.run(commands[name], cwd=ROOT)
            wall = time.perf_counter() - t0
        record = {
            "command": " ".join(commands[name][:2]),
            "wall_s": round(wall, 1),
            "exit": proc.returncode,
            "load_1min_before": round(load0, 1),
            "load_1min_after": round(os.getloadavg()[0], 1),
            "cpus": os.cpu_count(),
            "when": datetime.now(UTC).isoformat(timespec="seconds"),
        }
        records.setdefault(name, []).append(record)
        OUT.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(OUT, json.dumps(records, indent=1) + "\n")
        after = record["load_1min_after"]
        print(f"{name}: {wall:.1f} s, exit {proc.returncode}, load {load0:.1f} -> {after}")
        status = status or proc.returncode
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
