#!/usr/bin/env bash
# deploy/ checked for real: install.sh stages everything under a DESTDIR; the staged units
# (ExecStart pointing at the staged, built binaries) pass `systemd-analyze verify` without
# a single warning; trajlut-worker-instance maps instance names to GPUs; the Slurm node
# script starts slots x GPUs workers; gen-curve-keys.sh writes loadable CURVE keys.
#   deploy_test.sh SOURCE_DIR BUILD_DIR
# Exit 77 (ctest SKIP) only when systemd-analyze is absent, after the non-systemd checks.
set -euo pipefail
src=${1:?source dir}
build=${2:?build dir}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# ---- install.sh into a staging root ----------------------------------------------------
DESTDIR=$tmp/root bash "$src/deploy/install.sh" "$build" all > "$tmp/install.log"
for f in usr/local/bin/trajlut usr/local/bin/trajlut-coordinator usr/local/bin/trajlut-worker \
         usr/local/lib/trajlut/trajlut-worker-instance \
         etc/systemd/system/trajlut-coordinator.service etc/systemd/system/trajlut-worker@.service \
         etc/systemd/system/trajlut-mps.service etc/trajlut/coordinator.conf \
         etc/trajlut/worker.conf etc/trajlut/mps.conf etc/trajlut/client.conf; do
  [[ -e "$tmp/root/$f" ]] || fail "install.sh did not stage /$f"
done
# A second install keeps a site's edited config.
echo "# edited" >> "$tmp/root/etc/trajlut/worker.conf"
DESTDIR=$tmp/root bash "$src/deploy/install.sh" "$build" worker > /dev/null
grep -q "^# edited" "$tmp/root/etc/trajlut/worker.conf" || fail "install.sh overwrote worker.conf"

# ---- trajlut-worker-instance: GPU[-SLOT] -> CUDA_VISIBLE_DEVICES, --name ---------------
fake=$tmp/fake-worker
cat > "$fake" <<'FAKE'
#!/bin/sh
echo "CUDA_VISIBLE_DEVICES=[$CUDA_VISIBLE_DEVICES] $*"
FAKE
chmod +x "$fake"
instance=$src/deploy/trajlut-worker-instance
host=$(hostname -s)
out=$(TRAJLUT_WORKER_BIN=$fake TRAJLUT_WORKER_ARGS="--threads 3" "$instance" 1-2)
[[ "$out" == "CUDA_VISIBLE_DEVICES=[1] --name $host-1-2 --gpu 0 --threads 3" ]] || fail "instance 1-2: $out"
out=$(TRAJLUT_WORKER_BIN=$fake "$instance" 0)
[[ "$out" == "CUDA_VISIBLE_DEVICES=[0] --name $host-0 --gpu 0" ]] || fail "instance 0: $out"
out=$(TRAJLUT_WORKER_BIN=$fake "$instance" cpu-1)
[[ "$out" == "CUDA_VISIBLE_DEVICES=[] --name $host-cpu-1 --cpu" ]] || fail "instance cpu-1: $out"
if TRAJLUT_WORKER_BIN=$fake "$instance" gpu0 2> "$tmp/err"; then fail "instance gpu0 accepted"; fi
grep -q "not a number" "$tmp/err" || fail "instance gpu0: message $(cat "$tmp/err")"

