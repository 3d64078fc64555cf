#!/usr/bin/env bash
# Session 16 device call 2: the CPU rows of trajlut-bench-collision on this host's Xeon with the
# AVX-512 kernels (the dispatcher's choice) and with the AVX2 ones (--isa), alternated, for the
# two pair types whose full results are under 10x FCL there.
set -uo pipefail
P=.devrun16
for f in $P/bin/*.gz; do gunzip -f "$f"; done
{ date -u; nvidia-smi -L; echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"
  for round in 1 2; do
    for isa in avx512 avx2; do
      for p in sphere-sphere capsule-capsule; do
        echo "== round $round --isa $isa --only $p"
        timeout 60 $P/env $P/bin/trajlut-bench-collision --only $p --isa $isa --gpu-pairs 1000000 --fcl-pairs 100000 \
          | grep -E "^(cpu1|trajcpu|fcl1)|CPU kernels"
      done
    done
  done; } > "$OUT/isa.txt" 2>&1
cat "$OUT/isa.txt"
