#!/usr/bin/env bash
# Many nodes for real: three network namespaces, each a node with an address of its own on
# 10.200.0.0/24 (a bridge in the head node's namespace, a veth pair to each worker node; the
# range exists only inside these namespaces, nothing leaves them):
#   head   10.200.0.1   trajlut-coordinator bound to that address, CURVE, allow-list of
#                       deploy/gen-curve-keys.sh (node1, node2 and the admin's client key)
#   node1  10.200.0.11  trajlut-worker node1
#   node2  10.200.0.12  trajlut-worker node2, and a worker whose key is not on the list
#   netns_test.sh SOURCE_DIR BUILD_DIR
# Asserts: the stranger is refused (curve_refused, never listed, no cell stored by it) and a
# client without keys gets no answer; a job completes across the nodes; node1 cut off (its
# switch port down) while it holds cells is declared lost and those cells are computed by
# node2; with the link back node1 registers again and alone computes a second job; both
# tables have one row per cell, every cell done, integrity_check ok.
# Exit 77 (ctest SKIP) when network namespaces cannot be made (not root, no permission).
set -euo pipefail
src=${1:?source dir}
build=${2:?build dir}
here=$(cd "$(dirname "$0")" && pwd)
# shellcheck source=tests/cluster/farm_lib.sh
source "$here/farm_lib.sh"

skip() {
  echo "SKIP: $*"
  exit 77
}
[[ $(id -u) == 0 ]] || skip "not root: network namespaces need CAP_NET_ADMIN"
for c in ip jq sqlite3; do command -v "$c" > /dev/null || fail "$c is not installed"; done

TRAJLUT=$build/bin/trajlut
catch=$src/examples/catch.yaml
head=tlhead$$
node1=tlnode1$$
node2=tlnode2$$
tmp=$(mktemp -d /tmp/trajlut-netns.XXXXXX)
pids=()
cleanup() {
  local pid
  for pid in "${pids[@]}"; do kill -CONT "$pid" 2> /dev/null || true; kill -TERM "$pid" 2> /dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2> /dev/null || true; done
  for ns in "$head" "$node1" "$node2"; do ip netns delete "$ns" 2> /dev/null || true; done
  if [[ -n "${KEEP_TMP:-}" ]]; then echo "kept $tmp"; else rm -rf "$tmp"; fi
}
trap cleanup EXIT

# ---- the nodes ----------------------------------------------------------------------------
ip netns add "$head" 2> "$tmp/netns.err" || skip "cannot create a network namespace: $(cat "$tmp/netns.err")"
ip netns add "$node1"
ip netns add "$node2"
for ns in "$head" "$node1" "$node2"; do ip -n "$ns" link set lo up; done
ip -n "$head" link add br0 type bridge 2> "$tmp/netns.err" || skip "no bridge device: $(cat "$tmp/netns.err")"
ip -n "$head" addr add 10.200.0.1/24 dev br0
ip -n "$head" link set br0 up
i=0
for ns in "$node1" "$node2"; do
  i=$((i + 1))
  # port$i: node$i's switch port on the head node's bridge; eth0: node$i's interface.
  ip -n "$head" link add "port$i" type veth peer name eth0 netns "$ns"
  ip -n "$head" link set "port$i" master br0 up
  ip -n "$ns" addr add "10.200.0.1$i/24" dev eth0
  ip -n "$ns" link set eth0 up
done
echo "netns: head 10.200.0.1, node1 10.200.0.11, node2 10.200.0.12"

# ---- keys (deploy/gen-curve-keys.sh) and the coordinator on the head node -----------------
TRAJLUT=$TRAJLUT bash "$src/deploy/gen-curve-keys.sh" "$tmp/keys" node1 node2 admin > /dev/null
"$TRAJLUT" keygen stranger --out-dir "$tmp/stranger" > /dev/null
endpoint=tcp://10.200.0.1:5555
ip netns exec "$head" "$build/bin/trajlut-coordinator" --endpoint "$endpoint" --db "$tmp/farm.sqlite" \
  --curve-secret-key "$tmp/keys/coordinator.key" --curve-allow "$tmp/keys/allowed-workers.txt" \
  --heartbeat-ms 250 --liveness 8 --log-level info > "$tmp/coordinator.log" 2>&1 &
pids+=($!)
endpoint_known() { grep -q "^endpoint $endpoint" "$tmp/coordinator.log"; }
wait_until 30 "the coordinator binds $endpoint" endpoint_known
STATUS_RUN="ip netns exec $head"
STATUS_ARGS=(--endpoint "$endpoint" --curve-server-key "$tmp/keys/coordinator.pub"
             --curve-secret-key "$tmp/keys/workers/admin.key")

