#!/usr/bin/env bash
# Session 16 device call 3: the CPU trajectory rows on the GPU host's Xeon at 8 frames a call
# (4,096 pairs, 330 KB of full results: in the core's L2; the planner's capture calls are 62 pairs
# x 40 frames = 200 KB) against the benchmark's default 64 (2.6 MB), alternated, two rounds.
set -uo pipefail
P=.devrun16
for f in $P/bin/*.gz; do gunzip -f "$f"; done
{ date -u; nvidia-smi -L; echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"
  grep -m1 -E '^cache size' /proc/cpuinfo; lscpu | grep -E 'L1d|L2|L3'
  for round in 1 2; do
    for frames in 64 8; do
      for p in sphere-sphere capsule-capsule; do
        echo "== round $round --traj-frames $frames --only $p"
        timeout 60 $P/env $P/bin/trajlut-bench-collision --only $p --traj-frames $frames --gpu-pairs 1000000 \
          --fcl-pairs 100000 2>/dev/null | grep -E "^(trajcpu|fcl1)|CPU kernels"
      done
    done
  done; } > "$OUT/frames.txt" 2>&1
cat "$OUT/frames.txt"
