"""Render every committed version of the scorecard files with this checkout's ``markdown``.

Every version in git history of ``reports/scorecard/scorecard.json`` and
``reports/engines/overhead-probes/scorecard-quick-drake/scorecard.json`` (the old formats:
minima of repeated runs, with and without a CPU budget; the paired format), rendered by
:func:`pushpose.studies.scorecard.markdown`; for a file in the paired format
(``overhead_min_pairs``) also rendered without its ``overhead_repeats`` key, as files
written without that key would be. Prints one line per rendering: commit, path, variant,
sha256 of the Markdown; run it on two checkouts and diff the outputs.

Usage: python reports/review-cleanups/render_scorecards.py > OUT.txt
"""

import hashlib
import json
import subprocess
from pathlib import Path

from pushpose.studies.scorecard import markdown

ROOT = Path(__file__).resolve().parents[2]
PATHS = (
    "reports/scorecard/scorecard.json",
    "reports/engines/overhead-probes/scorecard-quick-drake/scorecard.json",
)


def git(*args: str) -> str:
    return subprocess.run(["git", *args], cwd=ROOT, check=True, capture_output=True, text=True).stdout


def main() -> None:
    for path in PATHS:
        for commit in git("log", "--format=%H", "--", path).split():
            try:
                doc = json.loads(git("show", f"{commit}:{path}"))
            except subprocess.CalledProcessError:
                continue  # the file deleted at that commit
            variants = [("as committed", doc)]
            if "overhead_min_pairs" in doc:
                variants.append(
                    ("without overhead_repeats", {k: v for k, v in doc.items() if k != "overhead_repeats"})
                )
            for label, d in variants:
                try:
                    md = markdown(d)
                except Exception as exc:  # a format this renderer never read: say so
                    print(commit[:7], path, label, f"error {type(exc).__name__}: {exc}")
                    continue
                print(commit[:7], path, label, hashlib.sha256(md.encode()).hexdigest()[:16])


if __name__ == "__main__":
    main()
