#!/usr/bin/env bash
# bench/gpu-suite.sh — every GPU measurement the open issues ask for, in one device call.
#
#   bash bench/gpu-suite.sh PACK [STEP...]
#
# Run from the repository root on the GPU machine.  PACK is a folder made here by
#   /work/shared/tools/gpu-pack PACK build/bin/{trajlut,trajlut-worker,trajlut-coordinator,trajlut-node-serial,\
#     trajlut-compare-tables,trajlut-bench-planner,trajlut-bench-farm,trajlut-gpu-check,trajlut-bench-collision}
#   strip PACK/bin/* && gzip PACK/bin/* PACK/lib/*      # about 40 MB of the 64 MiB that travel
# (programs of one commit, built with CUDA for sm_90), carried along (`carry: ["PACK"]`).
# Steps, in this order unless named (the device call is limited to 10 minutes and often hard
# to get: the most wanted first; each step has its own time cap, and a step that would not fit
# in BUDGET_S (default 570 s) is skipped; typical total about 500 s):
#   check     trajlut-gpu-check: GPU vs CPU, 10 M random pairs per type, float and double (issue 2)  ~40 s
#   agree     bench/node/run-agreement.sh on capture (4^6 grid, 1200 cells) and catch (10^3, 1000)  ~100 s
#             (issue 4: same optimum, bit-identical cells)
#   eval      trajlut-bench-planner eval, capture and catch, GPU then CPU (issue 4: collision share)  ~30 s
#   cells     trajlut-bench-planner cells, both examples, baseline and --fast, GPU, one at a time   ~40 s
#   farm      trajlut-bench-farm, 200-800 simulated workers (issue 5: >= 5,000 cells/s)              ~15 s
#   bench     trajlut-bench-collision (issue 2: pairs/s, bandwidth share), shortened CPU/FCL rows    ~150 s
#   node      bench/node/run-node-bench.sh --points 5, one full config (issue 5: node ratio)         ~160 s
# Output in $OUT (the device returns at most 8 files): suite.txt (what ran, how long, the card),
# check.txt, summaries.txt (agreement, eval, cells, farm), bench.txt, node-summary.txt and
# suite.tar.gz (everything, incl. per-cell logs and the node bench's files; no SQLite).
set -uo pipefail
PACK=${1:?usage: bench/gpu-suite.sh PACK [check agree eval cells farm bench node]}
shift
STEPS=("$@")
[[ ${#STEPS[@]} -gt 0 ]] || STEPS=(check agree eval cells farm bench node)
[[ -f examples/capture.yaml ]] || { echo "gpu-suite.sh: run from the repository root" >&2; exit 2; }
OUTDIR=${OUT:-/tmp/gpu-suite}
W=$(mktemp -d /tmp/gpu-suite.XXXXXX)
mkdir -p "$OUTDIR"
for f in "$PACK"/bin/*.gz "$PACK"/lib/*.gz; do [[ -e $f ]] && gunzip -f "$f"; done
E=("$PACK/env")
B=$PACK/bin
T0=$SECONDS
note() { echo "[$(date -u +%H:%M:%S) +$((SECONDS - T0))s] $*" | tee -a "$OUTDIR/suite.txt"; }
{
  echo "== bench/gpu-suite.sh $PACK ${STEPS[*]}"
  echo "git: $(git rev-parse --short HEAD 2>/dev/null || echo unknown) (the scripts; the programs are PACK's)"
  nvidia-smi -L
  nvidia-smi --query-gpu=name,driver_version,power.limit --format=csv,noheader
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //'), $(nproc) cores"
} > "$OUTDIR/suite.txt" 2>&1

# Worst-case seconds per step (its timeouts): a step starts only if it fits in what is left of
# BUDGET_S (default 570, for a 10-minute call with start-up and transfers outside it).
declare -A CAP=([check]=90 [agree]=200 [eval]=100 [cells]=100 [farm]=60 [bench]=160 [node]=180)
BUDGET=${BUDGET_S:-570}
for step in "${STEPS[@]}"; do
  if [[ -n ${CAP[$step]:-} ]] && (( SECONDS - T0 + CAP[$step] > BUDGET )); then
    note "step $step skipped: needs up to ${CAP[$step]} s, $((BUDGET - SECONDS + T0)) s left of BUDGET_S=$BUDGET"
    continue
  fi
  note "step $step"
  case $step in
    check)
      timeout 90 "${E[@]}" "$B/trajlut-gpu-check" > "$OUTDIR/check.txt" 2>&1
      note "check: exit $? ($(grep -c FAIL "$OUTDIR/check.txt") FAIL lines; $(grep RESULT "$OUTDIR/check.txt"))" ;;
    agree)
      timeout 120 bash bench/node/run-agreement.sh --bin "$B" --out "$W/agree-capture" --cells 1200 --cap 90 \
        > "$W/agree-capture.log" 2>&1
      note "agree capture: exit $?"
      timeout 80 bash bench/node/run-agreement.sh --bin "$B" --out "$W/agree-catch" --scenario examples/catch.yaml \
        --points 10 --cells 1000 --cap 60 > "$W/agree-catch.log" 2>&1
      note "agree catch: exit $?"
      cat "$W"/agree-*/summary.txt >> "$OUTDIR/summaries.txt" 2>/dev/null
      # Keep the per-cell texts, drop the tables (too large to come back).
      for d in "$W"/agree-*; do
        [[ -f $d/agreement.tar.gz ]] && tar -xzf "$d/agreement.tar.gz" -C "$d" --wildcards '*.txt' && rm "$d/agreement.tar.gz"
      done ;;
    eval)
      for ex in capture catch; do
        for flag in --gpu ""; do
          echo "### trajlut-bench-planner eval examples/$ex.yaml $flag" >> "$OUTDIR/summaries.txt"
          timeout 25 "${E[@]}" "$B/trajlut-bench-planner" eval "examples/$ex.yaml" $flag >> "$OUTDIR/summaries.txt" 2>&1
        done
      done ;;
    cells)
      for ex in "capture.yaml --cells 24" "catch.yaml --cells 27"; do
        for flag in "" --fast; do
          echo "### trajlut-bench-planner cells examples/$ex --gpu $flag (one process on the machine)" >> "$OUTDIR/summaries.txt"
          timeout 25 "${E[@]}" "$B/trajlut-bench-planner" cells examples/$ex --gpu $flag >> "$OUTDIR/summaries.txt" 2>&1
        done
      done ;;
    farm)
      echo "### trajlut-bench-farm --scenario examples/catch.yaml --cells 20000 --client-threads 4" >> "$OUTDIR/summaries.txt"
      timeout 60 "${E[@]}" "$B/trajlut-bench-farm" --scenario examples/catch.yaml --cells 20000 --client-threads 4 \
        --db-dir "$W" --run 200x1 --run 200x4 --run 400x2 --run 800x2 >> "$OUTDIR/summaries.txt" 2>&1
      note "farm: exit $?" ;;
    bench)
      timeout 160 "${E[@]}" "$B/trajlut-bench-collision" --json "$W/bench.json" --cpu-pairs 200000 --fcl-pairs 30000 \
        > "$OUTDIR/bench.txt" 2>&1
      note "bench: exit $? (124: cut off; the rows printed so far are kept)" ;;
    node)
      BASE_CELLS=300 BASE_CAP_S=50 FULL_CAP_S=80 FULL_CONFIGS=4x4 timeout 180 \
        bash bench/node/run-node-bench.sh --points 5 --bin "$B" --out "$W/node" > "$W/node.log" 2>&1
      note "node: exit $?"
      cp "$W/node/summary.txt" "$OUTDIR/node-summary.txt" 2>/dev/null
      find "$W/node" -name '*.sqlite*' -delete 2>/dev/null ;;
    *) note "unknown step '$step' (skipped)" ;;
  esac
done
find "$W" -name '*.sqlite*' -delete
tar -czf "$OUTDIR/suite.tar.gz" -C "$W" . && rm -rf "$W"
note "done"
