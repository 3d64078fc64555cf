#!/usr/bin/env bash
# bench/node/run-node-bench.sh — table throughput on one node, one command.
#
#   bench/node/run-node-bench.sh [--bin DIR] [--out DIR] [--scenario FILE] [--points K]
#                                [--probe-only] [--no-mps] [--no-tables] [--smoke]
#
# Run from the repository root.  Programs come from --bin (default build/bin: trajlut,
# trajlut-coordinator, trajlut-worker, trajlut-node-serial, trajlut-compare-tables, and
# trajlut-bench-planner when present); results go to --out (default /tmp/node-bench).
# What it does, in this order:
#  (a) machine: nvidia-smi -L, CPU model, core count, lscpu's threads per core / cores per
#      socket (are the cores hyperthreads?), the cgroup CPU quota (cpu.max).
#  (p) parallel capacity probe, before anything else: trajlut-node-serial (one thread, CPU, cold
#      starts) on the first cells of the baseline's spread for $PROBE_S s, once alone and then as
#      $NCORES processes at once (the same cells each): the ms per SLSQP iteration of a process
#      with every core busy against alone is what the machine itself (hyperthreads, a CPU quota,
#      all-core clocks) does to a solver thread, with nothing shared between processes.
#  The scenario is --scenario (default examples/capture.yaml, 729 cells) as shipped, or with
#  --points K its grid refined to K points per axis (capture: K^6 cells; K=5: 15,625), sized so
#  that the full system runs in steady state for most of FULL_CAP_S.
#  Phase 1 (three single-thread processes side by side on separate cores; each measures itself):
#  (b) serial baseline: trajlut-node-serial, one thread, CPU collision, cold starts, on
#      $BASE_CELLS cells spread over the grid (solved in an order whose every prefix is spread too, so the
#      capped run is an unbiased sample), no new cell after $BASE_CAP_S s -> base.sqlite;
#  (e) GPU vs CPU agreement on the same cells: trajlut-node-serial --gpu (GPU double, the same
#      cold starts) -> serial-gpu.sqlite, compared with base.sqlite by trajlut-compare-tables;
#      and the planner's own check, `trajlut-bench-planner agree` on $AGREE_CELLS of them
#      (a subset: both tools spread cells with the same formula, 48 is a multiple of 6).
#  Phase 2, alone on the machine:
#  (c) full system, for each WORKERSxTHREADS[-noex][-cpu|-nomps][-sN] of $FULL_CONFIGS (-noex: the
#      coordinator with --no-extrapolated-seeds, neighbours only; -cpu: workers with CPU collision on a
#      GPU machine; -nomps: GPU workers outside the MPS server (time-sliced contexts); -sN: workers
#      with --seeded-starts N, at most N starts for a cell that has seeds; default
#      "4x(NCORES/4) NCORESx1": processes of NCORES/4 solver threads, and one single-thread
#      process per core, which tells what threads sharing one process cost): trajlut-coordinator
#      + WORKERS trajlut-worker processes x THREADS solver threads (GPU collision when there is
#      one, sharing it through CUDA MPS unless --no-mps; neighbour seeds from the coordinator),
#      the whole table submitted with `trajlut submit`, stopped when the job is done or after
#      $FULL_CAP_S s -> full-WxT.sqlite (the first config is the headline).  cells/hour from the
#      table's timestamps (results / (last stored_at - job created_at)): worker start-up and the
#      tail of the job (cores idle while the last cells finish) are inside the figure; the
#      "steady" figure counts only the middle 80 % of the results (see trajlut-compare-tables).
#  (d) agreement of (b) vs (c) on their common cells: trajlut-compare-tables.
#  (f) summary.txt: cells/hour of both, ratio, agreement, time split, work per cell (starts,
#      iterations, ms per iteration; seeded and cold cells apart).
# Sizes can be changed through the environment: BASE_CELLS, BASE_CAP_S, AGREE_CELLS, PROBE_S,
# FULL_CONFIGS, FULL_CAP_S.
# --no-tables: delete the SQLite tables at the end (the comparison texts made from them stay):
#  a 6^6 table is a few hundred MB.
# --probe-only: (a) and (p) alone (about 2 x PROBE_S s + start-up), into summary.txt: whether
#  the machine runs $NCORES busy single-thread solvers as fast as one.
# --smoke: a check that the script and its programs work, in seconds, on any machine (CPU
#  collision): examples/catch.yaml refined to 2 points per axis (8 cells), 2 baseline cells,
#  probe 1 s on at most 2 cores, one full config "1x2", (e) skipped.
set -euo pipefail

