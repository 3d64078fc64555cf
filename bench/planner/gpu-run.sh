#!/usr/bin/env bash
# Planner measurements for the GPU machine: GPU-vs-CPU agreement (same cells, cold starts,
# CPU double vs GPU double collision: same optimum = same status, cost within 1e-6 relative,
# joints within 1e-4 rad at every via point) and seconds per cell, baseline vs fast.
#
# On the build machine (Debian 12, nvcc 13.0), from the repo root:
#   cmake -S . -B build-gpu -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CUDA_ARCHITECTURES=90
#   cmake --build build-gpu --target trajlut-bench-planner -j2
#   /work/shared/tools/gpu-pack .devrun-planner build-gpu/bin/trajlut-bench-planner
#   strip .devrun-planner/bin/trajlut-bench-planner   # 78 MB with debug info -> 11 MB (15 MB packed; limit 64 MiB)
#   echo /.devrun-planner/ >> .git/info/exclude
# (checked 2026-12-14 18:18 UTC: builds with CUDA for sm_90, packs to 15 MB; without a GPU `agree` says
#  "no usable CUDA device" and exits 1.)
# On the GPU machine, from the repo root (examples/ are tracked files; .devrun-planner carried):
#   bash bench/planner/gpu-run.sh .devrun-planner "$OUT"
# Writes OUT/planner-gpu-agree.txt and OUT/planner-gpu.txt (copy them to bench/results/).
# About 6-8 minutes on one H100/H200 (single-threaded cells).
set -euo pipefail
dev=${1:-.devrun-planner}
out=${2:-bench/results}
mkdir -p "$out"
bench() { "$dev/env" "$dev/bin/trajlut-bench-planner" "$@"; }
header() { echo "# $(nvidia-smi -L | head -1); $(date -u '+%Y-%m-%d %H:%M UTC'); trajlut-bench-planner $*"; }
{
  header agree
  # agree exits 2 when some cell differs: the table says which; keep going.
  bench agree examples/catch.yaml --cells 27 || true
  bench agree examples/capture.yaml --cells 12 || true
} > "$out/planner-gpu-agree.txt" 2>&1
{
  for ex in catch capture; do
    n=27; [ "$ex" = capture ] && n=12
    header cells "examples/$ex.yaml --cells $n (baseline: CPU, cold)"
    bench cells "examples/$ex.yaml" --cells "$n"
    header cells "examples/$ex.yaml --cells $n --fast --gpu"
    bench cells "examples/$ex.yaml" --cells "$n" --fast --gpu
  done
} > "$out/planner-gpu.txt" 2>&1
