#!/usr/bin/env bash
# Session 12 device call A: gpu-check (issue 2) then the node bench at 7^6 (issue 5 headline).
set -uo pipefail
P=.devrun11
for f in $P/bin/*.gz $P/lib/*.gz; do gunzip -f "$f"; done
mkdir -p "$OUT/node"
{ date -u; nvidia-smi -L; nvidia-smi --query-gpu=name,driver_version,power.limit --format=csv,noheader
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; git rev-parse --short HEAD; } > "$OUT/devA.log" 2>&1
S=$SECONDS
timeout 90 $P/env $P/bin/trajlut-gpu-check > "$OUT/check.txt" 2>&1
echo "gpu-check exit $? in $((SECONDS-S)) s; $(grep -c FAIL "$OUT/check.txt") FAIL lines; $(grep RESULT "$OUT/check.txt")" >> "$OUT/devA.log"
S=$SECONDS
BASE_CELLS=241 BASE_CAP_S=35 PROBE_S=4 FULL_CAP_S=370 FULL_CONFIGS=4x4 timeout 470 \
  bash bench/node/run-node-bench.sh --points 7 --bin $P/bin --out "$OUT/node" --no-tables --pack > "$OUT/node-stdout.txt" 2>&1
echo "node exit $? in $((SECONDS-S)) s" >> "$OUT/devA.log"
