#!/usr/bin/env bash
# Session 15 device call A (6a59c17 programs: the planner version in READY and in the spec hash):
# the node benchmark at 7 points per axis (117,649 cells, the whole table if it fits), against the
# 6^6 whole table of session 14's calls B and D; its coordinator and 4 workers also run the new
# READY handshake (planner_version) on the GPU host.
set -uo pipefail
P=.devrun15
for f in $P/bin/*.gz; do gunzip -f "$f"; done
LOG=$OUT/devA.log
{ date -u; nvidia-smi -L; nvidia-smi --query-gpu=name,driver_version,power.limit --format=csv,noheader
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$LOG" 2>&1
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
$P/env $P/bin/trajlut --version >> "$LOG" 2>&1
S=$SECONDS
mkdir -p "$OUT/node7"
BASE_CELLS=241 BASE_CAP_S=40 PROBE_S=4 FULL_CAP_S=440 FULL_CONFIGS=4x4 timeout 580 \
  bash bench/node/run-node-bench.sh --points 7 --bin $P/bin --out "$OUT/node7" --no-tables --pack > "$OUT/node-stdout.txt" 2>&1
echo "node exit $? at +$((SECONDS-S)) s" >> "$LOG"
grep -E "throughput ratio|not converged|^serial baseline|^full system|ended" "$OUT/node7/summary.txt" >> "$LOG"
