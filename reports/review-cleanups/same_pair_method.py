"""The pair method moved to ``engines/timing.py`` is the scorecard's old one, on given timings.

Loads ``studies/scorecard.py`` of commit ``OLD`` (git show) as a module and compares its
``_paired_timings`` / ``pair_overhead`` with this checkout's (``pushpose.studies.scorecard``
and ``pushpose.engines.timing``) on 2000 random sequences of side timings (CPU s per call,
log-uniform over 1e-3 to 10 s, so every pair count from 3 to 11 occurs): the same calls in
the same order, the same pairs, and ``pair_overhead`` dicts equal key by key (==).

Usage: python reports/review-cleanups/same_pair_method.py OLD
"""

import subprocess
import sys
import types
from collections import Counter
from pathlib import Path

import numpy as np

from pushpose.engines import timing
from pushpose.studies import scorecard

ROOT = Path(__file__).resolve().parents[2]


def old_module(commit: str) -> types.ModuleType:
    src = subprocess.run(
        ["git", "show", f"{commit}:studies/scorecard.py"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    mod = types.ModuleType("old_scorecard")
    sys.modules["old_scorecard"] = mod
    exec(compile(src, "old_scorecard.py", "exec"), mod.__dict__)
    return mod


def sides(values: list[float], log: list[str]):
    it = iter(values)

    def make(name: str):
        def run() -> float:
            log.append(name)
            return next(it)

        return run

    return make("push"), make("raw")


def main() -> None:
    old = old_module(sys.argv[1])
    rng = np.random.default_rng(21)
    counts: Counter[int] = Counter()
    for _ in range(2000):
        scale = 10 ** rng.uniform(-3, 1)
        vals = list(scale * rng.uniform(0.5, 1.5, 40))
        results = []
        for paired in (old._paired_timings, scorecard._paired_timings, timing.paired_timings):
            log: list[str] = []
            push, raw = sides(vals, log)
            results.append((paired(push, raw), log))
        assert results[0] == results[1] == results[2], results
        pairs = results[0][0]
        steps = int(rng.integers(1, 5000))
        a, b = old.pair_overhead(pairs, steps), timing.pair_overhead(pairs, steps)
        assert a.keys() == b.keys() and all(a[k] == b[k] for k in a), (a, b)
        assert scorecard.pair_overhead is timing.pair_overhead
        counts[len(pairs)] += 1
    print(
        "2000 timing sequences: same calls, pairs and pair_overhead; pair counts",
        dict(sorted(counts.items())),
    )


if __name__ == "__main__":
    main()
