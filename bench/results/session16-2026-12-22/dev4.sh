#!/usr/bin/env bash
# Session 16 device call 4: are the Xeon's slow full results its cache-line-split stores?  Two CPU-only
# builds of trajlut-bench-collision at 00810e6: "records" as committed (double full results stored as
# 8 records of 80 bytes, one 64-byte + one 16-byte store each, most 64-byte stores across a cache
# line) and "consecutive" (double blocks through store_records8_consecutive, the float path's: the
# 640 bytes as ten whole 64-byte pieces), alternated, two rounds, CPU rows only.
set -uo pipefail
P=.devrun17
for f in $P/bin/*.gz; do gunzip -f "$f"; done
{ date -u; nvidia-smi -L; echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"
  for round in 1 2; do
    for b in records consecutive; do
      for p in sphere-sphere capsule-capsule; do
        echo "== round $round $b --only $p"
        timeout 60 $P/env $P/bin/bench-$b --only $p --fcl-pairs 30000 2>/dev/null | grep -E "^(trajcpu|fcl1)|CPU kernels"
      done
    done
  done; } > "$OUT/stores.txt" 2>&1
cat "$OUT/stores.txt"
