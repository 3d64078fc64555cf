#!/usr/bin/env bash
# Session 14 device call D: call B's node benchmark again on another host (the same programs), and on the same host the serial
# baseline of the planner before session 14 (SLSQP in x: trajlut-node-serial-plain, 73d3510 with SolverConfig::precondition
# false, built CPU-only), alone after the benchmark: what the full system gained against the serial planner as it was.
set -uo pipefail
P=.devrun14
for f in $P/bin/*.gz $P/lib/*.gz; do gunzip -f "$f"; done
LOG=$OUT/devD.log
{ date -u; nvidia-smi -L; echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"; } > "$LOG" 2>&1
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
S=$SECONDS
W=/tmp/devD; mkdir -p $W
BASE_CELLS=241 BASE_CAP_S=35 PROBE_S=4 FULL_CAP_S=230 FULL_CONFIGS=4x4 timeout 330 \
  bash bench/node/run-node-bench.sh --points 6 --bin $P/bin --out $W/node6 > "$OUT/node-stdout.txt" 2>&1
echo "node exit $? at +$((SECONDS-S)) s" >> "$LOG"
grep -E "throughput ratio|not converged|^serial baseline|^full system" $W/node6/summary.txt >> "$LOG"
timeout 60 $P/env $P/bin/trajlut-node-serial-plain examples/.node-bench-capture.yaml --db $W/plain.sqlite --cells 241 --time-cap 35 \
  > $W/plain.txt 2>&1
echo "plain baseline exit $? at +$((SECONDS-S)) s" >> "$LOG"
$P/env $P/bin/trajlut-compare-tables $W/plain.sqlite $W/node6/full-4x4.sqlite --summary > "$OUT/plain-vs-full.txt" 2>&1
$P/env $P/bin/trajlut-compare-tables $W/plain.sqlite $W/node6/base.sqlite --summary > "$OUT/plain-vs-base.txt" 2>&1
{ echo "== plain baseline vs full system"; cat "$OUT/plain-vs-full.txt"; echo "== plain baseline vs preconditioned baseline"; cat "$OUT/plain-vs-base.txt"; } >> "$LOG"
cp $W/node6/summary.txt "$OUT/summary.txt"
tar -czf "$OUT/node-bench.tar.gz" --exclude='*.sqlite*' -C $W node6 plain.txt
