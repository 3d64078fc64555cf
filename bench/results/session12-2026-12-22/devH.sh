#!/usr/bin/env bash
# Session 12 device call H: the rows kernel by programmatic dependent launch (its table staging overlapping the frame kernel)
# (catch): DeviceRows.* bit for bit, catch cells (device rows vs --cpu-rows, baseline and --fast), eval --gpu,
# and the two kernels' durations by ncu.
set -uo pipefail
P=.devrun12
for f in $P/bin/*.gz $P/lib/*.gz; do gunzip -f "$f"; done
LOG=$OUT/devH.log
{ date -u; nvidia-smi -L; echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$LOG" 2>&1
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
timeout 60 $P/env $P/bin/test_planner --gtest_filter='DeviceRows.*' > "$OUT/test-device-rows-H.txt" 2>&1
echo "test_planner exit $?: $(grep -E '^\[  (PASSED|FAILED|SKIPPED) ' "$OUT/test-device-rows-H.txt" | tr '\n' ' ')" >> "$LOG"
C=$OUT/cells-H.txt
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
grep -E "^###|seconds per cell|^# mean" "$C" > "$OUT/cells-H-summary.txt"
timeout 120 ncu --clock-control none -k 'regex:softmin_row_kernel|frame_row_kernel' --launch-skip 200 --launch-count 6 \
  --metrics gpu__time_duration.sum,sm__cycles_elapsed.max \
  $P/env $P/bin/trajlut-bench-planner eval examples/catch.yaml --gpu --cells 1 --repeats 100 > "$OUT/ncu-H.txt" 2>&1
grep -E "_kernel|gpu__time_duration" "$OUT/ncu-H.txt" | sed 's/(SoftminRowArgs.*//; s/(kernels::RowArgs.*//' >> "$OUT/cells-H-summary.txt"
