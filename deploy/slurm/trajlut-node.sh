#!/bin/bash
# One node of a Slurm worker job (started by trajlut-workers.sbatch through srun): starts
# TRAJLUT_SLOTS_PER_GPU workers per GPU that Slurm gave this task (CUDA_VISIBLE_DEVICES, set by
# --gres=gpu:N / --gpus-per-node=N), each pinned to its GPU (CUDA_VISIBLE_DEVICES=that GPU,
# --gpu 0); with more than one slot per GPU, behind a CUDA MPS control daemon of this job.
# TRAJLUT_CPU_WORKERS=N starts N CPU workers (--cpu) instead, on nodes without GPUs.
# --threads: TRAJLUT_WORKER_ARGS's, else the task's CPUs (SLURM_CPUS_PER_TASK) split over
# the workers.  SIGTERM (scancel, --signal, the time limit) is passed on to the workers,
# which hand their cells back to the coordinator and exit; MPS is shut down afterwards.
set -euo pipefail
: "${TRAJLUT_ENDPOINT:?TRAJLUT_ENDPOINT is not set}"
worker_bin=${TRAJLUT_WORKER_BIN:-trajlut-worker}
slots=${TRAJLUT_SLOTS_PER_GPU:-1}
cpu_workers=${TRAJLUT_CPU_WORKERS:-0}
host=$(hostname -s)
# Tasks of one job array may share a node: their workers' names carry the array task.
tag=${SLURM_ARRAY_JOB_ID:+-${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID:-}}

for v in slots cpu_workers; do
  if [[ ! "${!v}" =~ ^[0-9]+$ ]]; then
    echo "trajlut-node.sh: $v '${!v}' is not a number" >&2
    exit 2
  fi
done
# One entry per worker: its GPU (an index of the job's CUDA_VISIBLE_DEVICES) or "cpu".
devices=()
if ((cpu_workers > 0)); then
  for ((i = 0; i < cpu_workers; ++i)); do devices+=(cpu); done
else
  if [[ -z "${CUDA_VISIBLE_DEVICES:-}" ]]; then
    echo "trajlut-node.sh: no GPU in this job (request them with --gres=gpu:N or" \
         "--gpus-per-node=N, or set TRAJLUT_CPU_WORKERS=N for CPU workers)" >&2
    exit 2
  fi
  ((slots > 0)) || { echo "trajlut-node.sh: TRAJLUT_SLOTS_PER_GPU must be at least 1" >&2; exit 2; }
  IFS=, read -r -a gpus <<< "$CUDA_VISIBLE_DEVICES"
  for gpu in "${gpus[@]}"; do
    for ((slot = 0; slot < slots; ++slot)); do devices+=("$gpu"); done
  done
fi

# shellcheck disable=SC2206  # TRAJLUT_WORKER_ARGS is a list of options, split on purpose
extra=(${TRAJLUT_WORKER_ARGS:-})
if [[ " ${extra[*]} " != *" --threads "* && -n "${SLURM_CPUS_PER_TASK:-}" ]]; then
  threads=$((SLURM_CPUS_PER_TASK / ${#devices[@]}))
  extra+=(--threads $((threads > 0 ? threads : 1)))
fi

mps=0
if [[ "${devices[0]}" != cpu ]] && ((slots > 1)); then
  tmp=${SLURM_TMPDIR:-${TMPDIR:-/tmp}}/trajlut-${SLURM_JOB_ID:-$$}
  export CUDA_MPS_PIPE_DIRECTORY=$tmp/mps-pipe CUDA_MPS_LOG_DIRECTORY=$tmp/mps-log
  mkdir -p "$CUDA_MPS_PIPE_DIRECTORY" "$CUDA_MPS_LOG_DIRECTORY"
  if command -v nvidia-cuda-mps-control > /dev/null && nvidia-cuda-mps-control -d; then
    mps=1
  else
    echo "$host: no CUDA MPS control daemon: the $slots slots of each GPU time-share it" >&2
  fi
fi
pids=()
stop_mps() {
  if ((mps)); then echo quit | nvidia-cuda-mps-control; fi
}
# SIGTERM interrupts the wait below; pass it on, wait for the workers, then stop MPS.
# Exit 0 when every worker left cleanly (its cells handed back): the job did its part.
on_term() {
  kill -TERM "${pids[@]}" 2> /dev/null || true  # some workers may have exited already
  local rc=0 pid
  for pid in "${pids[@]}"; do wait "$pid" || rc=$?; done
  stop_mps
  exit "$rc"
}
trap on_term TERM INT

declare -A slot_of
for dev in "${devices[@]}"; do
  slot=${slot_of[$dev]:-0}
  slot_of[$dev]=$((slot + 1))
  # --gpu 0: the one device made visible, or an error (never a silent CPU fallback).
  if [[ "$dev" == cpu ]]; then visible=; backend=(--cpu); else visible=$dev; backend=(--gpu 0); fi
  CUDA_VISIBLE_DEVICES=$visible "$worker_bin" --name "$host$tag-$dev-$slot" "${backend[@]}" \
    --endpoint "$TRAJLUT_ENDPOINT" "${extra[@]}" &
  pids+=($!)
done
if ((cpu_workers)); then
  where="the CPU"
else
  where="GPU(s) $CUDA_VISIBLE_DEVICES, $slots per GPU, MPS $mps"
fi
echo "$host: ${#pids[@]} worker(s) on $where -> $TRAJLUT_ENDPOINT"
wait
stop_mps