SMOKE=0
PROBE_ONLY=0
BIN=build/bin
OUTDIR=/tmp/node-bench
SCENARIO=
USE_MPS=1
NO_TABLES=0
POINTS=
while [[ $# -gt 0 ]]; do
  case "$1" in
    --smoke) SMOKE=1 ;;
    --probe-only) PROBE_ONLY=1 ;;
    --bin) BIN=$2; shift ;;
    --out) OUTDIR=$2; shift ;;
    --scenario) SCENARIO=$2; shift ;;
    --no-mps) USE_MPS=0 ;;
    --no-tables) NO_TABLES=1 ;;
    --points) POINTS=$2; shift ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d'; exit 0 ;;
    *) echo "run-node-bench.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done

for prog in trajlut trajlut-coordinator trajlut-worker trajlut-node-serial trajlut-compare-tables; do
  [[ -x "$BIN/$prog" ]] || { echo "run-node-bench.sh: $BIN/$prog missing (build it, or pass --bin DIR)" >&2; exit 2; }
done
# Optional: the planner's own agreement check in (e).
HAVE_AGREE=0
[[ -x "$BIN/trajlut-bench-planner" ]] && HAVE_AGREE=1

NCORES=$(nproc)
if [[ $SMOKE == 1 ]]; then
  SCENARIO=${SCENARIO:-examples/catch.yaml}; POINTS=${POINTS:-2}
  (( NCORES > 2 )) && NCORES=2
  BASE_CELLS=2; BASE_CAP_S=30; AGREE_CELLS=1; PROBE_S=1
  FULL_CONFIGS=${FULL_CONFIGS:-"1x2"}; FULL_CAP_S=60
else
  SCENARIO=${SCENARIO:-examples/capture.yaml}
  BASE_CELLS=${BASE_CELLS:-49}; BASE_CAP_S=${BASE_CAP_S:-150}; AGREE_CELLS=${AGREE_CELLS:-7}
  PROBE_S=${PROBE_S:-8}
  FULL_CONFIGS=${FULL_CONFIGS:-"$(( NCORES / 4 > 0 ? 4 : 1 ))x$(( NCORES / 4 > 0 ? NCORES / 4 : NCORES )) ${NCORES}x1"}
  FULL_CAP_S=${FULL_CAP_S:-120}
fi
[[ -f $SCENARIO ]] || { echo "run-node-bench.sh: scenario $SCENARIO not found (run from the repository root)" >&2; exit 2; }
if [[ -n $POINTS ]]; then
  [[ $POINTS =~ ^[1-9][0-9]*$ ]] || { echo "run-node-bench.sh: --points must be a positive integer" >&2; exit 2; }
  # Beside the original: its robot files are relative to it (as bench/node/run-agreement.sh).
  REFINED="$(dirname "$SCENARIO")/.node-bench-$(basename "$SCENARIO")"
  sed -E "s/(\{param: [a-z_0-9]+, lo: [-0-9.e]+, hi: [-0-9.e]+, n: )[0-9]+\}/\1$POINTS}/" "$SCENARIO" > "$REFINED"
  n_axes=$(grep -cE "\{param: [a-z_0-9]+, lo: [-0-9.e]+, hi: [-0-9.e]+, n: [0-9]+\}" "$SCENARIO" || true)
  n_refined=$(grep -cE "\{param: [a-z_0-9]+, lo: [-0-9.e]+, hi: [-0-9.e]+, n: $POINTS\}" "$REFINED" || true)
  [[ $n_axes -gt 0 && $n_refined == "$n_axes" ]] || { echo "run-node-bench.sh: --points rewrote $n_refined of the $n_axes axes of $SCENARIO" >&2; rm -f "$REFINED"; exit 2; }
  SCENARIO=$REFINED
