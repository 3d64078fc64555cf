#!/usr/bin/env bash
# bench/run-gpu-suite.sh — the figures measured on a GPU machine, in one go.
#
#   bench/run-gpu-suite.sh [--bin DIR] [--out DIR] [--smoke] [STEP...]
#
# Run from the repository root of a CUDA build (cmake -DCMAKE_CUDA_ARCHITECTURES=90 for
# Hopper).  --bin: the programs (default build/bin); --out: the results (default
# /tmp/gpu-suite): suite.txt (machine, commit, each step's command, exit code and seconds) and
# one STEP.txt per step.  Steps, in this order unless named:
#   check       trajlut-gpu-check: GPU vs CPU, 10 M random pairs per pair type, float and
#               double (double bit-identical)
#   collision   trajlut-bench-collision --json collision.json: pairs/s per pair type on the
#               GPU, the CPU and FCL, and the GPU rows' share of the copy bandwidth
#   gpu-call    trajlut-bench-gpu-call: where a planner-sized CUDA call's time goes, per plan
#   agree       bench/node/run-agreement.sh on capture (4^6 grid, 1200 cells) and catch (10^3,
#               1000 cells): same optimum, bit-identical cells
#   planner     trajlut-bench-planner agree (catch 27 cells, capture 12), eval (us per NLP
#               evaluation, GPU and CPU) and cells (seconds per cell: baseline, --gpu,
#               --fast --gpu), both examples
#   farm        trajlut-bench-farm, 200-800 simulated workers (coordinator cells/s)
#   farm-gpu    tests/farm/gpu-run.sh: a job through the daemons on the CUDA backend
#   node        bench/node/run-node-bench.sh --points 5 --no-tables (table cells/hour, node
#               against the serial baseline)
# --smoke: every step at tiny sizes (catch.yaml, a few cells or pairs; about a minute), to check
# that the suite and its programs work, not to measure.
# Each step runs to its end whatever the others did; exit code 0 when every step exited 0,
# 77 when there is no GPU (nothing run), else 1.
set -uo pipefail
BIN=build/bin
OUTDIR=/tmp/gpu-suite
SMOKE=0
STEPS=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --bin) BIN=$2; shift ;;
    --out) OUTDIR=$2; shift ;;
    --smoke) SMOKE=1 ;;
    -h|--help) sed -n '2,/^set -uo/p' "$0" | sed '$d'; exit 0 ;;
    -*) echo "run-gpu-suite.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    *) STEPS+=("$1") ;;
  esac
  shift
