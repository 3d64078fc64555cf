#!/usr/bin/env bash
# Session 13 device call F: why a seeded cell's SLSQP iterations cost twice the baseline's "solver" time per
# iteration in the full system (0.54 vs 0.26 ms in call E): the same node benchmark at 5 points per axis with
# GPU workers (4x4) and CPU-collision workers (4x4-cpu), short caps; compare solver/c / iters.
set -uo pipefail
P=.devrun13
for f in $P/bin/*.gz $P/lib/*.gz; do [[ -e $f ]] && gunzip -f "$f"; done
mkdir -p "$OUT/node5"
{ date -u; nvidia-smi -L; echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$OUT/devF.log" 2>&1
S=$SECONDS
BASE_CELLS=241 BASE_CAP_S=30 PROBE_S=3 FULL_CAP_S=60 FULL_CONFIGS="4x4 4x4-cpu" timeout 300 \
  bash bench/node/run-node-bench.sh --points 5 --bin $P/bin --out "$OUT/node5" --no-tables --pack > "$OUT/node-stdout.txt" 2>&1
echo "node exit $? in $((SECONDS-S)) s" >> "$OUT/devF.log"
