#!/usr/bin/env bash
# Session 12 device call C: the rows kernel with its per-via tables staged in shared memory (catch only):
# DeviceRows.* bit for bit, then catch cells (device rows vs --cpu-rows, baseline and --fast) and eval --gpu.
set -uo pipefail
P=.devrun12
for f in $P/bin/*.gz $P/lib/*.gz; do gunzip -f "$f"; done
LOG=$OUT/devC.log
{ date -u; nvidia-smi -L; echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$LOG" 2>&1
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
timeout 60 $P/env $P/bin/test_planner --gtest_filter='DeviceRows.*' > "$OUT/test-device-rows-C.txt" 2>&1
echo "test_planner exit $?: $(grep -E '^\[  (PASSED|FAILED|SKIPPED) ' "$OUT/test-device-rows-C.txt" | tr '\n' ' ')" >> "$LOG"
C=$OUT/cells-C.txt
for rep in 1 2; do
  for fast in "" --fast; do
    for rows in "" --cpu-rows; do
      echo "### cells examples/catch.yaml --cells 27 --gpu $fast $rows (repeat $rep)" >> "$C"
      timeout 40 $P/env $P/bin/trajlut-bench-planner cells examples/catch.yaml --cells 27 --gpu $fast $rows >> "$C" 2>&1
    done
  done
done
echo "### eval examples/catch.yaml --gpu" >> "$C"
timeout 40 $P/env $P/bin/trajlut-bench-planner eval examples/catch.yaml --gpu >> "$C" 2>&1
grep -E "^###|seconds per cell|^# mean" "$C" > "$OUT/cells-C-summary.txt"