done
ALL=(check collision gpu-call agree planner farm farm-gpu node)
[[ ${#STEPS[@]} -gt 0 ]] || STEPS=("${ALL[@]}")
for step in "${STEPS[@]}"; do
  [[ " ${ALL[*]} " == *" $step "* ]] || { echo "run-gpu-suite.sh: unknown step '$step' (steps: ${ALL[*]})" >&2; exit 2; }
done
[[ -f examples/capture.yaml ]] || { echo "run-gpu-suite.sh: run from the repository root" >&2; exit 2; }
[[ -d $BIN ]] || { echo "run-gpu-suite.sh: $BIN is not a folder (build first, or pass --bin DIR)" >&2; exit 2; }
nvidia-smi -L >/dev/null 2>&1 || { echo "run-gpu-suite.sh: no GPU (nvidia-smi -L), nothing run"; exit 77; }
mkdir -p "$OUTDIR"
OUTDIR=$(cd "$OUTDIR" && pwd)
BIN=$(cd "$BIN" && pwd)
{
  echo "== bench/run-gpu-suite.sh$([[ $SMOKE == 1 ]] && echo ' --smoke') ${STEPS[*]}"
  echo "date: $(date -u '+%Y-%m-%d %H:%M:%S UTC')"
  echo "git: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
  nvidia-smi -L
  nvidia-smi --query-gpu=name,driver_version,power.limit --format=csv,noheader
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //'), $(nproc) cores"
} > "$OUTDIR/suite.txt" 2>&1
cat "$OUTDIR/suite.txt"

FAILED=0
# run_into FILE COMMAND...: COMMAND's output appended to FILE, its exit code and seconds to suite.txt.
run_into() {
  local file=$1 t0=$SECONDS rc
  shift
  echo "### $*" >> "$file"
  "$@" >> "$file" 2>&1
  rc=$?
  echo "$(basename "$file"): exit $rc after $((SECONDS - t0)) s: $*" | tee -a "$OUTDIR/suite.txt"
  [[ $rc == 0 ]] || FAILED=1
}

# The sizes of each step: the figures' (default) or tiny ones (--smoke).
if [[ $SMOKE == 0 ]]; then
  CHECK=(); COLLISION=(); GPU_CALL=()
  AGREE_CAPTURE=(--cells 1200); AGREE_CATCH=(--points 10 --cells 1000)
  PLANNER_AGREE=("examples/catch.yaml --cells 27" "examples/capture.yaml --cells 12")
  PLANNER_EVAL=(examples/capture.yaml examples/catch.yaml); EVAL=()
  PLANNER_CELLS=("examples/capture.yaml --cells 24" "examples/catch.yaml --cells 27")
  FARM=(--cells 20000 --client-threads 4 --run 200x1 --run 200x4 --run 400x2 --run 800x2)
  NODE=(--points 5 --no-tables)
else
  CHECK=(--pairs 1000 --frames 2000 --scenario examples/catch.yaml)
  COLLISION=(--only capsule-capsule --cpu-pairs 2000 --fcl-pairs 500 --gpu-pairs 2000 --frames 64 --traj-frames 4
             --budget-s 0.002)
  GPU_CALL=(--scenario examples/catch.yaml --calls 10)
  AGREE_CAPTURE=(--points 2 --cells 2 --threads 1 --cap 20); AGREE_CATCH=(--points 2 --cells 2 --threads 1 --cap 20)
  PLANNER_AGREE=("examples/catch.yaml --cells 1")
  PLANNER_EVAL=(examples/catch.yaml); EVAL=(--cells 1 --repeats 2)
  PLANNER_CELLS=("examples/catch.yaml --cells 1")
  FARM=(--cells 8 --client-threads 1 --run 2x1)
  NODE=(--smoke)
fi
# shellcheck disable=SC2086  # the PLANNER_* entries: a scenario and its --cells, split on purpose
for step in "${STEPS[@]}"; do
  f=$OUTDIR/$step.txt
  : > "$f"
  case $step in
    check) run_into "$f" "$BIN/trajlut-gpu-check" "${CHECK[@]}" ;;
    collision) run_into "$f" "$BIN/trajlut-bench-collision" --json "$OUTDIR/collision.json" "${COLLISION[@]}" ;;
    gpu-call) run_into "$f" "$BIN/trajlut-bench-gpu-call" "${GPU_CALL[@]}" ;;
    agree)
      run_into "$f" bash bench/node/run-agreement.sh --bin "$BIN" --out "$OUTDIR/agree-capture" "${AGREE_CAPTURE[@]}"
      run_into "$f" bash bench/node/run-agreement.sh --bin "$BIN" --out "$OUTDIR/agree-catch" \
        --scenario examples/catch.yaml "${AGREE_CATCH[@]}" ;;
    planner)
      for args in "${PLANNER_AGREE[@]}"; do run_into "$f" "$BIN/trajlut-bench-planner" agree $args; done
      for ex in "${PLANNER_EVAL[@]}"; do
        run_into "$f" "$BIN/trajlut-bench-planner" eval "$ex" "${EVAL[@]}" --gpu
        run_into "$f" "$BIN/trajlut-bench-planner" eval "$ex" "${EVAL[@]}"
      done
      for args in "${PLANNER_CELLS[@]}"; do
        for flags in "" "--gpu" "--fast --gpu"; do
          run_into "$f" "$BIN/trajlut-bench-planner" cells $args $flags
        done
      done ;;
    farm)
      run_into "$f" "$BIN/trajlut-bench-farm" --scenario examples/catch.yaml --db-dir "$OUTDIR" "${FARM[@]}" ;;
    farm-gpu) run_into "$f" bash tests/farm/gpu-run.sh --bin "$BIN" --out "$OUTDIR/farm-gpu" ;;
    node) run_into "$f" bash bench/node/run-node-bench.sh --bin "$BIN" --out "$OUTDIR/node" "${NODE[@]}" ;;
  esac
done
echo "done: $([[ $FAILED == 0 ]] && echo 'every step exited 0' || echo 'some step failed (see above)')" |
  tee -a "$OUTDIR/suite.txt"
exit "$FAILED"
