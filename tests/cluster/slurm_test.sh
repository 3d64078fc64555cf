#!/usr/bin/env bash
# The Slurm workflow of docs/deploy.md on a real Slurm (munged + slurmctld + slurmd of this
# host, configured in a temporary directory): the coordinator on the login node (this host),
# workers as jobs of deploy/slurm/trajlut-workers.sbatch, CPU workers (TRAJLUT_CPU_WORKERS)
# since CI has no GPU; the node offers 4 GPUs of gpu GRES so that the sbatch file's own GPU
# request is granted and its pinning checked (with a stand-in worker).
#   slurm_test.sh SOURCE_DIR BUILD_DIR
# Asserts:
#   - the GPU job: one worker per Slurm-given GPU and slot, pinned (CUDA_VISIBLE_DEVICES=GPU,
#     --gpu 0), names distinct;
#   - a worker job signalled as at its time limit (scancel -b -s TERM: the --signal=B:TERM
#     warning, at an exact moment) and a scancel'ed worker job, each stopped while holding
#     cells, hand those cells back: no worker loss, the cells re-issued, the jobs end cleanly;
#   - a job requeued (scontrol requeue) while holding cells hands them back, runs again
#     (SLURM_RESTART_COUNT 1) and completes the table; suspended past the worker's liveness
#     window and resumed (scontrol suspend/resume), its worker keeps its session;
#   - the table: one row per cell, every cell done, integrity_check ok, and every cell's
#     status, cost, T, max_violation and coefficients exactly (17 digits) those of
#     `trajlut run` of the same job (single-pass tables with seeds off in both, --max-seeds 0, so that a cell's result
#     does not depend on which cells were solved before it).
# Exit 77 (ctest SKIP) when not root or Slurm/munge are not installed.
set -euo pipefail
src=${1:?source dir}
build=${2:?build dir}
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=tests/cluster/farm_lib.sh
source "$here/farm_lib.sh"
# shellcheck source=tests/cluster/slurm_cluster.sh
source "$here/slurm_cluster.sh"

skip() {
  echo "SKIP: $*"
  exit 77
}
[[ $(id -u) == 0 ]] || skip "not root: slurmd and munged of a test cluster must run as root"
missing=$(slurm_cluster_missing)
[[ -z "$missing" ]] || skip "$missing is not installed (apt-get install slurm-wlm munge)"
for c in jq sqlite3; do command -v "$c" > /dev/null || fail "$c is not installed"; done

TRAJLUT=$build/bin/trajlut
coordinator_bin=$build/bin/trajlut-coordinator
worker_bin=$build/bin/trajlut-worker
catch=$src/examples/catch.yaml
grid=3,3,2   # 18 cells of catch.yaml
n_cells=18
host=$(hostname -s)

tmp=$(mktemp -d /tmp/trajlut-slurm.XXXXXX)
chmod 0755 "$tmp"  # munged serves its socket only in a directory that every user can enter
coord=
cleanup() {
  if [[ -n "${SLURM_CONF:-}" ]]; then scancel --user=root 2> /dev/null || true; fi
  if [[ -n "$coord" ]]; then kill -TERM "$coord" 2> /dev/null || true; wait "$coord" 2> /dev/null || true; fi
  slurm_cluster_stop
  if [[ -n "${KEEP_TMP:-}" ]]; then echo "kept $tmp"; else rm -rf "$tmp"; fi
}
trap cleanup EXIT

# ---- the reference: `trajlut run` of the same job, while the cluster starts --------------
"$TRAJLUT" run "$catch" --db "$tmp/run.sqlite" --grid-points "$grid" --table single-pass --cpu --threads 2 \
  --max-seeds 0 --log-interval 0 > "$tmp/run.out" 2> "$tmp/run.err" &
run_pid=$!

slurm_cluster_start "$tmp/slurm" 4 || fail "the Slurm cluster did not start"
echo "slurm: node $host idle ($(sinfo -h -N -o '%G'))"

# sbatch as a site's user would run it, with this test's output directory.
workers_sbatch() {
  sbatch --parsable --chdir="$tmp" --output="$tmp/%x-%A_%a.out" "$@" "$src/deploy/slurm/trajlut-workers.sbatch"
}
job_state() {
  scontrol show job -o "$1" | grep -o 'JobState=[A-Z_]*' | head -n 1 | cut -d= -f2
}
state_is() {
  [[ $(job_state "$1") == "$2" ]]
}

