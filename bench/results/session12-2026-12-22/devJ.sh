#!/usr/bin/env bash
# Session 12 device call J: where the catch GPU call's host time goes (CudaEvaluator's profile of the last call
# per cell, printed by trajlut-bench-planner eval), catch and capture.
set -uo pipefail
P=.devrun12
for f in $P/bin/*.gz $P/lib/*.gz; do gunzip -f "$f"; done
{ date -u; nvidia-smi -L; echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$OUT/devJ.log" 2>&1
for ex in catch capture; do
  echo "### eval examples/$ex.yaml --gpu" >> "$OUT/eval-J.txt"
  timeout 40 $P/env $P/bin/trajlut-bench-planner eval examples/$ex.yaml --gpu >> "$OUT/eval-J.txt" 2>&1
done
grep -E "^###|^# mean|^# GPU call" "$OUT/eval-J.txt" > "$OUT/eval-J-summary.txt"