# ---- Slurm node script: slots x GPUs workers with distinct names ------------------------
bash -n "$src/deploy/slurm/trajlut-workers.sbatch"
out=$(PATH=/usr/bin:/bin CUDA_VISIBLE_DEVICES=0,1 TRAJLUT_SLOTS_PER_GPU=2 TRAJLUT_WORKER_BIN=$fake \
      TRAJLUT_ENDPOINT=tcp://head:5555 SLURM_JOB_ID=42 TMPDIR=$tmp bash "$src/deploy/slurm/trajlut-node.sh")
for name in 0-0 0-1 1-0 1-1; do
  gpu=${name%-*}
  echo "$out" | grep -qx "CUDA_VISIBLE_DEVICES=\[$gpu\] --name $host-$name --gpu 0 --endpoint tcp://head:5555" ||
    fail "slurm node script: no worker $name in: $out"
done
[[ $(echo "$out" | grep -c -- "--name") == 4 ]] || fail "slurm node script: not 4 workers: $out"

# ---- CURVE keys --------------------------------------------------------------------------
TRAJLUT=$build/bin/trajlut bash "$src/deploy/gen-curve-keys.sh" "$tmp/keys" node01 node02 > /dev/null
for f in coordinator.key coordinator.pub workers/node01.key workers/node02.pub allowed-workers.txt; do
  [[ -s "$tmp/keys/$f" ]] || fail "gen-curve-keys.sh did not write $f"
done
[[ $(stat -c %a "$tmp/keys/coordinator.key") == 600 ]] || fail "coordinator.key is not mode 0600"
[[ $(grep -vc '^#' "$tmp/keys/allowed-workers.txt") == 2 ]] || fail "allow-list does not hold 2 keys"
# Z85 keys: 40 characters of the Z85 alphabet.
grep -v '^#' "$tmp/keys/allowed-workers.txt" | grep -Eqvx '[]0-9A-Za-z.:+=^!/*?&<>()@%$#{}[-]{40}' &&
  fail "allow-list holds a line that is not a Z85 key"
# Re-running keeps existing keys (deployed workers stay admitted).
before=$(cat "$tmp/keys/workers/node01.key")
TRAJLUT=$build/bin/trajlut bash "$src/deploy/gen-curve-keys.sh" "$tmp/keys" node01 node03 > /dev/null
[[ $(cat "$tmp/keys/workers/node01.key") == "$before" ]] || fail "gen-curve-keys.sh replaced node01.key"
[[ $(grep -vc '^#' "$tmp/keys/allowed-workers.txt") == 3 ]] || fail "allow-list does not hold 3 keys"
# The coordinator starts with the generated files (it refuses unreadable or malformed keys):
# it prints its endpoint once the key and the allow-list are loaded and the socket is bound.
"$build/bin/trajlut-coordinator" --endpoint "tcp://127.0.0.1:*" --force-curve --db "$tmp/curve.sqlite" \
  --curve-secret-key "$tmp/keys/coordinator.key" --curve-allow "$tmp/keys/allowed-workers.txt" \
  > "$tmp/coord.out" 2> "$tmp/coord.err" &
coord=$!
for _ in $(seq 100); do
  grep -q '^endpoint ' "$tmp/coord.out" && break
  kill -0 "$coord" 2> /dev/null || break
  sleep 0.1
done
grep -q '^endpoint tcp://127.0.0.1:' "$tmp/coord.out" || {
  kill "$coord" 2> /dev/null || true
  fail "trajlut-coordinator did not start with the generated keys: $(cat "$tmp/coord.err")"
}
kill -TERM "$coord"
wait "$coord" || fail "trajlut-coordinator did not stop cleanly on SIGTERM"
if "$build/bin/trajlut" keygen coordinator --out-dir "$tmp/keys" 2> "$tmp/err"; then
  fail "keygen overwrote an existing key without --force"
fi
grep -q "already exists" "$tmp/err" || fail "keygen message: $(cat "$tmp/err")"

# ---- systemd-analyze verify on the staged units -------------------------------------------
if ! command -v systemd-analyze > /dev/null; then
  echo "SKIP: systemd-analyze not installed (unit checks skipped)"
  exit 77
fi
units=$tmp/units
mkdir -p "$units"
mps=$(command -v nvidia-cuda-mps-control || echo /bin/true)  # no NVIDIA driver here: a stand-in
for u in trajlut-coordinator.service trajlut-worker@.service trajlut-mps.service; do
  sed -e "s#/usr/local/bin/#$tmp/root/usr/local/bin/#g" \
      -e "s#/usr/local/lib/trajlut/#$tmp/root/usr/local/lib/trajlut/#g" \
      -e "s#/usr/bin/nvidia-cuda-mps-control#$mps#g" \
      -e "s#EnvironmentFile=\(-\?\)/etc/trajlut/#EnvironmentFile=\1$tmp/root/etc/trajlut/#g" \
      "$tmp/root/etc/systemd/system/$u" > "$units/$u"
done
cp "$units/trajlut-worker@.service" "$units/trajlut-worker@0-1.service"
# verify prints warnings (unknown keys, bad values) without failing: any output is a failure.
if ! (cd "$units" && systemd-analyze verify ./trajlut-coordinator.service \
        ./trajlut-worker@0-1.service ./trajlut-mps.service) > "$tmp/verify.log" 2>&1; then
  cat "$tmp/verify.log" >&2
  fail "systemd-analyze verify failed"
fi
if [[ -s "$tmp/verify.log" ]]; then
  cat "$tmp/verify.log" >&2
  fail "systemd-analyze verify printed warnings"
fi
# The check can fail: a unit with an unknown key and a missing binary is caught.
printf '[Service]\nExecStart=/nonexistent/trajlut\nProtectSystm=strict\n' > "$units/broken.service"
if (cd "$units" && systemd-analyze verify ./broken.service) > "$tmp/broken.log" 2>&1 && \
   [[ ! -s "$tmp/broken.log" ]]; then
  fail "systemd-analyze verify accepted a broken unit: the check is vacuous"
fi
echo "deploy: install, worker instances, Slurm node script, CURVE keys, systemd-analyze verify: OK"
