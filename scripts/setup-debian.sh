#!/usr/bin/env bash
# Installs the Debian 12 packages trajlut builds against (run as root).
# nvcc is optional: CUDA is built when /usr/local/cuda/bin/nvcc exists.  slurm-wlm, munge,
# jq and iproute2 serve tests/cluster (a local Slurm, network namespaces); the packages start
# no daemons.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libnlopt-cxx-dev libnlopt-dev libzmq3-dev cppzmq-dev
  libprotobuf-dev protobuf-compiler libsqlite3-dev sqlite3 libspdlog-dev
  liburdfdom-dev libassimp-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libsystemd-dev
  libgtest-dev libfcl-dev libode-dev systemd
  slurm-wlm munge jq iproute2
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