fi
for cfg in $FULL_CONFIGS; do
  [[ $cfg =~ ^[1-9][0-9]*x[1-9][0-9]*(-noex)?(-cpu|-nomps)?(-s[1-9][0-9]*)?$ ]] || { echo "run-node-bench.sh: FULL_CONFIGS entry '$cfg' is not WORKERSxTHREADS[-noex][-cpu|-nomps][-sN]" >&2; exit 2; }
done

mkdir -p "$OUTDIR/logs"
OUTDIR=$(cd "$OUTDIR" && pwd)
WORK=$(mktemp -d /tmp/node-bench.XXXXXX)
PIDS=()
MPS_STARTED=0
cleanup() {
  for pid in "${PIDS[@]}"; do kill "$pid" 2>/dev/null || true; done
  if [[ $MPS_STARTED == 1 ]]; then echo quit | nvidia-cuda-mps-control >/dev/null 2>&1 || true; fi
  if [[ -n ${REFINED:-} ]]; then rm -f "$REFINED"; fi
}
trap cleanup EXIT
log() { echo "[$(date -u +%H:%M:%S)] $*" | tee -a "$OUTDIR/run.log"; }
T_START=$(date +%s)

# ---- (a) machine -------------------------------------------------------------------------
{
  echo "date: $(date -u '+%Y-%m-%d %H:%M:%S UTC')"
  echo "command: bench/node/run-node-bench.sh $([[ $SMOKE == 1 ]] && echo --smoke)$([[ -n $POINTS ]] && echo " --points $POINTS") (bin $BIN; BASE_CELLS=$BASE_CELLS BASE_CAP_S=$BASE_CAP_S FULL_CAP_S=$FULL_CAP_S FULL_CONFIGS='$FULL_CONFIGS')"
  echo "git: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //'), $NCORES cores (nproc)"
  echo "lscpu: $(lscpu 2>/dev/null | grep -E '^(Thread\(s\) per core|Core\(s\) per socket|Socket\(s\)|NUMA node\(s\)|CPU max MHz):' | tr -s ' ' | paste -sd ';' - || echo unavailable)"
  echo "cgroup cpu.max: $(cat /sys/fs/cgroup/cpu.max 2>/dev/null || cat /sys/fs/cgroup/cpu/cpu.cfs_quota_us 2>/dev/null || echo unavailable) (quota period, or 'max')"
  echo "gpu: $(nvidia-smi -L 2>/dev/null || echo none)"
} > "$OUTDIR/machine.txt"
cat "$OUTDIR/machine.txt" | tee -a "$OUTDIR/run.log"
HAVE_GPU=0
if [[ $SMOKE == 0 ]] && nvidia-smi -L >/dev/null 2>&1; then HAVE_GPU=1; fi

# The scenario as shipped, its whole grid: both tools enumerate its cells the same way.
log "scenario: $SCENARIO"
grep -A8 '^task_space:' "$SCENARIO" | grep 'param:' | tee -a "$OUTDIR/run.log"

# ---- (p) parallel capacity probe ------------------------------------------------------------
log "probe: trajlut-node-serial for ${PROBE_S}s alone, then $NCORES at once (same cells, cold, CPU)"
mkdir -p "$OUTDIR/probe"
"$BIN/trajlut-node-serial" "$SCENARIO" --db "$OUTDIR/probe/alone.sqlite" --cells "$BASE_CELLS" \
  --time-cap "$PROBE_S" > "$OUTDIR/probe/alone.txt" 2> "$OUTDIR/logs/probe-alone.err"
