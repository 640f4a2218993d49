#!/bin/sh
# Every probe row of README.md's table, one process per row (the stiction tolerance and the
# near-rigid threshold are patched into the plant config before the model is built).
# Run from the worktree root: sh reports/engines/drake-creep/run_probes.sh > reports/engines/drake-creep/raw/probes.jsonl
P="nice -n 10 timeout 600 .venv/bin/python reports/engines/drake-creep/probe.py .ci/gate/heldout-06-polygon.toml 0"
# (a) the stiction tolerance (TAMSI's v_s; Drake's default 1e-4 m/s)
for v in 1e-3 3e-4 1e-4 3e-5 1e-5 3e-6 1e-6; do $P --stiction $v --label "stiction=$v"; done
# (a) the step, at the default v_s and at 1e-6
for v in 1e-4 1e-6; do for dt in 2e-3 5e-4 2.5e-4 1.25e-4; do $P --stiction $v --set dt=$dt --label "stiction=$v,dt=$dt"; done; done
# (a) the solver: SAP's lagged model on the pressed feet; SAP on feet (near-rigid threshold 1 = default, 0 = off)
for v in 1e-4 1e-6; do $P --stiction $v --set contact_approximation=lagged --label "stiction=$v,lagged"; done
for nr in 1 0; do $P --near-rigid $nr --set contact_approximation=sap --set support=feet --set support_points=36 --label "sap,feet36,near_rigid=$nr"; done
$P --set support=feet --set support_points=36 --label "tamsi,feet36"
# (b) the finger's point-contact compliance (F/k), at the default v_s and at 1e-6, dt 2.5e-4
for k in 1e4 1e5 3e5; do $P --set finger_stiffness=$k --label "finger_stiffness=$k"; done
for k in 1e4 3e4 1e5 3e5; do $P --stiction 1e-6 --set dt=2.5e-4 --set finger_stiffness=$k --label "stiction=1e-6,dt=2.5e-4,finger_stiffness=$k"; done
# (c) the wall recipe at the vertex: per-edge boxes (no feature switch) and the convex prism
for w in boxes convex; do $P --set walls=$w --label "walls=$w"; $P --stiction 1e-6 --set walls=$w --label "stiction=1e-6,walls=$w"; done
# the dissipation of the finger contact (Hunt-Crossley d, s/m)
$P --set dissipation=0 --label "dissipation=0"
# the candidate with the scorecard's 'best' step
$P --stiction 1e-5 --set dt=5e-4 --label "stiction=1e-5,dt=5e-4"
