#!/usr/bin/env bash
# Installs trajlut's daemons and units on a node (run as root):
#   deploy/install.sh BUILD_DIR [coordinator|worker|all]
# Copies the binaries to /usr/local/bin, trajlut-worker-instance to /usr/local/lib/trajlut,
# the units to /etc/systemd/system and the example configs to /etc/trajlut (existing
# configs are kept), creates the `trajlut` system user, and reloads systemd.  DESTDIR
# stages the files under another root (packaging, tests); then no user is created and
# systemd is not reloaded.
#
# Afterwards, e.g. on a head node:    systemctl enable --now trajlut-coordinator
#                  on a 4-GPU node:   systemctl enable --now trajlut-mps trajlut-worker@{0..3}-{0..1}
set -euo pipefail
build=${1:?usage: install.sh BUILD_DIR [coordinator|worker|all]}
role=${2:-all}
here=$(cd "$(dirname "$0")" && pwd)
root=${DESTDIR:-}
case "$role" in coordinator|worker|all) ;; *) echo "install.sh: role '$role' is not coordinator, worker or all" >&2; exit 2 ;; esac

install -d "$root/usr/local/bin" "$root/usr/local/lib/trajlut" "$root/etc/systemd/system" \
  "$root/etc/trajlut" "$root/etc/trajlut/keys"
chmod 0750 "$root/etc/trajlut/keys"
install -m 0755 "$build/bin/trajlut" "$root/usr/local/bin/trajlut"
units=()
confs=(client.conf)
if [[ "$role" != worker ]]; then
  install -m 0755 "$build/bin/trajlut-coordinator" "$root/usr/local/bin/"
  units+=(trajlut-coordinator.service)
  confs+=(coordinator.conf)
fi
if [[ "$role" != coordinator ]]; then
  install -m 0755 "$build/bin/trajlut-worker" "$root/usr/local/bin/"
  install -m 0755 "$here/trajlut-worker-instance" "$root/usr/local/lib/trajlut/"
  units+=(trajlut-worker@.service trajlut-mps.service)
  confs+=(worker.conf mps.conf)
fi
for u in "${units[@]}"; do install -m 0644 "$here/systemd/$u" "$root/etc/systemd/system/$u"; done
for c in "${confs[@]}"; do
  # Never overwrite a site's configuration.
  [[ -e "$root/etc/trajlut/$c" ]] || install -m 0644 "$here/etc/$c" "$root/etc/trajlut/$c"
done

if [[ -z "$root" ]]; then
  getent group trajlut >/dev/null || groupadd --system trajlut
  getent passwd trajlut >/dev/null ||
    useradd --system --gid trajlut --home-dir /var/lib/trajlut --shell /usr/sbin/nologin trajlut
  # The worker needs the GPU device nodes (group `video` on most distributions).
  if getent group video >/dev/null; then usermod -a -G video trajlut; fi
  chgrp trajlut /etc/trajlut/keys
  systemctl daemon-reload
fi
echo "installed trajlut ($role) under ${root:-/}"
