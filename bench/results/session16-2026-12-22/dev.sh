#!/usr/bin/env bash
# Session 16 device call (834f8ae programs, CUDA build for sm_90): the CPU trajectory layout's new
# vectorized placement (place_geometries) against the GPU path and against place() on this host's
# Xeon (AVX-512 on another vendor's cores than the dev VM's Zen 5):
#   1. the collision test programs, whole (their CUDA tests compare GPU and CPU evaluators; the
#      TrajectoryKernels tests run every ISA this CPU has, bit for bit against place() + the scalar bodies);
#   2. the planner's DeviceRows tests (GPU soft-min rows = the CPU rows, bit for bit);
#   3. trajlut-gpu-check (GPU vs CPU, 10 M random pairs per type, float and double, and the trajectory
#      layout with capture.yaml);
#   4. trajlut-bench-collision for sphere-sphere and capsule-capsule (CPU rows on this Xeon core, FCL, GPU).
set -uo pipefail
P=.devrun16
for f in $P/bin/*.gz; do gunzip -f "$f"; done
[[ -e /work/main/examples ]] || { mkdir -p /work && ln -sfn "$PWD" /work/main; }
LOG=$OUT/dev.log
{ date -u; nvidia-smi -L; nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2-), $(nproc) cores"
  grep -m1 -o 'avx512[a-z]*' /proc/cpuinfo | head -1; } > "$LOG" 2>&1
step() { local name=$1; shift; local s=$SECONDS; "$@" > "$OUT/$name.txt" 2>&1; echo "$name: exit $? in $((SECONDS - s)) s" >> "$LOG"; }
step batch-tests timeout 120 $P/env $P/bin/trajlut_collision_batch_tests
step trajectory-tests timeout 120 $P/env $P/bin/trajlut_collision_trajectory_tests
step device-rows timeout 120 $P/env $P/bin/test_planner --gtest_filter='DeviceRows.*:PlannerCells.*Gpu*:PlannerCells.*Cuda*'
step gpu-check timeout 150 $P/env $P/bin/trajlut-gpu-check
{ for p in sphere-sphere capsule-capsule; do
    timeout 90 $P/env $P/bin/trajlut-bench-collision --only $p --fcl-pairs 100000
  done; } > "$OUT/bench.txt" 2>&1
echo "bench: exit $?" >> "$LOG"
grep -hE "tests? (passed|failed)|PASSED|FAILED|SKIPPED" "$OUT"/batch-tests.txt "$OUT"/trajectory-tests.txt "$OUT"/device-rows.txt >> "$LOG"
tail -5 "$OUT/gpu-check.txt" >> "$LOG"
