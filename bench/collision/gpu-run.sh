#!/usr/bin/env bash
# On the GPU machine, from the repository root, with the programs packed here by
#   /work/shared/tools/gpu-pack PACK build-h2/bin/trajlut-gpu-check build-h2/bin/trajlut-bench-collision &&
#     strip PACK/bin/* && gzip PACK/bin/*
# (PACK carried along; default .devrun):
#   bash bench/collision/gpu-run.sh [PACK]
# the GPU-vs-CPU check (it reads examples/capture.yaml from the repository),
# then the benchmark; everything goes to $OUT: collision-device.txt,
# collision-check.txt, collision-bench.txt, collision-bench.json.
# Both programs share one budget of BUDGET_S seconds (default 285, for a
# 5-minute device call): the check may take CHECK_S of it (default 170), the
# benchmark what is left (its GPU rows come first; a cut-off run keeps the
# rows printed so far but writes no json); BENCH_ARGS are passed to it (for
# example "--cpu-pairs 300000 --fcl-pairs 50000" to shorten its CPU and FCL
# rows).  Elapsed seconds of each go to collision-device.txt.
# Exit code: the check's.
set -uo pipefail
pack=${1:-.devrun}
out=${OUT:-collision-out}
budget=${BUDGET_S:-285}
check_s=${CHECK_S:-170}
mkdir -p "$out"
start=$SECONDS
# Programs gzipped to travel (gzip PACK/bin/*: the device code makes each
# about 20 MB stripped, 6-7 MB gzipped) are unpacked in place first.
for packed in "$pack"/bin/*.gz; do
  if [[ -e $packed ]]; then gunzip -f "$packed" || exit 1; fi
done
{
  nvidia-smi -L
  date -u
  nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.mem,power.limit --format=csv
  nproc
} 2>&1 | tee "$out/collision-device.txt"
timeout "$check_s" "$pack/env" "$pack/bin/trajlut-gpu-check" 2>&1 | tee "$out/collision-check.txt"
check=${PIPESTATUS[0]}
check_elapsed=$((SECONDS - start))
echo "trajlut-gpu-check: exit code $check after $check_elapsed s (124: cut off at $check_s s)" |
  tee -a "$out/collision-device.txt"
left=$((budget - check_elapsed))
if ((left < 30)); then left=30; fi
# shellcheck disable=SC2086  # BENCH_ARGS: several words
timeout "$left" "$pack/env" "$pack/bin/trajlut-bench-collision" --json "$out/collision-bench.json" ${BENCH_ARGS:-} 2>&1 |
  tee "$out/collision-bench.txt"
bench=${PIPESTATUS[0]}
echo "trajlut-bench-collision: exit code $bench after $((SECONDS - start - check_elapsed)) s (124: cut off at $left s)" |
  tee -a "$out/collision-device.txt"
echo "trajlut-gpu-check exit code: $check"
exit "$check"