PROBE_PIDS=()
for i in $(seq "$NCORES"); do
  "$BIN/trajlut-node-serial" "$SCENARIO" --db "$OUTDIR/probe/busy-$i.sqlite" --cells "$BASE_CELLS" \
    --time-cap "$PROBE_S" > "$OUTDIR/probe/busy-$i.txt" 2> "$OUTDIR/logs/probe-busy-$i.err" &
  PROBE_PIDS+=($!); PIDS+=($!)
done
for pid in "${PROBE_PIDS[@]}"; do wait "$pid" || log "probe process $pid failed (see logs/probe-busy-*.err)"; done
PIDS=()
"$BIN/trajlut-compare-tables" "$OUTDIR/probe/alone.sqlite" "$OUTDIR/probe/busy-1.sqlite" --summary \
  --label-a "1 process alone" --label-b "1 of $NCORES processes at once" > "$OUTDIR/probe/probe.txt"
grep -A3 '^work per cell' "$OUTDIR/probe/probe.txt" | tee -a "$OUTDIR/run.log"
if [[ $PROBE_ONLY == 1 ]]; then
  {
    echo "== trajlut node benchmark, probe only (--probe-only) =="
    cat "$OUTDIR/machine.txt"
    echo "scenario: $SCENARIO"
    echo
    echo "-- (p) parallel capacity: one single-thread process alone (A) vs one of $NCORES at once (B), ${PROBE_S}s each, cold, CPU"
    echo "   (ms/iter B / A = what a busy machine does to one solver thread; the processes share nothing)"
    cat "$OUTDIR/probe/probe.txt"
    echo
    echo "wall time of this script: $(( $(date +%s) - T_START )) s"
  } > "$OUTDIR/summary.txt"
  cat "$OUTDIR/summary.txt"
  rm -rf "$WORK"
  exit 0
fi

# ---- phase 1: (b) serial baseline, (e) GPU vs CPU --------------------------------------------
log "phase 1: serial baseline ($BASE_CELLS cells, cap ${BASE_CAP_S}s)$([[ $HAVE_GPU == 1 ]] && echo ", serial GPU (same cells) and planner agree ($AGREE_CELLS cells) beside it")"
"$BIN/trajlut-node-serial" "$SCENARIO" --db "$OUTDIR/base.sqlite" --cells "$BASE_CELLS" --time-cap "$BASE_CAP_S" \
  > "$OUTDIR/base.txt" 2> "$OUTDIR/logs/base.err" &
BASE_PID=$!; PIDS+=("$BASE_PID")
GPU_SERIAL_PID=""; AGREE_PID=""
if [[ $HAVE_GPU == 1 ]]; then
  "$BIN/trajlut-node-serial" "$SCENARIO" --db "$OUTDIR/serial-gpu.sqlite" --cells "$BASE_CELLS" --time-cap "$BASE_CAP_S" --gpu \
    > "$OUTDIR/serial-gpu.txt" 2> "$OUTDIR/logs/serial-gpu.err" &
  GPU_SERIAL_PID=$!; PIDS+=("$GPU_SERIAL_PID")
  if [[ $HAVE_AGREE == 1 ]]; then
    # The planner's agreement mode has no time cap of its own: bounded here.
    timeout $(( BASE_CAP_S + 30 )) "$BIN/trajlut-bench-planner" agree "$SCENARIO" --cells "$AGREE_CELLS" \
      > "$OUTDIR/planner-agree.txt" 2> "$OUTDIR/logs/planner-agree.err" &
    AGREE_PID=$!; PIDS+=("$AGREE_PID")
  else
    echo "trajlut-bench-planner not in $BIN: planner agree skipped" > "$OUTDIR/planner-agree.txt"
  fi
