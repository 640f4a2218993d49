#!/bin/sh
# Two (or more) separate processes of compare.py on the same recipes, one after the other;
# the 1-min load beside each figure is in the JSON lines. Usage: sh run-compare.sh TAG...
set -e
cd "$(dirname "$0")"
for tag in "$@"; do
  ../../../.venv/bin/python compare.py "$tag" mujoco@default pymunk@default drake@default bullet@default \
    mujoco@naive pymunk@best drake@sap > "compare-$tag.jsonl"
done
