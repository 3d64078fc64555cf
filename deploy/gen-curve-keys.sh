#!/usr/bin/env bash
# Generates the CURVE keys of a trajlut cluster with `trajlut keygen` (zmq_curve_keypair):
#   deploy/gen-curve-keys.sh KEYDIR WORKER_NAME...
# writes KEYDIR/coordinator.{key,pub}, KEYDIR/workers/NAME.{key,pub} per worker, and
# KEYDIR/allowed-workers.txt (the coordinator's allow-list: one worker public key a line,
# rebuilt from workers/*.pub).  Copy to each host:
#   head node:   coordinator.key, allowed-workers.txt
#   worker NAME: workers/NAME.key, coordinator.pub
# Existing keys are kept (re-running adds workers without invalidating deployed ones).
set -euo pipefail
keydir=${1:?usage: gen-curve-keys.sh KEYDIR WORKER_NAME...}
shift
trajlut=${TRAJLUT:-trajlut}
umask 077
mkdir -p "$keydir/workers"
if [[ ! -e "$keydir/coordinator.key" ]]; then
  "$trajlut" keygen coordinator --out-dir "$keydir"
fi
for name in "$@"; do
  if [[ ! "$name" =~ ^[A-Za-z0-9._-]+$ ]]; then
    echo "gen-curve-keys.sh: worker name '$name' may only use letters, digits, . _ -" >&2
    exit 2
  fi
  if [[ ! -e "$keydir/workers/$name.key" ]]; then
    "$trajlut" keygen "$name" --out-dir "$keydir/workers"
  fi
done
allow=$keydir/allowed-workers.txt
{
  echo "# trajlut coordinator allow-list: one worker CURVE public key (Z85) per line"
  for pub in "$keydir"/workers/*.pub; do
    [[ -e "$pub" ]] || continue  # no workers yet: an empty list admits nobody
    echo "# $(basename "$pub" .pub)"
    grep -v '^#' "$pub"
  done
} > "$allow.tmp"
mv "$allow.tmp" "$allow"
chmod 0644 "$keydir/coordinator.pub" "$allow"
echo "keys in $keydir; allow-list $allow admits $(grep -vc '^#' "$allow") worker(s)"