fi
wait "$BASE_PID" || { log "baseline failed:"; cat "$OUTDIR/logs/base.err"; exit 1; }
log "baseline: $(tail -1 "$OUTDIR/base.txt")"
if [[ -n $GPU_SERIAL_PID ]]; then
  wait "$GPU_SERIAL_PID" && log "serial GPU: $(tail -1 "$OUTDIR/serial-gpu.txt")" || log "serial GPU failed (see logs/serial-gpu.err)"
  if [[ -n $AGREE_PID ]]; then
    # Exit 2 = some cell differs (the table says which); 124 = cut off by the bound above.
    set +e; wait "$AGREE_PID"; rc=$?; set -e
    log "planner agree (exit $rc): $(grep '^# agreement' "$OUTDIR/planner-agree.txt" || echo 'no summary line')"
  fi
fi

# ---- phase 2: (c) full system, one run per entry of $FULL_CONFIGS ------------------------------
WORKER_ENV=()
if [[ $HAVE_GPU == 1 && $USE_MPS == 1 ]] && command -v nvidia-cuda-mps-control >/dev/null; then
  # One MPS server lets the workers' kernels run concurrently instead of time-sliced contexts.
  mkdir -p "$WORK/mps/pipe" "$WORK/mps/log"
  WORKER_ENV=(env CUDA_MPS_PIPE_DIRECTORY="$WORK/mps/pipe" CUDA_MPS_LOG_DIRECTORY="$WORK/mps/log")
  if "${WORKER_ENV[@]}" nvidia-cuda-mps-control -d; then
    MPS_STARTED=1
    export CUDA_MPS_PIPE_DIRECTORY="$WORK/mps/pipe"  # for the `quit` in cleanup
    log "CUDA MPS control daemon started"
  else
    log "CUDA MPS did not start: workers share the GPU without it"; WORKER_ENV=()
  fi
fi
WORKER_FLAGS=()
[[ $HAVE_GPU == 0 ]] && WORKER_FLAGS=(--cpu)
[[ $HAVE_GPU == 1 ]] && WORKER_FLAGS=(--gpu 0)
COLLISION=$([[ $HAVE_GPU == 1 ]] && echo "GPU collision$([[ $MPS_STARTED == 1 ]] && echo ' via MPS')" || echo 'CPU collision')
# The collision path of a FULL_CONFIGS entry, in words.
collision_of() {
  if [[ $1 == *-cpu* ]]; then echo "CPU collision"
  elif [[ $1 == *-nomps* ]]; then echo "GPU collision without MPS"
  else echo "$COLLISION"; fi
}
declare -A FULL_STATE

