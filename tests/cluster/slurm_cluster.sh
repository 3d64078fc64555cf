# shellcheck shell=bash
# A one-node Slurm cluster in a directory of its own, for tests (sourced, bash):
#   slurm_cluster_start DIR GPUS   munged + slurmctld + slurmd, every file under DIR; the node
#                                  offers GPUS gpu GRES (no device files: nothing here
#                                  touches a GPU, the request and its accounting are real)
#   slurm_cluster_stop             stops the daemons started by slurm_cluster_start
# Afterwards SLURM_CONF points at DIR/slurm.conf, so sbatch/squeue/scontrol/scancel use it.
# Needs root (slurmd runs jobs as their users) and Debian's slurm-wlm and munge.

slurm_cluster_missing() {
  local c
  for c in munged slurmctld slurmd sbatch scontrol scancel squeue; do
    command -v "$c" > /dev/null || { echo "$c"; return; }
  done
}

# slurm_free_port: a TCP port of 127.0.0.1 that nothing listens on (a connection is refused).
slurm_free_port() {
  local port
  while true; do
    port=$((20000 + RANDOM % 20000))
    if ! (exec 3<> "/dev/tcp/127.0.0.1/$port") 2> /dev/null; then
      echo "$port"
      return
    fi
  done
}

slurm_cluster_start() {
  local dir=$1 gpus=$2
  local host cpus
  host=$(hostname -s)
  cpus=$(nproc)
  mkdir -p "$dir/munge" "$dir/state" "$dir/spool" "$dir/log"
  # munged refuses a socket directory that others cannot enter (DIR's parents included).
  chmod 0755 "$dir" "$dir/munge"
  dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
  chmod 0400 "$dir/munge/munge.key"
  munged -F --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
    --pid-file="$dir/munge/munged.pid" --log-file="$dir/log/munged.log" \
    --seed-file="$dir/munge/munged.seed" > "$dir/log/munged.out" 2>&1 &
  SLURM_CLUSTER_PIDS=($!)
  local i
  for i in $(seq 300); do
    [[ -S "$dir/munge/munge.socket" ]] && break
    kill -0 "${SLURM_CLUSTER_PIDS[0]}" 2> /dev/null || break
    sleep 0.1
  done
  [[ -S "$dir/munge/munge.socket" ]] || { echo "munged did not start: $(cat "$dir/log/munged.out")" >&2; return 1; }

  local ctld_port slurmd_port
  ctld_port=$(slurm_free_port)
  slurmd_port=$(slurm_free_port)
  while [[ "$slurmd_port" == "$ctld_port" ]]; do slurmd_port=$(slurm_free_port); done
  cat > "$dir/slurm.conf" <<CONF
ClusterName=trajlut-test
# Addresses given: no name lookup of this host is needed; traffic stays on loopback.
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
# cred_expire: a requeued job is eligible again after seconds instead of two minutes.
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket,cred_expire=5
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
SchedulerParameters=bf_interval=1,sched_interval=2
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
KillWait=10
GresTypes=gpu
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus Gres=gpu:$gpus State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  # Stand-ins for /dev/nvidia*: character devices (numbers of /dev/null) whose names give
  # Slurm the CUDA_VISIBLE_DEVICES indices; without cgroup device constraints Slurm never
  # opens them.
  mkdir -p "$dir/dev"
  local g
  for ((g = 0; g < gpus; ++g)); do mknod "$dir/dev/nvidia$g" c 1 3; done
  printf "AutoDetect=off\nNodeName=%s Name=gpu File=%s/dev/nvidia[0-%d]\n" "$host" "$dir" $((gpus - 1)) > "$dir/gres.conf"
  export SLURM_CONF=$dir/slurm.conf
  slurmctld -D -i > "$dir/log/slurmctld.out" 2>&1 &
  SLURM_CLUSTER_PIDS+=($!)
  slurmd -D > "$dir/log/slurmd.out" 2>&1 &
  SLURM_CLUSTER_PIDS+=($!)
  for i in $(seq 100); do
    if sinfo -h -N -o '%T' 2> /dev/null | grep -qx idle; then return 0; fi
    sleep 0.1
  done
  echo "the Slurm node did not become idle:" >&2
  tail -n 20 "$dir/log/slurmctld.log" "$dir/log/slurmd.log" >&2
  return 1
}

slurm_cluster_stop() {
  local pid
  for ((i = ${#SLURM_CLUSTER_PIDS[@]} - 1; i >= 0; --i)); do
    pid=${SLURM_CLUSTER_PIDS[i]}
    kill -TERM "$pid" 2> /dev/null || continue
    for _ in $(seq 50); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2> /dev/null || true
  done
  SLURM_CLUSTER_PIDS=()
}