# start_worker NS NAME SECRET_KEY: a CPU worker on node NS (heartbeat as the coordinator's:
# either side presumes the other gone after 2 s of silence).
start_worker() {
  ip netns exec "$1" "$build/bin/trajlut-worker" --name "$2" --cpu --threads 1 --endpoint "$endpoint" \
    --curve-server-key "$tmp/keys/coordinator.pub" --curve-secret-key "$3" \
    --heartbeat-ms 250 --liveness 8 --reconnect-initial-ms 250 --reconnect-max-ms 1000 \
    --log-level info > "$tmp/$2.log" 2>&1 &
  pids+=($!)
}
start_worker "$node1" node1 "$tmp/keys/workers/node1.key"
start_worker "$node2" node2 "$tmp/keys/workers/node2.key"
start_worker "$node2" stranger "$tmp/stranger/stranger.key"
node2_pid=${pids[-2]}

# ---- who may connect ----------------------------------------------------------------------
refused() { (($(counter curve_refused) >= 1)); }
wait_until 60 "node1 registers" registered node1
wait_until 60 "node2 registers" registered node2
wait_until 60 "the stranger's handshake is refused" refused
[[ -z $(worker_pid stranger) ]] || fail "the worker with a key not on the list was admitted"
if ip netns exec "$node1" "$TRAJLUT" status --json --timeout 1 --endpoint "$endpoint" > /dev/null 2>&1; then
  fail "a client without CURVE keys got an answer"
fi
echo "netns: node1 and node2 registered; the stranger refused ($(counter curve_refused) handshakes)"

# ---- a job across the nodes; node1 cut off while it holds cells ---------------------------
ip netns exec "$head" "$TRAJLUT" submit "$catch" --grid-points 3,3,2 --name across "${STATUS_ARGS[@]}" \
  > "$tmp/submit1.out"
grep -q "^job 1 submitted: 18 cells" "$tmp/submit1.out" || fail "submit: $(cat "$tmp/submit1.out")"
# Cut while the coordinator counts cells as node1's: whatever it lists for node1 right after
# the cut can only be finished by someone else (nothing node1 sends gets through any more).
held=
while [[ -z "$held" ]]; do
  holding() { [[ -n $(in_flight node1) ]]; }
  wait_until 120 "node1 holds a cell" holding
  ip -n "$head" link set port1 down
  sleep 0.5  # what arrived before the cut is handled
  held=$(in_flight node1)
  # node1 held nothing at the cut (between two cells): reconnect it and try again.
  [[ -n "$held" ]] || ip -n "$head" link set port1 up
done
lost() { (($(counter worker_losses) >= 1)) && [[ -z $(worker_pid node1) ]]; }
wait_until 60 "node1 is declared lost" lost
echo "netns: node1 cut off holding ${held//$'\n'/ }: declared lost"
stored_by_node2() {
  local c
  for c in $held; do
    c=${c#*/}
    c=${c%/*}
    [[ $(sqlite3 "$tmp/farm.sqlite" "SELECT state || ' ' || worker FROM cells WHERE job_id=1 AND cell_id=$c") == "done node2" ]] ||
      return 1
  done
}
wait_until 120 "node1's cells are computed by node2" stored_by_node2

# ---- the link back: node1 rejoins ----------------------------------------------------------
ip -n "$head" link set port1 up
wait_until 120 "node1 registers again" registered node1
wait_until 240 "job 1 completes" job_done 1
check_table "$tmp/farm.sqlite" 1 18
[[ $(sqlite3 "$tmp/farm.sqlite" "SELECT count(*) FROM cells WHERE worker='stranger'") == 0 ]] ||
  fail "cells stored by the stranger"
echo "netns: job 1 complete (18 cells, $(counter cells_reissued) re-issued); node1 back"

# A second job with node2 gone: node1, rejoined, computes all of it.
kill -TERM "$node2_pid"
wait "$node2_pid" || fail "node2 did not stop cleanly"
ip netns exec "$head" "$TRAJLUT" submit "$catch" --grid-points 2,2,1 --name rejoined "${STATUS_ARGS[@]}" \
  > "$tmp/submit2.out"
grep -q "^job 2 submitted: 4 cells" "$tmp/submit2.out" || fail "submit: $(cat "$tmp/submit2.out")"
wait_until 240 "job 2 completes" job_done 2
check_table "$tmp/farm.sqlite" 2 4
[[ $(sqlite3 "$tmp/farm.sqlite" "SELECT count(*) FROM cells WHERE job_id=2 AND worker='node1'") == 4 ]] ||
  fail "job 2 not computed by node1: $(sqlite3 "$tmp/farm.sqlite" "SELECT cell_id, worker FROM cells WHERE job_id=2")"
echo "netns: job 2 (4 cells) computed by node1 after it rejoined"
