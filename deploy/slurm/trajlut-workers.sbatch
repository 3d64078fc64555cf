#!/bin/bash
# Slurm: start trajlut workers on GPU nodes (instead of systemd), pointed at a running
# trajlut-coordinator.  One srun task per node starts a CUDA MPS control daemon and
# TRAJLUT_SLOTS_PER_GPU workers per GPU of the allocation (trajlut-node.sh).
#
#   sbatch --export=ALL,TRAJLUT_ENDPOINT=tcp://head01:5555 deploy/slurm/trajlut-workers.sbatch
#   sbatch --nodes=8 --export=ALL,TRAJLUT_ENDPOINT=tcp://head01:5555,TRAJLUT_SLOTS_PER_GPU=4 ...
#
# Workers exit when the job's time runs out; their cells in flight are re-issued by the
# coordinator after the heartbeat liveness window, so a Slurm timeout loses no results.
#SBATCH --job-name=trajlut-workers
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=1
#SBATCH --gpus-per-node=4
#SBATCH --cpus-per-task=16
#SBATCH --time=08:00:00
#SBATCH --output=trajlut-workers-%j.out
set -euo pipefail
: "${TRAJLUT_ENDPOINT:?export TRAJLUT_ENDPOINT=tcp://HEAD:PORT of the coordinator}"
export TRAJLUT_SLOTS_PER_GPU=${TRAJLUT_SLOTS_PER_GPU:-2}
script_dir=${TRAJLUT_DEPLOY_DIR:-$(dirname "$(readlink -f "$0")")}
# sbatch copies the script to a spool dir; TRAJLUT_DEPLOY_DIR points at deploy/slurm then.
if [[ ! -x "$script_dir/trajlut-node.sh" ]]; then
  script_dir=${SLURM_SUBMIT_DIR:-.}/deploy/slurm
fi
echo "trajlut workers: ${SLURM_JOB_NUM_NODES:-1} node(s), ${TRAJLUT_SLOTS_PER_GPU} slot(s)/GPU -> $TRAJLUT_ENDPOINT"
srun --kill-on-bad-exit=0 --ntasks-per-node=1 "$script_dir/trajlut-node.sh"