# run_full WORKERS THREADS: the whole table through the daemons -> $OUTDIR/full-WxT.sqlite.
run_full() {
  local workers=$1 threads=${2%%-*} tag="$1x$2" coord_args=() worker_args=()
  local flags=("${WORKER_FLAGS[@]}") env_prefix=("${WORKER_ENV[@]}") collision
  collision=$(collision_of "$2")
  # WxT-cpu: CPU collision (what the GPU and MPS add to a busy node, with the same seeding);
  # WxT-nomps: the GPU without the MPS server.
  if [[ $2 == *-cpu* ]]; then flags=(--cpu); env_prefix=(); fi
  if [[ $2 == *-nomps* ]]; then env_prefix=(); fi
  # WxT-noex: the coordinator sends neighbours only, no extrapolated seeds.
  [[ $2 == *-noex* ]] && coord_args=(--no-extrapolated-seeds)
  # WxT-sN: at most N starts for a cell with seeds (the worker's --seeded-starts).
  [[ $2 =~ -s([0-9]+)$ ]] && worker_args=(--seeded-starts "${BASH_REMATCH[1]}")
  log "phase 2 ($tag): full system, $workers workers x $threads threads, $collision, cap ${FULL_CAP_S}s"
  rm -f "$WORK/coordinator.out"
  "$BIN/trajlut-coordinator" --endpoint 'tcp://127.0.0.1:*' --db "$OUTDIR/full-$tag.sqlite" --log-level warn \
    "${coord_args[@]}" > "$WORK/coordinator.out" 2> "$OUTDIR/logs/coordinator-$tag.err" &
  local coord_pid=$!; PIDS+=("$coord_pid")
  local ep=""
  for _ in $(seq 100); do
    ep=$(sed -n 's/^endpoint //p' "$WORK/coordinator.out" 2>/dev/null | head -1)
    [[ -n $ep ]] && break
    kill -0 "$coord_pid" 2>/dev/null || break
    sleep 0.1
  done
  [[ -n $ep ]] || { log "coordinator did not start:"; cat "$OUTDIR/logs/coordinator-$tag.err"; exit 1; }
  log "coordinator at $ep"
  "$BIN/trajlut" submit "$SCENARIO" --endpoint "$ep" --name "node-bench-full-$tag" | tee -a "$OUTDIR/run.log"
  local worker_pids=()
  for i in $(seq "$workers"); do
    "${env_prefix[@]}" "$BIN/trajlut-worker" --endpoint "$ep" --threads "$threads" --name "w$i" \
      "${flags[@]}" "${worker_args[@]}" --log-level warn 2> "$OUTDIR/logs/worker-$tag-$i.err" &
    worker_pids+=($!); PIDS+=($!)
  done
  local t_full state=running status
  t_full=$(date +%s)
  while true; do
    sleep 2
    status=$("$BIN/trajlut" status --job 1 --json --endpoint "$ep" 2>/dev/null | tr -d ' \n' || true)
    if [[ $status == *'"state":"done"'* ]]; then state=done; break; fi
    if (( $(date +%s) - t_full >= FULL_CAP_S )); then state=capped; break; fi
    for pid in "${worker_pids[@]}"; do
      kill -0 "$pid" 2>/dev/null || { log "worker $pid exited early (see logs/worker-$tag-*.err)"; state=worker-died; break 2; }
    done
  done
  "$BIN/trajlut" status --job 1 --endpoint "$ep" > "$OUTDIR/full-$tag-status.txt" 2>&1 || true
  log "full system ($tag): $state after $(( $(date +%s) - t_full )) s; $(sed -n 3p "$OUTDIR/full-$tag-status.txt")"
  FULL_STATE[$tag]=$state
  # SIGTERM: workers hand their cells back, the coordinator commits and closes the table.
  for pid in "${worker_pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${worker_pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  kill -TERM "$coord_pid" 2>/dev/null || true
  for _ in $(seq 100); do kill -0 "$coord_pid" 2>/dev/null || break; sleep 0.1; done
  if kill -0 "$coord_pid" 2>/dev/null; then
    log "coordinator still running 10 s after SIGTERM: killed (committed results are in the table)"
    kill -KILL "$coord_pid" 2>/dev/null || true
  fi
  wait "$coord_pid" 2>/dev/null || true
  PIDS=()
  # A clean close checkpoints SQLite's WAL into the table file; say so if one is left (readers
  # then need the -wal file beside it, and write access to create the -shm).
  [[ -e $OUTDIR/full-$tag.sqlite-wal ]] && log "note: full-$tag.sqlite-wal left beside the table"
  return 0
}
for cfg in $FULL_CONFIGS; do run_full "${cfg%%x*}" "${cfg#*x}"; done
HEAD_CFG=${FULL_CONFIGS%% *}

