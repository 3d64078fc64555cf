#!/usr/bin/env bash
# Session 13 device call G: call E again with the baseline solved in van der Corput order (3e71f32; otherwise E's programs: gradients at every
# evaluation; capture's rows stay on the CPU: free base), refined to 6 points per axis (46,656 cells).
set -uo pipefail
P=.devrun13
for f in $P/bin/*.gz $P/lib/*.gz; do gunzip -f "$f"; done
mkdir -p "$OUT/node6"
{ date -u; nvidia-smi -L; echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$OUT/devG.log" 2>&1
S=$SECONDS
BASE_CELLS=241 BASE_CAP_S=35 PROBE_S=4 FULL_CAP_S=230 FULL_CONFIGS=4x4 timeout 330 \
  bash bench/node/run-node-bench.sh --points 6 --bin $P/bin --out "$OUT/node6" --no-tables --pack > "$OUT/node-stdout.txt" 2>&1
echo "node exit $? in $((SECONDS-S)) s" >> "$OUT/devG.log"
