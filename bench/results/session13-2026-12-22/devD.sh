#!/usr/bin/env bash
# Session 13 device call D: every GPU check on the final programs (be115eb: the rows call as a graph, streaming
# stores), and issue 4's table on them.
#  1. trajlut-gpu-check; test_planner, trajlut_collision_batch_tests, trajlut_collision_trajectory_tests on the GPU;
#  2. bench/gpu-suite.sh agree cells eval: GPU vs CPU agreement (capture 1200 cells, catch 1000), seconds per cell
#     and split (both examples, cold starts and fast, GPU), per-evaluation split (GPU and CPU).
set -uo pipefail
P=.devrun13
for f in $P/bin/*.gz $P/lib/*.gz; do gunzip -f "$f"; done
LOG=$OUT/devD.log
{ date -u; nvidia-smi -L; nvidia-smi --query-gpu=name,driver_version,power.limit --format=csv,noheader
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$LOG" 2>&1
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
S=$SECONDS
timeout 90 $P/env $P/bin/trajlut-gpu-check > "$OUT/check-D.txt" 2>&1
echo "gpu-check exit $? in $((SECONDS-S)) s; $(grep -c FAIL "$OUT/check-D.txt") FAIL lines; $(grep RESULT "$OUT/check-D.txt")" >> "$LOG"
for t in test_planner trajlut_collision_batch_tests trajlut_collision_trajectory_tests; do
  timeout 150 $P/env $P/bin/$t > "$OUT/$t.txt" 2>&1
  echo "$t exit $?: $(grep -E '^\[  (PASSED|FAILED|SKIPPED) ' "$OUT/$t.txt" | tr '\n' ' ')" >> "$LOG"
done
tar -czf "$OUT/tests-D.tar.gz" -C "$OUT" test_planner.txt trajlut_collision_batch_tests.txt trajlut_collision_trajectory_tests.txt \
  && rm "$OUT"/test_planner.txt "$OUT"/trajlut_collision_*tests.txt
echo "tests done at +$((SECONDS-S)) s" >> "$LOG"
BUDGET_S=$((540 - SECONDS + S)) bash bench/gpu-suite.sh $P agree cells eval > "$OUT/suite-stdout.txt" 2>&1
echo "suite exit $? at +$((SECONDS-S)) s" >> "$LOG"
grep -E "^###|^# mean|^# GPU call, host side, with|seconds per cell|agreement|bit-identical" "$OUT/summaries.txt" >> "$LOG"