# ---- (d), (e) agreement; (f) summary ----------------------------------------------------------
"$BIN/trajlut-compare-tables" "$OUTDIR/base.sqlite" "$OUTDIR/full-$HEAD_CFG.sqlite" --cells > "$OUTDIR/compare-base-vs-full.txt"
"$BIN/trajlut-compare-tables" "$OUTDIR/base.sqlite" "$OUTDIR/full-$HEAD_CFG.sqlite" --json > "$OUTDIR/compare-base-vs-full.json"
if [[ -f $OUTDIR/serial-gpu.sqlite ]]; then
  "$BIN/trajlut-compare-tables" "$OUTDIR/base.sqlite" "$OUTDIR/serial-gpu.sqlite" --cells > "$OUTDIR/compare-cpu-vs-gpu.txt"
  "$BIN/trajlut-compare-tables" "$OUTDIR/base.sqlite" "$OUTDIR/serial-gpu.sqlite" --json > "$OUTDIR/compare-cpu-vs-gpu.json"
fi
{
  echo "== trajlut node benchmark: table throughput on one node =="
  cat "$OUTDIR/machine.txt"
  echo "scenario: $SCENARIO"
  grep -A8 '^task_space:' "$SCENARIO" | grep 'param:'
  for cfg in $FULL_CONFIGS; do
    t=${cfg#*x}
    echo "full system $cfg: ${cfg%%x*} trajlut-worker x ${t%%-*} threads, $(collision_of "$cfg"), neighbour seeds$([[ $cfg == *-noex* ]] && echo ' (neighbours only, no extrapolations)' || echo ' and extrapolations')$([[ $cfg =~ -s([0-9]+)$ ]] && echo ", at most ${BASH_REMATCH[1]} starts per seeded cell"); ended: ${FULL_STATE[$cfg]}"
  done
  echo
  echo "-- (p) parallel capacity: one single-thread process alone (A) vs one of $NCORES at once (B), ${PROBE_S}s each, cold, CPU"
  echo "   (ms/iter B / A = what a busy machine does to one solver thread; the threads share nothing)"
  cat "$OUTDIR/probe/probe.txt"
  for cfg in $FULL_CONFIGS; do
    echo
    echo "-- (b) serial baseline (A) vs (c) full system $cfg (B)$([[ $cfg == "$HEAD_CFG" ]] && echo ' [headline]')"
    "$BIN/trajlut-compare-tables" "$OUTDIR/base.sqlite" "$OUTDIR/full-$cfg.sqlite" --summary \
      --label-a "serial baseline (1 thread, CPU, cold)" --label-b "full system ($cfg, seeds)"
  done
  if [[ -f $OUTDIR/compare-cpu-vs-gpu.txt ]]; then
    echo
    echo "-- (e) GPU vs CPU collision, same cold starts, same cells: CPU (A) vs GPU double (B)"
    "$BIN/trajlut-compare-tables" "$OUTDIR/base.sqlite" "$OUTDIR/serial-gpu.sqlite" --summary \
      --label-a "serial CPU collision" --label-b "serial GPU collision (double)"
    echo "planner bench (trajlut-bench-planner agree, $AGREE_CELLS of the cells): $(grep '^# agreement' "$OUTDIR/planner-agree.txt" || echo 'no result (see planner-agree.txt)')"
  else
    echo "(e) GPU vs CPU: skipped (no GPU$([[ $SMOKE == 1 ]] && echo ', --smoke'))"
  fi
  echo
  echo "wall time of this script: $(( $(date +%s) - T_START )) s"
} > "$OUTDIR/summary.txt"
cat "$OUTDIR/summary.txt"
# Read-only readers leave an empty -wal and its -shm beside a WAL table: nothing in them.
for db in "$OUTDIR"/*.sqlite "$OUTDIR"/probe/*.sqlite; do
  if [[ -e $db-wal && ! -s $db-wal ]]; then rm -f "$db-wal" "$db-shm"; fi
done
rm -rf "$WORK"
if [[ $NO_TABLES == 1 ]]; then find "$OUTDIR" -name '*.sqlite*' -delete; fi
