#!/usr/bin/env bash
# bench/collision/gpu-call-ab.sh — the planner's CUDA collision call before (per-group kernels with
# copies, "per-group/copy", the plan before session 6) and after (the auto plan, the default since,
# TRAJLUT_CUDA_CALL=auto: at the planner's sizes one frame-row kernel reading and writing pinned host
# memory in place, "frame-rows/mapped"), on capture and catch, from one build, in one device call of
# about 2 minutes.  Also the two-phase call (begin_evaluate / finish) with CPU work in between:
# how much of a call hides behind the planner's own work (overlap rows).
#
# Pack here, from the repository root (build-h2: CUDA, sm_90):
#   cmake --build build-h2 --target trajlut-bench-gpu-call trajlut-gpu-check trajlut-bench-planner -j1
#   /work/shared/tools/gpu-pack .devrun-k1 build-h2/bin/{trajlut-bench-gpu-call,trajlut-gpu-check,trajlut-bench-planner}
#   strip .devrun-k1/bin/* && gzip .devrun-k1/bin/* .devrun-k1/lib/*
# On the GPU machine, from the repository root (carry .devrun-k1):
#   bash bench/collision/gpu-call-ab.sh .devrun-k1
# Steps, each capped (worst case 170 s, typically ~110 s):
#   call   trajlut-bench-gpu-call --sweep: one operation + sync floors; per plan the us per call
#          (median/p10/p90), operations enqueued, host stages and device stages (CUDA events),
#          double bits vs the CPU evaluator; overlap rows (begin_evaluate, 0/20/50/100 us of CPU
#          spin, finish: wall per call, finish's wait, the part hidden) per plan and mode; the frame
#          sweep 30 .. 8192                                                               cap 60 s
#   eval   trajlut-bench-planner eval (us per NLP evaluation: dynamics / batch / rows), both
#          examples, --gpu with TRAJLUT_CUDA_CALL=per-group/copy (before; named, not the default,
#          so a pack from before 9c8a5ae, whose default was auto, compares the same) and auto (after),
#          interleaved, twice each; then once on the CPU                                 cap 75 s
#   check  trajlut-gpu-check --pairs 1000000 --frames 5000: every plan's double results
#          bit-identical to the CPU's (flat lists, random model, capture.yaml, call sequence) cap 35 s
# Output in $OUT (default /tmp/gpu-call-ab): gpu-call-ab.txt (what ran, the card, the summary
# lines, the SM clock during the call and eval steps), gpu-call.txt, planner-eval-ab.txt, gpu-check.txt,
# clocks.txt (nvidia-smi samples every 100 ms).  Exit code: 0 when every step passed.
set -uo pipefail
PACK=${1:?usage: bench/collision/gpu-call-ab.sh PACK}
[[ -f examples/capture.yaml ]] || { echo "gpu-call-ab.sh: run from the repository root" >&2; exit 2; }
OUTDIR=${OUT:-/tmp/gpu-call-ab}
mkdir -p "$OUTDIR"
for f in "$PACK"/bin/*.gz "$PACK"/lib/*.gz; do [[ -e $f ]] && gunzip -f "$f"; done
chmod +x "$PACK"/bin/* 2>/dev/null
E=("$PACK/env")
B=$PACK/bin
T0=$SECONDS
S=$OUTDIR/gpu-call-ab.txt
note() { echo "[$(date -u +%H:%M:%S) +$((SECONDS - T0))s] $*" | tee -a "$S"; }
{
  echo "== bench/collision/gpu-call-ab.sh $PACK"
  echo "git: $(git rev-parse --short HEAD 2>/dev/null || echo unknown) (the script; the programs are PACK's)"
  nvidia-smi -L
  nvidia-smi --query-gpu=name,driver_version,clocks.sm,power.limit --format=csv,noheader
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //'), $(nproc) cores"
} > "$S" 2>&1
rc=0

# The SM clock while a step runs (sampled every 100 ms): latency-bound calls of a few microseconds may
# not raise the clock from idle, which would lengthen every dependent instruction chain of a kernel.
C=$OUTDIR/clocks.txt
clock_start() {  # step name
  echo "## $1" >> "$C"
  nvidia-smi --query-gpu=clocks.sm,clocks.max.sm,power.draw,utilization.gpu --format=csv,noheader,nounits \
    -lms 100 >> "$C" 2>&1 &
  CLOCK_PID=$!
}
clock_stop() {  # step name: a summary line into the summary
  kill "$CLOCK_PID" 2>/dev/null
  wait "$CLOCK_PID" 2>/dev/null
  # Samples "sm, max sm, power, util" of this step, sorted by SM clock.
  awk -F', *' -v step="$1" '/^## /{on = ($0 == "## " step)} on && $1 ~ /^[0-9]+$/' "$C" | sort -t, -k1,1n |
    awk -F', *' -v step="$1" '{n++; sm[n] = $1; m = $2; u += $4}
      END {if (!n) {print "# clocks " step ": no samples"; exit}
           printf "# clocks %s: SM MHz min %d / median %d / max %d (max possible %s) over %d samples, mean util %.0f%%\n",
           step, sm[1], sm[int((n + 1) / 2)], sm[n], m, n, u / n}' >> "$S"
}

note "step call"
clock_start call
timeout 60 "${E[@]}" "$B/trajlut-bench-gpu-call" --sweep > "$OUTDIR/gpu-call.txt" 2>&1
r=$?
clock_stop call
note "call: exit $r ($(grep -E "RESULT|ERROR" "$OUTDIR/gpu-call.txt" | head -2))"
((r == 0)) || rc=1
grep -E '^(## |# floors|# overlap|overlap |per-group/copy|frame-rows|auto|  [a-z]+-[a-z]+ [0-9]+ pairs)' "$OUTDIR/gpu-call.txt" >> "$S"

note "step eval"
P=$OUTDIR/planner-eval-ab.txt
: > "$P"
# $4 unquoted: no flag at all for the CPU run.
# shellcheck disable=SC2086
eval_run() {  # label, plan ('' = default), scenario, extra flags
  echo "## $1 $3 $4 (TRAJLUT_CUDA_CALL=${2:-unset}), load $(cut -d' ' -f1-3 /proc/loadavg)" >> "$P"
  if [[ -n $2 ]]; then
    TRAJLUT_CUDA_CALL=$2 timeout 20 "${E[@]}" "$B/trajlut-bench-planner" eval "examples/$3.yaml" --cells 6 --repeats 200 $4 >> "$P" 2>&1
  else
    timeout 20 "${E[@]}" "$B/trajlut-bench-planner" eval "examples/$3.yaml" --cells 6 --repeats 200 $4 >> "$P" 2>&1
  fi
  local r=$?
  ((r == 0)) || { echo "rc $r" >> "$P"; rc=1; }
}
clock_start eval
for ex in capture catch; do
  for run in 1 2; do
    eval_run "before (run $run)" per-group/copy "$ex" --gpu
    eval_run "after (run $run)" auto "$ex" --gpu
  done
  eval_run cpu "" "$ex" ""
done
clock_stop eval
note "eval: done"
grep -E '^(## |# mean)' "$P" >> "$S"

note "step check"
timeout 35 "${E[@]}" "$B/trajlut-gpu-check" --pairs 1000000 --frames 5000 > "$OUTDIR/gpu-check.txt" 2>&1
r=$?
note "check: exit $r ($(grep -c FAIL "$OUTDIR/gpu-check.txt") FAIL lines; $(grep -E "RESULT|ERROR" "$OUTDIR/gpu-check.txt" | head -2))"
((r == 0)) || rc=1
note "done, exit $rc"
exit "$rc"
