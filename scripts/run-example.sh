#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: packages, configure, build, and
# `trajlut run` on an example scenario, leaving the finished table in SQLite.
#   bash scripts/run-example.sh [SCENARIO.yaml] [DB.sqlite]
set -euo pipefail
cd "$(dirname "$0")/.."
scenario=${1:-examples/capture.yaml}
db=${2:-$(basename "${scenario%.yaml}").sqlite}
bash scripts/setup-debian.sh
bash scripts/build.sh
exec "${BUILD_DIR:-build}/bin/trajlut" run "$scenario" --db "$db"
