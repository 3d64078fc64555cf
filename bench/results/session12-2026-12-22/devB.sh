#!/usr/bin/env bash
# Session 12 device call B: the soft-min rows on the GPU (issue 4).
#  1. test_planner's DeviceRows.* (GPU rows vs CPU rows, every output bit for bit) and the CPU-side tests around them;
#  2. trajlut-bench-planner cells on catch and capture, GPU: device rows (default) vs --cpu-rows, baseline and --fast,
#     and catch with --gradients-when-asked (the old evaluation policy), one process at a time;
#  3. bench/gpu-suite.sh eval agree (per-evaluation split; GPU-vs-CPU agreement on 1200 + 1000 cells).
set -uo pipefail
P=.devrun12
for f in $P/bin/*.gz $P/lib/*.gz; do gunzip -f "$f"; done
LOG=$OUT/devB.log
{ date -u; nvidia-smi -L; nvidia-smi --query-gpu=name,driver_version,power.limit --format=csv,noheader
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; git rev-parse --short HEAD; } > "$LOG" 2>&1
# test_planner finds examples/ under the build's source path.
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
S=$SECONDS
timeout 90 $P/env $P/bin/test_planner --gtest_filter='DeviceRows.*:SoftminExp.*:PlannerOverlap.*:PlannerChaining.*' \
  > "$OUT/test-device-rows.txt" 2>&1
echo "test_planner exit $? in $((SECONDS-S)) s: $(grep -E '^\[  (PASSED|FAILED|SKIPPED) ' "$OUT/test-device-rows.txt" | tr '\n' ' ')" >> "$LOG"
C=$OUT/cells.txt
for ex in "catch.yaml --cells 27" "capture.yaml --cells 24"; do
  for fast in "" --fast; do
    for rows in "" --cpu-rows; do
      echo "### cells examples/$ex --gpu $fast $rows" >> "$C"
      timeout 40 $P/env $P/bin/trajlut-bench-planner cells examples/$ex --gpu $fast $rows >> "$C" 2>&1
    done
  done
done
for fast in "" --fast; do
  echo "### cells examples/catch.yaml --cells 27 --gpu $fast --gradients-when-asked --cpu-rows" >> "$C"
  timeout 40 $P/env $P/bin/trajlut-bench-planner cells examples/catch.yaml --cells 27 --gpu $fast --gradients-when-asked --cpu-rows >> "$C" 2>&1
done
echo "cells done at +$((SECONDS-S)) s" >> "$LOG"
grep -E "^###|seconds per cell|^# summary" "$C" > "$OUT/cells-summary.txt"
BUDGET_S=$((540 - SECONDS + S)) bash bench/gpu-suite.sh $P eval agree > "$OUT/suite-stdout.txt" 2>&1
echo "suite exit $? at +$((SECONDS-S)) s" >> "$LOG"
