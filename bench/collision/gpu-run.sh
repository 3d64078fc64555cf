#!/usr/bin/env bash
# On the GPU machine, from the repository root, with the programs packed here by
#   /work/shared/tools/gpu-pack PACK build-h2/bin/trajlut-gpu-check build-h2/bin/trajlut-bench-collision
# (PACK carried along; default .devrun):
#   bash bench/collision/gpu-run.sh [PACK]
# the GPU-vs-CPU check (it reads examples/capture.yaml from the repository),
# then the benchmark; everything goes to $OUT (about 4-5 minutes on an H100).
# Exit code: the check's.
set -uo pipefail
pack=${1:-.devrun}
out=${OUT:-collision-out}
mkdir -p "$out"
{
  nvidia-smi -L
  date -u
  nvidia-smi --query-gpu=name,driver_version,clocks.sm,clocks.mem,power.limit --format=csv
  nproc
} 2>&1 | tee "$out/collision-device.txt"
timeout 300 "$pack/env" "$pack/bin/trajlut-gpu-check" 2>&1 | tee "$out/collision-check.txt"
check=${PIPESTATUS[0]}
timeout 280 "$pack/env" "$pack/bin/trajlut-bench-collision" --json "$out/collision-bench.json" 2>&1 |
  tee "$out/collision-bench.txt"
echo "trajlut-gpu-check exit code: $check"
exit "$check"
