#!/bin/bash
# One node of a Slurm worker job (started by trajlut-workers.sbatch through srun):
# starts a per-job CUDA MPS control daemon, then TRAJLUT_SLOTS_PER_GPU workers per GPU that
# Slurm gave this task (CUDA_VISIBLE_DEVICES), and waits; SIGTERM (scancel / time limit) is
# passed on to the workers, and MPS is shut down afterwards.
set -euo pipefail
: "${TRAJLUT_ENDPOINT:?TRAJLUT_ENDPOINT is not set}"
worker_bin=${TRAJLUT_WORKER_BIN:-trajlut-worker}
slots=${TRAJLUT_SLOTS_PER_GPU:-2}
host=$(hostname -s)
tmp=${SLURM_TMPDIR:-${TMPDIR:-/tmp}}/trajlut-${SLURM_JOB_ID:-$$}
export CUDA_MPS_PIPE_DIRECTORY=$tmp/mps-pipe CUDA_MPS_LOG_DIRECTORY=$tmp/mps-log
mkdir -p "$CUDA_MPS_PIPE_DIRECTORY" "$CUDA_MPS_LOG_DIRECTORY"

mps=0
if [[ -n "${CUDA_VISIBLE_DEVICES:-}" ]] && command -v nvidia-cuda-mps-control >/dev/null; then
  nvidia-cuda-mps-control -d && mps=1
fi
pids=()
stop_mps() {
  if ((mps)); then echo quit | nvidia-cuda-mps-control; fi
}
# SIGTERM interrupts the wait below; pass it on, wait for the workers, then stop MPS.
on_term() {
  kill -TERM "${pids[@]}" 2>/dev/null || true  # some workers may have exited already
  wait
  stop_mps
  exit 143
}
trap on_term TERM INT

IFS=, read -r -a gpus <<< "${CUDA_VISIBLE_DEVICES:-cpu}"
for gpu in "${gpus[@]}"; do
  for ((slot = 0; slot < slots; ++slot)); do
    # --gpu 0: the one device made visible, or an error (never a silent CPU fallback).
    if [[ "$gpu" == cpu ]]; then dev=; backend=(--cpu); else dev=$gpu; backend=(--gpu 0); fi
    # shellcheck disable=SC2086  # TRAJLUT_WORKER_ARGS is a list of options
    CUDA_VISIBLE_DEVICES=$dev "$worker_bin" --name "$host-$gpu-$slot" "${backend[@]}" \
      --endpoint "$TRAJLUT_ENDPOINT" ${TRAJLUT_WORKER_ARGS:-} &
    pids+=($!)
  done
done
echo "$host: ${#pids[@]} worker(s) on GPU(s) ${CUDA_VISIBLE_DEVICES:-none}, MPS $((mps))"
wait
stop_mps
