#!/usr/bin/env bash
# us per NLP evaluation (dynamics / batch / rows + chaining) of two builds of trajlut-bench-planner,
# interleaved, CPU and GPU collision, capture and catch: the before/after check of a planner change
# on the GPU machine.
#
# Build both with CUDA (e.g. the lead's build-h2 for the new commit, a clean worktree for the old one),
# pack them into one folder under two names:
#   /work/shared/tools/gpu-pack .devrun build-h2/bin/trajlut-bench-planner
#   cp <old build>/bin/trajlut-bench-planner .devrun/bin/trajlut-bench-planner-before
# On the GPU machine, from the repo root:
#   bash bench/planner/gpu-eval-ab.sh .devrun trajlut-bench-planner-before trajlut-bench-planner "$OUT"
# (.gz programs are unpacked first.)  Writes OUT/planner-eval-ab.txt.  About 3-4 minutes on one H100
# (10 cells solved per run, 2 runs per build and configuration, one process at a time).
set -euo pipefail
dev=${1:?usage: gpu-eval-ab.sh DEVRUN PROGRAM_BEFORE PROGRAM_AFTER [OUT]}
before=${2:?usage: gpu-eval-ab.sh DEVRUN PROGRAM_BEFORE PROGRAM_AFTER [OUT]}
after=${3:?usage: gpu-eval-ab.sh DEVRUN PROGRAM_BEFORE PROGRAM_AFTER [OUT]}
out=${4:-bench/results}
mkdir -p "$out"
for p in "$before" "$after"; do
  if [[ ! -x $dev/bin/$p && -e $dev/bin/$p.gz ]]; then gunzip -f "$dev/bin/$p.gz"; chmod +x "$dev/bin/$p"; fi
done
for f in "$dev"/lib/*.gz; do [[ -e $f ]] && gunzip -f "$f"; done
{
  echo "# $(nvidia-smi -L | head -1); $(nproc) cores; $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "# before = $before, after = $after: trajlut-bench-planner eval SCENARIO --cells 10 --repeats 200 [--gpu]"
  for ex in capture catch; do
    for flag in "" --gpu; do
      for run in 1 2; do
        for p in "$before" "$after"; do
          echo "## $p $ex ${flag:-(CPU)} run $run, load $(cut -d' ' -f1-3 /proc/loadavg)"
          timeout 60 "$dev/env" "$dev/bin/$p" eval "examples/$ex.yaml" --cells 10 --repeats 200 $flag | tail -1 || echo "rc $?"
        done
      done
    done
  done
} > "$out/planner-eval-ab.txt" 2>&1
