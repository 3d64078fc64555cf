#!/bin/bash
# A finished table deployed read-only: the file mode 0444 in a directory of mode 0555,
# queried by an unprivileged user (nobody) with `trajlut query` (nearest, --json, and a
# re-plan with --reoptimize).  As root (CI) the query drops to nobody through setpriv;
# where that is impossible the test is skipped (exit 77).
# Usage: readonly_table_test.sh TRAJLUT_BIN SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
work=$(mktemp -d /tmp/trajlut-readonly.XXXXXX)
cleanup() { chmod -R u+w "$work" 2>/dev/null || true; rm -rf "$work"; }
trap cleanup EXIT
chmod 0755 "$work"

as_user=()
if [ "$(id -u)" = 0 ]; then
  if ! command -v setpriv >/dev/null || ! setpriv --reuid=nobody --regid=nogroup --clear-groups true 2>/dev/null; then
    echo "SKIP: running as root and cannot drop to nobody with setpriv"
    exit 77
  fi
  as_user=(setpriv --reuid=nobody --regid=nogroup --clear-groups)
  if ! "${as_user[@]}" test -x "$bin"; then
    echo "SKIP: nobody cannot execute $bin (a parent directory is not searchable)"
    exit 77
  fi
fi

"$bin" run "$src/examples/catch.yaml" --db "$work/build.sqlite" --grid-points 2 --threads 2 >/dev/null
mkdir "$work/deploy"
cp "$work/build.sqlite" "$work/deploy/catch.sqlite"
chmod 0444 "$work/deploy/catch.sqlite"
chmod 0555 "$work/deploy"

query=("${as_user[@]}" "$bin" query --db "$work/deploy/catch.sqlite" -p y=0.05 -p vx=-0.6 -p vz=4.7)
out=$("${query[@]}" --json)
python3 - "$out" <<'PY'
import json, sys
a = json.loads(sys.argv[1])
assert a["cell"]["status"] == "converged", a["cell"]["status"]
# The 2-point grid's steps: y 0.3, vx 0.4, vz 0.4; the cell sits on a grid corner.
q, c = a["query"], a["cell"]
steps = {"y": 0.3, "vx": 0.4, "vz": 0.4}
lows = {"y": -0.15, "vx": -0.8, "vz": 4.5}
for k in steps:
    i = (c[k] - lows[k]) / steps[k]
    assert abs(i - round(i)) < 1e-9 and round(i) in (0, 1), (k, c[k])
d = sum(((q[k] - c[k]) / steps[k]) ** 2 for k in steps) ** 0.5
assert abs(d - a["distance_grid_steps"]) < 1e-9, (d, a["distance_grid_steps"])
print("nearest cell", a["cell"]["cell_id"], "at", a["distance_grid_steps"], "grid steps")
PY
out=$("${query[@]}" --reoptimize --json)
python3 - "$out" <<'PY'
import json, sys
a = json.loads(sys.argv[1])
assert a["reoptimize_start"] in ("interpolated", "nearest", "cold"), a
assert a["reoptimized"]["status"] in ("converged", "infeasible"), a["reoptimized"]["status"]
print("re-plan", a["reoptimized"]["status"], "from the", a["reoptimize_start"], "start")
PY
# Nothing was created beside the table.
extra=$(ls -A "$work/deploy" | grep -v '^catch.sqlite$' || true)
if [ -n "$extra" ]; then
  echo "FAIL: files created in the read-only directory: $extra"
  exit 1
fi
echo "OK: read-only table queried as $("${as_user[@]}" id -un)"
