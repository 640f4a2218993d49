#!/bin/sh
# Before/after overheads, interleaved so both sides see the same load: the base code (commit
# 4ebedfd, arranged as an importable tree in $BASE with this branch's studies/scorecard.py,
# which only adds the probes) and this worktree, alternately, twice; then Bullet once each.
# Run from the worktree root: sh reports/engines/overhead-probes/run_ab.sh BASE_TREE OUT_DIR
set -e
BASE=$1; OUT=$(cd "$(dirname "$2")" && pwd)/$(basename "$2"); PY=$(pwd)/.venv/bin/python; M=$(pwd)/reports/engines/overhead-probes/measure.py
mkdir -p "$OUT"
for r in 1 2; do
  (cd /tmp && PYTHONPATH="$BASE" "$PY" "$M" "$OUT/before-$r.json" 3 pymunk drake mujoco --extra=ellipse-ellipse)
  "$PY" "$M" "$OUT/after-$r.json" 3 pymunk drake mujoco --extra=ellipse-ellipse
done
(cd /tmp && PYTHONPATH="$BASE" "$PY" "$M" "$OUT/before-bullet.json" 1 bullet)
"$PY" "$M" "$OUT/after-bullet.json" 1 bullet
