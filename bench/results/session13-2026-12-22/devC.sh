#!/usr/bin/env bash
# Session 13 device call C: streaming stores for the pinned uploads (programs: the working tree after 907c438,
# trajlut-bench-planner; trajlut-bench-planner-907 = the same without them), and the kernels' stall reasons.
#  1. host_probe: plain vs streaming stores into the pinned buffer after 8 MB of other writes;
#  2. ncu: per-reason stall cycles of catch's two kernels; the rows kernel's source lines by stall samples;
#  3. eval catch --gpu, streaming (new) vs plain (907) alternated twice; then gpu-suite cells (new).
set -uo pipefail
P=.devrun13
for f in $P/bin/*.gz $P/lib/*.gz; do gunzip -f "$f"; done
LOG=$OUT/devC.log
{ date -u; nvidia-smi -L; echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$LOG" 2>&1
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
S=$SECONDS
timeout 60 $P/env $P/bin/host_probe > "$OUT/probe-C.txt" 2>&1; echo "probe exit $?" >> "$LOG"
EV=(eval examples/catch.yaml --gpu --cells 1 --repeats 200)
timeout 120 ncu --cache-control none --clock-control none -k 'regex:softmin_row_kernel|frame_row_kernel' \
  --launch-skip 400 --launch-count 2 --metrics 'regex:^smsp__average_warps_issue_stalled_.*_per_issue_active\.ratio$,smsp__inst_executed.sum,gpu__time_duration.sum' \
  $P/env $P/bin/trajlut-bench-planner "${EV[@]}" > "$OUT/ncu-stalls-C.txt" 2>&1
echo "ncu stalls exit $? at +$((SECONDS-S)) s" >> "$LOG"
W=$(mktemp -d)
timeout 120 ncu --cache-control none --clock-control none -k 'regex:softmin_row_kernel' --launch-skip 200 --launch-count 1 \
  --section SourceCounters --section WarpStateStats --import-source yes -o "$W/rows" \
  $P/env $P/bin/trajlut-bench-planner "${EV[@]}" > "$W/ncu-rows-run.txt" 2>&1
echo "ncu rows exit $? at +$((SECONDS-S)) s" >> "$LOG"
for how in cuda sass; do
  timeout 60 ncu -i "$W/rows.ncu-rep" --page source --csv --print-source $how > "$W/rows-source-$how.csv" 2> "$W/rows-source-$how.err"
  echo "source page $how exit $? ($(wc -l < "$W/rows-source-$how.csv") lines)" >> "$LOG"
done
tar -czf "$OUT/ncu-rows-C.tar.gz" -C "$W" .
for round in 1 2; do
  for b in trajlut-bench-planner trajlut-bench-planner-907; do
    echo "### round $round $b eval examples/catch.yaml --gpu" >> "$OUT/eval-C.txt"
    timeout 40 $P/env $P/bin/$b eval examples/catch.yaml --gpu >> "$OUT/eval-C.txt" 2>&1
    echo "eval $b exit $? at +$((SECONDS-S)) s" >> "$LOG"
  done
done
grep -E "^###|^# mean|^# GPU call, host side, with" "$OUT/eval-C.txt" >> "$LOG"
BUDGET_S=$((450 - SECONDS + S)) bash bench/gpu-suite.sh $P cells > "$OUT/suite-stdout.txt" 2>&1
echo "suite exit $? at +$((SECONDS-S)) s" >> "$LOG"
grep -E "^###|seconds per cell" "$OUT/summaries.txt" >> "$LOG"
