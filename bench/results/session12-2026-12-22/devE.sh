#!/usr/bin/env bash
# Session 12 device call E: kernel durations of the planner's GPU call with device rows (catch), by ncu.
set -uo pipefail
P=.devrun12
for f in $P/bin/*.gz $P/lib/*.gz; do [[ -e $f ]] && gunzip -f "$f"; done
{ date -u; nvidia-smi -L; which ncu; } > "$OUT/devE.log" 2>&1
timeout 200 ncu --clock-control none -k 'regex:softmin_row_kernel|frame_row_kernel' --launch-skip 200 --launch-count 8 \
  --metrics gpu__time_duration.sum,sm__cycles_elapsed.max,smsp__inst_executed.sum \
  $P/env $P/bin/trajlut-bench-planner eval examples/catch.yaml --gpu --cells 1 --repeats 100 > "$OUT/ncu-catch.txt" 2>&1
echo "ncu exit $?" >> "$OUT/devE.log"
grep -E "frame_row_kernel|softmin_row_kernel|gpu__time_duration|sm__cycles|inst_executed" "$OUT/ncu-catch.txt" | head -60 > "$OUT/ncu-summary.txt"
