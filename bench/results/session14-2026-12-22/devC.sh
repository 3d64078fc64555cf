#!/usr/bin/env bash
# Session 14 device call C: the preconditioned planner's GPU agreement and seconds per cell (the programs of call B).
#  bench/gpu-suite.sh agree cells eval: GPU vs CPU collision agreement (capture 4^6 1200 cells, catch 10^3 1000), bit-identical
#  cells; seconds per cell and their split (both examples, cold starts and fast, GPU); per-evaluation split (GPU and CPU).
set -uo pipefail
P=.devrun14
LOG=$OUT/devC.log
{ date -u; nvidia-smi -L; nvidia-smi --query-gpu=name,driver_version,power.limit --format=csv,noheader
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$LOG" 2>&1
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
S=$SECONDS
BUDGET_S=540 bash bench/gpu-suite.sh $P agree cells eval > "$OUT/suite-stdout.txt" 2>&1
echo "suite exit $? at +$((SECONDS-S)) s" >> "$LOG"
grep -E "^###|^# mean|seconds per cell|agreement|bit-identical" "$OUT/summaries.txt" >> "$LOG"
