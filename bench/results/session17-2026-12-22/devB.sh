#!/usr/bin/env bash
# Session 17 device call B (the programs of call A, compare-tables at 9d3dea9): the node benchmark at
# 6 points per axis with two full-system runs, the default (4x4) and workers with --seeded-starts 2
# (4x4-s2: a seeded cell runs at most 2 starts, so a cell that ends infeasible costs about half),
# and the two whole tables compared cell by cell: what the "give up on infeasible starts earlier"
# option of issue 5's block would buy in ratio, and what it would cost in statuses.
set -uo pipefail
P=.devrun17
for f in $P/bin/*.gz; do gunzip -f "$f"; done
LOG=$OUT/devB.log
{ date -u; nvidia-smi -L; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$LOG" 2>&1
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
W=/tmp/node6
S=$SECONDS
BASE_CELLS=241 BASE_CAP_S=35 PROBE_S=6 FULL_CAP_S=230 FULL_CONFIGS="4x4 4x4-s2" timeout 540 \
  bash bench/node/run-node-bench.sh --points 6 --bin $P/bin --out "$W" > "$OUT/node-stdout.txt" 2>&1
echo "node exit $? at +$((SECONDS-S)) s" >> "$LOG"
$P/env $P/bin/trajlut-compare-tables "$W/full-4x4.sqlite" "$W/full-4x4-s2.sqlite" \
  --label-a "full 4x4" --label-b "full 4x4, --seeded-starts 2" > "$OUT/full-vs-s2.txt" 2>&1
echo "compare exit $?" >> "$LOG"
grep -E "throughput ratio|ceiling|not converged|^serial baseline|^full system|ended" "$W/summary.txt" >> "$LOG"
grep -E "status|ratio|agreement|cells per status" "$OUT/full-vs-s2.txt" >> "$LOG"
cp "$W/summary.txt" "$OUT/summary.txt"
rm -f "$W"/*.sqlite "$W"/*/*.sqlite
tar czf "$OUT/node-bench.tar.gz" -C "$W" .
