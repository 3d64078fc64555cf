#!/usr/bin/env bash
# Session 14 device call D2 (the same machine as D, still warm: /tmp/devD kept): devD.sh's last step again, which had failed
# because run-node-bench.sh removes its refined scenario when it ends: the scenario rebuilt the same way (6 points per axis),
# then the serial baseline of the planner before session 14 (SLSQP in x), alone, and its comparisons.
set -uo pipefail
P=.devrun14
for f in $P/bin/*.gz $P/lib/*.gz; do gunzip -f "$f"; done
LOG=$OUT/devD2.log
{ date -u; nvidia-smi -L; ls -la /tmp/devD/node6/full-4x4.sqlite; } > "$LOG" 2>&1
sed -E "s/(\{param: [a-z_0-9]+, lo: [-0-9.e]+, hi: [-0-9.e]+, n: )[0-9]+\}/\16}/" examples/capture.yaml > examples/.node-bench-capture.yaml
W=/tmp/devD
rm -f $W/plain.sqlite
timeout 60 $P/env $P/bin/trajlut-node-serial-plain examples/.node-bench-capture.yaml --db $W/plain.sqlite --cells 241 --time-cap 35 \
  > $W/plain.txt 2>&1
echo "plain baseline exit $?" >> "$LOG"
$P/env $P/bin/trajlut-compare-tables $W/plain.sqlite $W/node6/full-4x4.sqlite --summary > "$OUT/plain-vs-full.txt" 2>&1
$P/env $P/bin/trajlut-compare-tables $W/plain.sqlite $W/node6/base.sqlite --summary > "$OUT/plain-vs-base.txt" 2>&1
cp $W/plain.txt "$OUT/plain.txt"
