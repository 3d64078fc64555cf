#!/usr/bin/env bash
# Session 13 device call A: the GPU side of 5702f75 checked (programs: 5702f75 + the rows call as a CUDA graph), and where the host time of a small call goes.
#  1. host_probe (this folder): clock, cudaSetDevice, the poses' copy into pinned memory, launch and graph costs;
#  2. trajlut-gpu-check; test_planner (DeviceRows.* etc.) on the GPU;
#  3. trajlut-bench-gpu-call on catch (per-group kernel times); trajlut-bench-planner eval catch --gpu, the rows
#     call as one captured graph (default) and on the stream, alternated.
set -uo pipefail
P=.devrun13
for f in $P/bin/*.gz $P/lib/*.gz; do gunzip -f "$f"; done
LOG=$OUT/devA.log
{ date -u; nvidia-smi -L; nvidia-smi --query-gpu=name,driver_version,power.limit --format=csv,noheader
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"
  echo "clocksource: $(cat /sys/devices/system/clocksource/clocksource0/current_clocksource)"; } > "$LOG" 2>&1
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
S=$SECONDS
timeout 60 $P/env $P/bin/host_probe > "$OUT/probe-A.txt" 2>&1; echo "probe exit $?" >> "$LOG"
timeout 90 $P/env $P/bin/trajlut-gpu-check > "$OUT/check-A.txt" 2>&1
echo "gpu-check exit $? in $((SECONDS-S)) s; $(grep -c FAIL "$OUT/check-A.txt") FAIL lines; $(grep RESULT "$OUT/check-A.txt")" >> "$LOG"
for t in test_planner trajlut_collision_batch_tests; do
  timeout 150 $P/env $P/bin/$t > "$OUT/$t-A.txt" 2>&1
  echo "$t exit $?: $(grep -E '^\[  (PASSED|FAILED|SKIPPED) ' "$OUT/$t-A.txt" | tr '\n' ' ')" >> "$LOG"
done
timeout 100 $P/env $P/bin/trajlut-bench-gpu-call --scenario examples/catch.yaml > "$OUT/gpu-call-A.txt" 2>&1
echo "gpu-call exit $? at +$((SECONDS-S)) s" >> "$LOG"
# The rows call as one graph (default) against the kernels on the stream, alternated, same machine.
for round in 1 2; do
  for plan in auto/auto auto/auto/stream; do
    echo "### round $round TRAJLUT_CUDA_CALL=$plan eval examples/catch.yaml --gpu" >> "$OUT/eval-A.txt"
    TRAJLUT_CUDA_CALL=$plan timeout 40 $P/env $P/bin/trajlut-bench-planner eval examples/catch.yaml --gpu >> "$OUT/eval-A.txt" 2>&1
    echo "eval $plan exit $? at +$((SECONDS-S)) s" >> "$LOG"
  done
done
grep -E "^###|^# mean|^# GPU call" "$OUT/eval-A.txt" >> "$LOG"
