#!/usr/bin/env bash
# tests/farm/gpu-run.sh — the farm on a GPU machine: trajlut-coordinator + two trajlut-worker
# daemons on the GPU (CUDA backend, sharing the card), a 2x2x2 examples/catch.yaml job
# submitted with `trajlut submit`, then the table's backend / GPU name / statuses.
#
#   tests/farm/gpu-run.sh [--bin DIR] [--out DIR]
#
# --bin: trajlut-coordinator, trajlut-worker and trajlut (default build/bin); --out: the logs,
# the table and summary.txt (default /tmp/trajlut-farm-gpu).  Prints a summary; exit 0 only
# when every cell is done on the CUDA backend, 77 when there is no GPU (nothing run).
set -euo pipefail
bin=build/bin
out=/tmp/trajlut-farm-gpu
while [[ $# -gt 0 ]]; do
  case "$1" in
    --bin) bin=$2; shift ;;
    --out) out=$2; shift ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d'; exit 0 ;;
    *) echo "gpu-run.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
bin=$(cd "$bin" && pwd)
mkdir -p "$out"
out=$(cd "$out" && pwd)
cd "$(dirname "$0")/../.."
for prog in trajlut-coordinator trajlut-worker trajlut; do
  [[ -x "$bin/$prog" ]] || { echo "gpu-run.sh: $bin/$prog missing (build it, or pass --bin DIR)" >&2; exit 2; }
done
nvidia-smi -L > "$out/card.txt" 2>&1 || { echo "gpu-run.sh: no GPU (nvidia-smi -L), nothing run"; exit 77; }
db="$out/farm-gpu.sqlite"
rm -f "$db" "$db-wal" "$db-shm"

"$bin/trajlut-coordinator" --endpoint 'tcp://127.0.0.1:*' --db "$db" > "$out/coordinator.log" 2>&1 &
coord=$!
trap 'kill $coord ${w1:-} ${w2:-} 2>/dev/null || true' EXIT
for _ in $(seq 100); do grep -q '^endpoint ' "$out/coordinator.log" && break; sleep 0.1; done
endpoint=$(sed -n 's/^endpoint //p' "$out/coordinator.log")
"$bin/trajlut-worker" --endpoint "$endpoint" --threads 2 --name gpu-a > "$out/worker-a.log" 2>&1 & w1=$!
"$bin/trajlut-worker" --endpoint "$endpoint" --threads 2 --name gpu-b > "$out/worker-b.log" 2>&1 & w2=$!
start=$(date +%s.%N)
"$bin/trajlut" submit examples/catch.yaml --grid-points 2 --endpoint "$endpoint"
for _ in $(seq 600); do
  "$bin/trajlut" status --json --job 1 --endpoint "$endpoint" > "$out/status.json" 2>/dev/null || true
  grep -q '"state": *"done"' "$out/status.json" && break
  sleep 0.5
done
end=$(date +%s.%N)
kill -TERM $w1 $w2 $coord 2>/dev/null || true
wait 2>/dev/null || true
python3 - "$db" "$start" "$end" <<'PY' | tee "$out/summary.txt"
import sqlite3, sys
db = sqlite3.connect(sys.argv[1])
print("card/backend/gpu rows:", db.execute(
    "SELECT backend, gpu_name, count(*) FROM cells GROUP BY backend, gpu_name").fetchall())
print("states:", db.execute("SELECT state, status, count(*) FROM cells GROUP BY 1, 2").fetchall())
print("wall_s per cell: mean %.3f max %.3f; collision %.3f gpu_wait %.3f" % db.execute(
    "SELECT avg(wall_s), max(wall_s), avg(collision_s), avg(gpu_wait_s) FROM cells").fetchone())
print("job wall time: %.1f s" % (float(sys.argv[3]) - float(sys.argv[2])))
print("integrity:", db.execute("PRAGMA integrity_check").fetchone()[0])
ok = db.execute("SELECT count(*) FROM cells WHERE state='done' AND backend='cuda'").fetchone()[0]
sys.exit(0 if ok == 8 else 1)
PY
