#!/usr/bin/env bash
# Session 12 device calls C, D, F, G and H (catch only; one call per version of the rows kernel, README.md):
#   bash bench/results/session12-2026-12-22/dev-catch-ab.sh CALL [ncu]
# DeviceRows.* bit for bit, catch cells (device rows vs --cpu-rows, baseline and --fast, twice), eval --gpu,
# and with `ncu` (calls F, G, H) the two kernels' durations.  Files: devCALL.log, test-device-rows-CALL.txt,
# cells-CALL.txt, cells-CALL-summary.txt, ncu-CALL.txt.
set -uo pipefail
X=${1:?usage: dev-catch-ab.sh CALL [ncu]}
P=.devrun12
for f in $P/bin/*.gz $P/lib/*.gz; do [[ -e $f ]] && gunzip -f "$f"; done
LOG=$OUT/dev$X.log
{ date -u; nvidia-smi -L; echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$LOG" 2>&1
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
T=$OUT/test-device-rows-$X.txt
timeout 60 $P/env $P/bin/test_planner --gtest_filter='DeviceRows.*' > "$T" 2>&1
echo "test_planner exit $?: $(grep -E '^\[  (PASSED|FAILED|SKIPPED) ' "$T" | tr '\n' ' ')" >> "$LOG"
C=$OUT/cells-$X.txt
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
grep -E "^###|seconds per cell|^# mean" "$C" > "$OUT/cells-$X-summary.txt"
if [[ ${2:-} == ncu ]]; then
  timeout 120 ncu --clock-control none -k 'regex:softmin_row_kernel|frame_row_kernel' --launch-skip 200 --launch-count 6 \
    --metrics gpu__time_duration.sum,sm__cycles_elapsed.max \
    $P/env $P/bin/trajlut-bench-planner eval examples/catch.yaml --gpu --cells 1 --repeats 100 > "$OUT/ncu-$X.txt" 2>&1
  grep -E "_kernel|gpu__time_duration" "$OUT/ncu-$X.txt" | sed 's/(SoftminRowArgs.*//; s/(kernels::RowArgs.*//' \
    >> "$OUT/cells-$X-summary.txt"
fi
