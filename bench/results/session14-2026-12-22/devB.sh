#!/usr/bin/env bash
# Session 14 device call B: the preconditioned planner (73d3510 + the not-converged split in trajlut-compare-tables) on the GPU.
#  1. test_planner on the GPU (DeviceRows.*, PreconditionedProblem.*);
#  2. bench/gpu-suite.sh agree: GPU vs CPU collision agreement (capture 4^6 1200 cells, catch 10^3 1000), bit-identical cells;
#  3. the node benchmark at 6 points per axis, the whole table (as session 13's call G).
set -uo pipefail
P=.devrun14
for f in $P/bin/*.gz $P/lib/*.gz; do gunzip -f "$f"; done
LOG=$OUT/devB.log
{ date -u; nvidia-smi -L; nvidia-smi --query-gpu=name,driver_version,power.limit --format=csv,noheader
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$LOG" 2>&1
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
S=$SECONDS
timeout 150 $P/env $P/bin/test_planner > "$OUT/test_planner.txt" 2>&1
echo "test_planner exit $?: $(grep -E '^\[  (PASSED|FAILED|SKIPPED) ' "$OUT/test_planner.txt" | tr '\n' ' ')" >> "$LOG"
BUDGET_S=150 bash bench/gpu-suite.sh $P agree > "$OUT/suite-stdout.txt" 2>&1
echo "agree exit $? at +$((SECONDS-S)) s" >> "$LOG"
grep -E "agreement|bit-identical" "$OUT/summaries.txt" >> "$LOG"
mkdir -p "$OUT/node6"
BASE_CELLS=241 BASE_CAP_S=35 PROBE_S=4 FULL_CAP_S=230 FULL_CONFIGS=4x4 timeout $((560 - SECONDS + S)) \
  bash bench/node/run-node-bench.sh --points 6 --bin $P/bin --out "$OUT/node6" --no-tables --pack > "$OUT/node-stdout.txt" 2>&1
echo "node exit $? at +$((SECONDS-S)) s" >> "$LOG"
grep -E "throughput ratio|not converged|^serial baseline|^full system" "$OUT/node6/summary.txt" >> "$LOG"
