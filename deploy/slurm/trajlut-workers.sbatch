#!/bin/bash
# Slurm: trajlut workers on GPU nodes (instead of systemd), pointed at a running
# trajlut-coordinator (on a login or service node; docs/deploy.md).  Each job, or each task of
# a job array, takes the GPUs of one node (--nodes=N: of N nodes, one srun
# task each) and runs trajlut-node.sh there: one worker per GPU, pinned to it;
# TRAJLUT_SLOTS_PER_GPU > 1 puts several workers on each GPU behind a CUDA MPS daemon.
#
#   sbatch --array=0-7 --export=ALL,TRAJLUT_ENDPOINT=tcp://head01:5555 deploy/slurm/trajlut-workers.sbatch
#   sbatch --array=0-7 --gres=gpu:8 --export=ALL,TRAJLUT_ENDPOINT=...,TRAJLUT_SLOTS_PER_GPU=2 ...
#   sbatch --array=0-3 --gres=none --export=ALL,TRAJLUT_ENDPOINT=...,TRAJLUT_CPU_WORKERS=16 ...
#
# Environment (sbatch --export=ALL,NAME=VALUE,...):
#   TRAJLUT_ENDPOINT       the coordinator, tcp://HOST:PORT (required)
#   TRAJLUT_SLOTS_PER_GPU  workers per GPU (default 1; more: behind CUDA MPS)
#   TRAJLUT_CPU_WORKERS    N: N CPU workers (--cpu) instead of GPU workers (nodes without
#                          GPUs; request none with --gres=none)
#   TRAJLUT_WORKER_BIN     the worker binary (default: trajlut-worker on PATH)
#   TRAJLUT_WORKER_ARGS    more worker options: CURVE keys, --threads (default: the task's
#                          CPUs split over its workers), --log-level
#   TRAJLUT_DEPLOY_DIR     the directory of trajlut-node.sh (default: deploy/slurm under
#                          the directory sbatch was run in)
#
# Nothing is lost when a job ends early.  scancel, `scontrol requeue` and the time limit send
# SIGTERM: the workers hand their cells in flight back to the coordinator, which re-issues
# them at once.  --signal sends that SIGTERM to this script 2 minutes before the time limit
# (Slurm may send it up to a minute earlier still), so workers leave before the final KILL;
# a job killed without warning (node failure, SIGKILL) costs its cells one heartbeat
# liveness window each.  --requeue lets Slurm restart the job (after a node failure or
# `scontrol requeue`); --open-mode=append keeps the output of earlier runs.
#SBATCH --job-name=trajlut-workers
#SBATCH --nodes=1
#SBATCH --ntasks-per-node=1
#SBATCH --gres=gpu:4
#SBATCH --cpus-per-task=16
#SBATCH --time=08:00:00
#SBATCH --signal=B:TERM@120
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=trajlut-workers-%A_%a.out
set -euo pipefail
: "${TRAJLUT_ENDPOINT:?export TRAJLUT_ENDPOINT=tcp://HEAD:PORT of the coordinator}"
# sbatch runs a copy of this script from its spool directory: find trajlut-node.sh by name.
script_dir=${TRAJLUT_DEPLOY_DIR:-${SLURM_SUBMIT_DIR:-.}/deploy/slurm}
if [[ ! -x "$script_dir/trajlut-node.sh" ]]; then
  echo "trajlut-workers: no executable $script_dir/trajlut-node.sh (set TRAJLUT_DEPLOY_DIR)" >&2
  exit 2
fi
echo "trajlut workers: job ${SLURM_JOB_ID:-?} restart ${SLURM_RESTART_COUNT:-0}," \
     "${SLURM_JOB_NUM_NODES:-1} node(s) -> $TRAJLUT_ENDPOINT"
# One node (the usual case, a job array of one-node jobs): the node script becomes this
# shell, so every SIGTERM (--signal=B:, scancel, requeue, time limit) reaches it and the
# workers directly.
if [[ "${SLURM_JOB_NUM_NODES:-1}" == 1 ]]; then
  exec "$script_dir/trajlut-node.sh"
fi
# Several nodes: one srun task per node.  srun answers a SIGTERM of its own by killing the
# tasks, so the --signal=B: warning is passed to the tasks through scancel instead (cells of
# workers that srun kills are re-issued after the heartbeat liveness window).
trap 'scancel --signal=TERM "$SLURM_JOB_ID"' TERM
srun --kill-on-bad-exit=0 --ntasks-per-node=1 --cpus-per-task="${SLURM_CPUS_PER_TASK:-1}" \
  "$script_dir/trajlut-node.sh" &
step=$!
rc=0
wait "$step" || rc=$?
# The trap interrupts wait (status > 128) while the step still runs: wait for it to end.
while ((rc > 128)) && kill -0 "$step" 2> /dev/null; do
  rc=0
  wait "$step" || rc=$?
done
exit "$rc"
