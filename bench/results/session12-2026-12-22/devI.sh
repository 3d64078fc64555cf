#!/usr/bin/env bash
# Session 12 device call I (final programs: the rows kernel as committed): every GPU check the change touches.
#  1. trajlut-gpu-check (the frame-row kernel changed: the ride-along copy, launch_dependents);
#  2. the test binaries on the GPU: test_planner (DeviceRows.* etc.), trajlut_collision_batch_tests and
#     trajlut_collision_trajectory_tests (their CUDA cases run where a GPU is);
#  3. bench/gpu-suite.sh eval cells agree (issue 4's table: per-evaluation split, seconds per cell baseline and fast
#     for both examples, GPU-vs-CPU agreement on 1200 + 1000 cells).
set -uo pipefail
P=.devrun12
for f in $P/bin/*.gz $P/lib/*.gz; do gunzip -f "$f"; done
LOG=$OUT/devI.log
{ date -u; nvidia-smi -L; nvidia-smi --query-gpu=name,driver_version,power.limit --format=csv,noheader
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$LOG" 2>&1
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
S=$SECONDS
timeout 90 $P/env $P/bin/trajlut-gpu-check > "$OUT/check.txt" 2>&1
echo "gpu-check exit $? in $((SECONDS-S)) s; $(grep -c FAIL "$OUT/check.txt") FAIL lines; $(grep RESULT "$OUT/check.txt")" >> "$LOG"
for t in test_planner trajlut_collision_batch_tests trajlut_collision_trajectory_tests; do
  timeout 120 $P/env $P/bin/$t > "$OUT/$t.txt" 2>&1
  echo "$t exit $?: $(grep -E '^\[  (PASSED|FAILED|SKIPPED) ' "$OUT/$t.txt" | tr '\n' ' ')" >> "$LOG"
done
echo "tests done at +$((SECONDS-S)) s" >> "$LOG"
BUDGET_S=$((560 - SECONDS + S)) bash bench/gpu-suite.sh $P eval cells agree > "$OUT/suite-stdout.txt" 2>&1
echo "suite exit $? at +$((SECONDS-S)) s" >> "$LOG"
