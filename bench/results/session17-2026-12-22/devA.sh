#!/usr/bin/env bash
# Session 17 device call A (programs of 59e732d + the compare-tables ceiling line): the node benchmark
# at 6 points per axis (46,656 cells, the whole table), as session 15's call A2, for the current
# programs' ratio and the ceiling that the cells ending infeasible set on it.
set -uo pipefail
P=.devrun17
for f in $P/bin/*.gz; do gunzip -f "$f"; done
LOG=$OUT/devA.log
{ date -u; nvidia-smi -L; nvidia-smi --query-gpu=name,driver_version,power.limit --format=csv,noheader
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$LOG" 2>&1
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
$P/env $P/bin/trajlut --version >> "$LOG" 2>&1
S=$SECONDS
mkdir -p "$OUT/node6"
BASE_CELLS=241 BASE_CAP_S=35 PROBE_S=6 FULL_CAP_S=230 FULL_CONFIGS=4x4 timeout 420 \
  bash bench/node/run-node-bench.sh --points 6 --bin $P/bin --out "$OUT/node6" --no-tables --pack > "$OUT/node-stdout.txt" 2>&1
echo "node exit $? at +$((SECONDS-S)) s" >> "$LOG"
grep -E "throughput ratio|ceiling|not converged|^serial baseline|^full system|ended" "$OUT/node6/summary.txt" >> "$LOG"
