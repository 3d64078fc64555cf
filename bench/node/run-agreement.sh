#!/usr/bin/env bash
# bench/node/run-agreement.sh — GPU vs CPU collision, same cold starts, on many cells.
#
#   bench/node/run-agreement.sh [--bin DIR] [--out DIR] [--scenario FILE] [--points K] [--cells N]
#                               [--threads P] [--cap S]
#
# Run from the repository root on a machine with a GPU (without one it exits 77, nothing run).
# Programs come from --bin (default build/bin: trajlut-node-serial, trajlut-compare-tables);
# results go to --out (default /tmp/agreement).  The scenario's grid (default
# examples/capture.yaml) is refined to K points per axis (default 4: capture.yaml's 3^6 = 729
# cells become 4^6 = 4096), N cells (default 1200) are spread over it, and each is solved twice
# by trajlut-node-serial, cold starts, double precision: once with CPU collision, once with GPU
# collision.  Both runs go at the same time, P solver threads each (default: half the cores),
# every cell a single-threaded solve, so a cell's result does not depend on P.  No new cell
# after S seconds (default 240).
# trajlut-compare-tables then counts the cells that reach the same optimum (cost within 1e-6
# relative, joint trajectories within 1e-4 rad) among the cells both runs solved, and those whose
# results are bit-identical (the double GPU collision path is bit-identical to the CPU's, so every
# cell should be).
# Results in --out: summary.txt, compare.txt (per cell), cpu.txt / gpu.txt (per-cell logs),
# their stderr, grid.txt and both tables (cpu.sqlite, gpu.sqlite).
set -euo pipefail
BIN=build/bin
OUTDIR=/tmp/agreement
SCENARIO=examples/capture.yaml
POINTS=4
CELLS=1200
THREADS=$(( $(nproc) / 2 > 0 ? $(nproc) / 2 : 1 ))
CAP=240
while [[ $# -gt 0 ]]; do
  case "$1" in
    --bin) BIN=$2; shift ;;
    --out) OUTDIR=$2; shift ;;
    --scenario) SCENARIO=$2; shift ;;
    --points) POINTS=$2; shift ;;
    --cells) CELLS=$2; shift ;;
    --threads) THREADS=$2; shift ;;
    --cap) CAP=$2; shift ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d'; exit 0 ;;
    *) echo "run-agreement.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
[[ $POINTS =~ ^[1-9][0-9]*$ ]] || { echo "run-agreement.sh: --points must be a positive integer" >&2; exit 2; }
[[ -f $SCENARIO ]] || { echo "run-agreement.sh: scenario $SCENARIO not found (run from the repository root)" >&2; exit 2; }
for prog in trajlut-node-serial trajlut-compare-tables; do
  [[ -x "$BIN/$prog" ]] || { echo "run-agreement.sh: $BIN/$prog missing (build it, or pass --bin DIR)" >&2; exit 2; }
done
nvidia-smi -L >/dev/null 2>&1 || { echo "run-agreement.sh: no GPU (nvidia-smi -L), nothing run"; exit 77; }
mkdir -p "$OUTDIR"
OUTDIR=$(cd "$OUTDIR" && pwd)
# The refined scenario sits beside the original: its robot files are relative to it.
REFINED="$(dirname "$SCENARIO")/.agreement-$(basename "$SCENARIO")"
sed -E "s/(\{param: [a-z_0-9]+, lo: [-0-9.e]+, hi: [-0-9.e]+, n: )[0-9]+\}/\1$POINTS}/" "$SCENARIO" > "$REFINED"
trap 'rm -f "$REFINED"' EXIT
WORK=$OUTDIR
rm -f "$WORK"/cpu.sqlite* "$WORK"/gpu.sqlite*
grep 'param:' "$REFINED" > "$WORK/grid.txt"
T0=$(date +%s)
"$BIN/trajlut-node-serial" "$REFINED" --db "$WORK/cpu.sqlite" --cells "$CELLS" --threads "$THREADS" \
  --time-cap "$CAP" > "$WORK/cpu.txt" 2> "$WORK/cpu.err" &
CPU_PID=$!
"$BIN/trajlut-node-serial" "$REFINED" --db "$WORK/gpu.sqlite" --cells "$CELLS" --threads "$THREADS" \
  --time-cap "$CAP" --gpu > "$WORK/gpu.txt" 2> "$WORK/gpu.err" &
GPU_PID=$!
rc=0
wait "$CPU_PID" || { echo "CPU run failed:"; cat "$WORK/cpu.err"; rc=1; }
wait "$GPU_PID" || { echo "GPU run failed:"; cat "$WORK/gpu.err"; rc=1; }
[[ $rc == 0 ]] || exit 1
"$BIN/trajlut-compare-tables" "$WORK/cpu.sqlite" "$WORK/gpu.sqlite" --cells > "$WORK/compare.txt"
{
  echo "== GPU vs CPU collision, same cold starts, same cells =="
  echo "date: $(date -u '+%Y-%m-%d %H:%M:%S UTC')"
  echo "command: bench/node/run-agreement.sh --scenario $SCENARIO --points $POINTS --cells $CELLS --threads $THREADS --cap $CAP"
  echo "git: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //'), $(nproc) cores"
  echo "gpu: $(nvidia-smi -L 2>/dev/null || echo none)"
  echo "grid (refined):"; cat "$WORK/grid.txt"
  echo "CPU run: $(tail -1 "$WORK/cpu.txt")"
  echo "GPU run: $(tail -1 "$WORK/gpu.txt")"
  "$BIN/trajlut-compare-tables" "$WORK/cpu.sqlite" "$WORK/gpu.sqlite" --summary \
    --label-a "CPU collision (double)" --label-b "GPU collision (double)"
  echo "wall time: $(( $(date +%s) - T0 )) s"
} > "$OUTDIR/summary.txt"
cat "$OUTDIR/summary.txt"