# ---- GPUs: the sbatch file's own request (--gres=gpu:4), 2 slots a GPU --------------------
fake=$tmp/fake-worker
cat > "$fake" << 'FAKE'
#!/bin/sh
echo "worker CUDA_VISIBLE_DEVICES=[$CUDA_VISIBLE_DEVICES] $*"
FAKE
chmod +x "$fake"
gpu_job=$(workers_sbatch --job-name=gpu-pinning --cpus-per-task=2 \
  --export=ALL,TRAJLUT_ENDPOINT=tcp://127.0.0.1:9,TRAJLUT_SLOTS_PER_GPU=2,"TRAJLUT_WORKER_BIN=$fake,TRAJLUT_DEPLOY_DIR=$src/deploy/slurm")
gpu_job=${gpu_job%%;*}
wait_until 120 "the GPU job $gpu_job completes" state_is "$gpu_job" COMPLETED
gpu_out=$(cat "$tmp"/gpu-pinning-"$gpu_job"_*.out)
[[ $(grep -c '^worker ' <<< "$gpu_out") == 8 ]] || fail "GPU job: not 4 GPUs x 2 workers: $gpu_out"
for gpu in 0 1 2 3; do
  for slot in 0 1; do
    grep -qx "worker CUDA_VISIBLE_DEVICES=\[$gpu\] --name $host-$gpu-$slot --gpu 0 --endpoint tcp://127.0.0.1:9 --threads 1" \
      <<< "$gpu_out" || fail "GPU job: no worker pinned to GPU $gpu, slot $slot: $gpu_out"
  done
done
echo "slurm: GPU job $gpu_job: 8 workers, 2 on each of the 4 GPUs Slurm gave it"

# ---- the reference run is done ------------------------------------------------------------
wait "$run_pid" || fail "trajlut run failed: $(cat "$tmp/run.err")"
check_table "$tmp/run.sqlite" 1 "$n_cells"

# ---- the coordinator on the login node; the job submitted ---------------------------------
# Liveness 60 s: a worker stopped by this test for a few seconds is not declared lost, so any
# loss counted below would be a cell that a worker failed to hand back.
"$coordinator_bin" --endpoint "tcp://127.0.0.1:*" --db "$tmp/farm.sqlite" --max-seeds 0 \
  --heartbeat-ms 1000 --liveness 60 --log-level info > "$tmp/coordinator.log" 2>&1 &
coord=$!
endpoint_known() { grep -q '^endpoint ' "$tmp/coordinator.log"; }
wait_until 30 "the coordinator reports its endpoint" endpoint_known
endpoint=$(sed -n 's/^endpoint //p' "$tmp/coordinator.log")
STATUS_ARGS=(--endpoint "$endpoint")

cpu_env=ALL,TRAJLUT_ENDPOINT=$endpoint,TRAJLUT_CPU_WORKERS=1,TRAJLUT_WORKER_BIN=$worker_bin,TRAJLUT_DEPLOY_DIR=$src/deploy/slurm
cpu_env+=",TRAJLUT_WORKER_ARGS=--log-level info"

# left_cleanly WORKER: the worker said goodbye (DISCONNECT: its cells back to pending at once)
# and is gone, and no worker loss was counted (no cell was left to the liveness window).
left_cleanly() {
  said_goodbye() { grep -q "worker $1 disconnecting (worker stopping)" "$tmp/coordinator.log"; }
  wait_until 60 "worker $1 hands its cells back" said_goodbye "$1"
  [[ -z $(worker_pid "$1") ]] || fail "worker $1 still connected after its goodbye"
  [[ $(counter worker_losses) == 0 ]] || fail "worker $1: a worker loss was counted"
}
# finished_or_reissued WORKER CELLS: each of CELLS (job/cell/attempt) was finished by WORKER in
# that attempt (Slurm resumes a stopped job before its SIGTERM: a cell near its end completes),
# or handed back and re-issued (a later attempt); never lost.
finished_or_reissued() {
  local c cell attempt row
  for c in $2; do
    cell=${c#*/}
    cell=${cell%/*}
    attempt=${c##*/}
    row=$(sqlite3 "$tmp/farm.sqlite" "SELECT worker, attempts, losses FROM cells WHERE job_id=1 AND cell_id=$cell")
    [[ "$row" == "$1|$attempt|0" ]] || [[ "$row" =~ \|([0-9]+)\|0$ && ${BASH_REMATCH[1]} -gt $attempt ]] ||
      fail "cell $cell held by $1 in attempt $attempt: stored as worker|attempts|losses $row"
  done
}

# ---- a job array of two CPU worker jobs; both stopped while holding cells ------------------
array=$(workers_sbatch --array=0-1 --gres=none --cpus-per-task=1 --export="$cpu_env")
array=${array%%;*}
w0=$host-${array}_0-cpu-0
w1=$host-${array}_1-cpu-0
# Both workers are stopped once registered, and then the job is submitted: the coordinator
# leases each the cells its credits ask for, which the stopped worker holds and cannot finish.
# (Stopping a running worker while it holds a cell races with catch's short cells, and a task
# that Slurm launches late would find every cell taken by the other one.)
both_registered() { registered "$w0" && registered "$w1"; }
wait_until 120 "both array tasks' workers register" both_registered
kill -STOP "$(worker_pid "$w0")" "$(worker_pid "$w1")"
"$TRAJLUT" submit "$catch" --grid-points "$grid" --table single-pass --endpoint "$endpoint" > "$tmp/submit.out"
grep -q "^job 1 submitted: $n_cells cells" "$tmp/submit.out" || fail "submit: $(cat "$tmp/submit.out")"
both_hold() { [[ -n $(in_flight "$w0") && -n $(in_flight "$w1") ]]; }
wait_until 60 "both stopped workers are leased cells" both_hold
held0=$(in_flight "$w0")
held1=$(in_flight "$w1")
pending=$(job_field 1 pending)
((pending > 0)) || fail "the job ran out of pending cells before the workers were stopped"
echo "slurm: array $array: $w0 holds ${held0//$'\n'/ }, $w1 holds ${held1//$'\n'/ }; $pending cells pending"

# Task 0: the warning before its time limit (what --signal=B:TERM@120 sends), now; the
# worker resumed after the signal is pending, so it hands back the cells it was solving.
reissued=$(counter cells_reissued)
scancel --batch --signal=TERM "${array}_0"
kill -CONT "$(worker_pid "$w0")"
wait_until 60 "task ${array}_0 completes after SIGTERM" state_is "${array}_0" COMPLETED
left_cleanly "$w0"
grep -q "worker $w0 disconnecting (worker stopping), handing back $(wc -l <<< "$held0") cells" \
  "$tmp/coordinator.log" || fail "worker $w0 did not hand back ${held0//$'\n'/ }"
(($(counter cells_reissued) >= reissued + $(wc -l <<< "$held0"))) || fail "cells ${held0//$'\n'/ } not re-issued"
echo "slurm: ${array}_0 (time-limit warning): handed back ${held0//$'\n'/ }"

# Task 1: scancel (Slurm resumes the stopped processes, then sends SIGTERM).
scancel "${array}_1"
wait_until 60 "task ${array}_1 is cancelled" state_is "${array}_1" CANCELLED
left_cleanly "$w1"
echo "slurm: ${array}_1 (scancel): left, handing its cells back"

# ---- a worker job requeued while holding cells, then completing the table -----------------
single=$(workers_sbatch --gres=none --cpus-per-task=2 --export="$cpu_env")
single=${single%%;*}
ws=$host-cpu-0
helds=$(freeze_holding "$ws")
scontrol requeue "$single"
left_cleanly "$ws"
restarted() { grep -q "restart 1," "$tmp"/trajlut-workers-"$single"_*.out; }
wait_until 120 "job $single runs again after the requeue" restarted
wait_until 240 "the table completes" job_done 1
echo "slurm: job $single: requeued holding ${helds//$'\n'/ }, ran again and completed the table"
# The job, its worker idle now, suspended (SIGSTOP) longer than the worker's own liveness
# window (3 x 1 s) and resumed: the worker does not take the silence it slept through for a
# dead coordinator; it keeps its session (a reconnect would leave a second entry in the status,
# the old one waiting for the coordinator's liveness window, holding any cells it had).
registered "$ws" || fail "job $single's worker is not connected after the table completed"
scontrol suspend "$single"
sleep 4
scontrol resume "$single"
sleep 2  # a reconnect comes in the worker's first pass after the resume
grep -q "reconnecting" "$tmp"/trajlut-workers-"$single"_*.out &&
  fail "the resumed worker reconnected: $(grep reconnecting "$tmp"/trajlut-workers-"$single"_*.out)"
[[ $(status_json | jq --arg n "$ws" '[.workers[] | select(.worker_name == $n)] | length') == 1 ]] ||
  fail "the resumed worker has not exactly one session"
echo "slurm: job $single: suspended 4 s and resumed, its worker kept its session"
scancel "$single"
finished_or_reissued "$w0" "$held0"
finished_or_reissued "$w1" "$held1"
finished_or_reissued "$ws" "$helds"

# ---- the table ----------------------------------------------------------------------------
check_table "$tmp/farm.sqlite" 1 "$n_cells"
[[ $(sqlite3 "$tmp/farm.sqlite" "SELECT count(*) FROM cells WHERE n_seeds != 0 OR losses != 0") == 0 ]] ||
  fail "cells with seeds or losses in the Slurm table"
results "$tmp/run.sqlite" 1 > "$tmp/run.results"
results "$tmp/farm.sqlite" 1 > "$tmp/farm.results"
[[ $(wc -l < "$tmp/farm.results") == "$n_cells" ]] || fail "not $n_cells results"
diff "$tmp/run.results" "$tmp/farm.results" > "$tmp/results.diff" ||
  fail "the Slurm table differs from trajlut run's: $(head -c 2000 "$tmp/results.diff")"
"$TRAJLUT" export --db "$tmp/farm.sqlite" --format csv --out "$tmp/farm.csv"
[[ $(($(wc -l < "$tmp/farm.csv") - 1)) == "$n_cells" ]] || fail "export: not $n_cells rows"
reissued=$(counter cells_reissued)
echo "slurm: table of $n_cells cells identical to trajlut run's; $reissued cells re-issued, 0 lost"
