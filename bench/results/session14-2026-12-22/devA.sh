#!/usr/bin/env bash
# Session 14 device call A: every GPU check on 000a62a (session 13 final; its graph key, the description id,
# had not run on a GPU), and the agreement tables.
#  1. trajlut-gpu-check; test_planner, trajlut_collision_batch_tests, trajlut_collision_trajectory_tests on the GPU;
#  2. bench/gpu-suite.sh agree: GPU vs CPU agreement (capture 1200 cells, catch 1000), bit-identical cells.
set -uo pipefail
P=.devrun14
for f in $P/bin/*.gz $P/lib/*.gz; do gunzip -f "$f"; done
LOG=$OUT/devA.log
{ date -u; nvidia-smi -L; nvidia-smi --query-gpu=name,driver_version,power.limit --format=csv,noheader
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$LOG" 2>&1
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
S=$SECONDS
timeout 90 $P/env $P/bin/trajlut-gpu-check > "$OUT/check-A.txt" 2>&1
echo "gpu-check exit $? in $((SECONDS-S)) s; $(grep -c FAIL "$OUT/check-A.txt") FAIL lines; $(grep RESULT "$OUT/check-A.txt")" >> "$LOG"
for t in test_planner trajlut_collision_batch_tests trajlut_collision_trajectory_tests; do
  timeout 150 $P/env $P/bin/$t > "$OUT/$t.txt" 2>&1
  echo "$t exit $?: $(grep -E '^\[  (PASSED|FAILED|SKIPPED) ' "$OUT/$t.txt" | tr '\n' ' ')" >> "$LOG"
done
tar -czf "$OUT/tests-A.tar.gz" -C "$OUT" test_planner.txt trajlut_collision_batch_tests.txt trajlut_collision_trajectory_tests.txt \
  && rm "$OUT"/test_planner.txt "$OUT"/trajlut_collision_*tests.txt
echo "tests done at +$((SECONDS-S)) s" >> "$LOG"
BUDGET_S=$((540 - SECONDS + S)) bash bench/gpu-suite.sh $P agree > "$OUT/suite-stdout.txt" 2>&1
echo "suite exit $? at +$((SECONDS-S)) s" >> "$LOG"
grep -E "^###|^# mean|^# GPU call, host side, with|seconds per cell|agreement|bit-identical" "$OUT/summaries.txt" >> "$LOG"
