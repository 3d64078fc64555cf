#!/usr/bin/env bash
# Session 13 device call B (programs 907c438 + the cudaSetDevice share in the profile): where the catch call's
# time goes, and issue 4's table with the rows call as a graph.
#  1. host_probe: the upload's parts after a synchronized call (cudaSetDevice, the cast loop);
#  2. ncu on catch's two kernels: warp stall reasons (WarpStateStats) and instruction counts, caches and clocks
#     as they are (--cache-control none --clock-control none);
#  3. bench/gpu-suite.sh eval cells: per-evaluation split and seconds per cell, both examples, baseline and fast.
set -uo pipefail
P=.devrun13
for f in $P/bin/*.gz $P/lib/*.gz; do gunzip -f "$f"; done
LOG=$OUT/devB.log
{ date -u; nvidia-smi -L; nvidia-smi --query-gpu=name,driver_version,power.limit --format=csv,noheader
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$LOG" 2>&1
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
S=$SECONDS
timeout 60 $P/env $P/bin/host_probe > "$OUT/probe-B.txt" 2>&1; echo "probe exit $?" >> "$LOG"
timeout 150 ncu --cache-control none --clock-control none -k 'regex:softmin_row_kernel|frame_row_kernel' \
  --launch-skip 400 --launch-count 4 --section WarpStateStats --section SchedulerStats --section LaunchStats \
  $P/env $P/bin/trajlut-bench-planner eval examples/catch.yaml --gpu --cells 1 --repeats 200 > "$OUT/ncu-B.txt" 2>&1
echo "ncu exit $? at +$((SECONDS-S)) s" >> "$LOG"
BUDGET_S=$((420 - SECONDS + S)) bash bench/gpu-suite.sh $P eval cells > "$OUT/suite-stdout.txt" 2>&1
echo "suite exit $? at +$((SECONDS-S)) s" >> "$LOG"
grep -E "^###|^# mean|^# GPU call|seconds per cell" "$OUT/summaries.txt" >> "$LOG"
