#!/bin/sh
# Drake on every sample of every bundled sweep (and of the gate's held-out files) at the
# default and at the candidate stiction tolerances. From the worktree root:
#   sh reports/engines/drake-creep/run_sweeps.sh
D=reports/engines/drake-creep/raw
S="nice -n 10 timeout 3000 .venv/bin/python reports/engines/drake-creep/sweep.py"
$S scenarios/*.toml --json $D/sweep-default.json > $D/sweep-default.log 2>&1
$S scenarios/*.toml --stiction 1e-5 --json $D/sweep-stiction1e-5.json > $D/sweep-stiction1e-5.log 2>&1
$S scenarios/*.toml --stiction 1e-6 --json $D/sweep-stiction1e-6.json > $D/sweep-stiction1e-6.log 2>&1
for v in default 1e-5 1e-6; do
  opt=""; [ $v = default ] || opt="--stiction $v"
  $S .ci/gate/heldout-*.toml $opt --json $D/heldout-$v.json > $D/heldout-$v.log 2>&1
done
# the candidate with the scorecard's 'best' step (dt 0.5 ms)
$S scenarios/*.toml --stiction 1e-5 --set dt=5e-4 --json $D/sweep-stiction1e-5-dt5e-4.json > $D/sweep-stiction1e-5-dt5e-4.log 2>&1
$S .ci/gate/heldout-*.toml --stiction 1e-5 --set dt=5e-4 --json $D/heldout-1e-5-dt5e-4.json > $D/heldout-1e-5-dt5e-4.log 2>&1
