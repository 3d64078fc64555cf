#!/usr/bin/env bash
# bench/smoke/run-and-match.sh [--exit N] PATTERN... -- COMMAND [ARG...]
#
# The check behind the bench-smoke tests: runs COMMAND, prints its output, and passes (exit 0)
# when COMMAND exits N (default 0) and its output (stdout and stderr) has a line matching each
# PATTERN (grep -E).  COMMAND's exit code 77 (no GPU: nothing run) is passed through, for
# ctest's SKIP_RETURN_CODE; any other failure exits 1 and names what was missing.
set -uo pipefail
expect=0
if [[ ${1:-} == --exit ]]; then expect=$2; shift 2; fi
patterns=()
while [[ $# -gt 0 && $1 != -- ]]; do patterns+=("$1"); shift; done
[[ $# -gt 1 ]] || { echo "usage: run-and-match.sh [--exit N] PATTERN... -- COMMAND [ARG...]" >&2; exit 2; }
shift
log=$(mktemp)
trap 'rm -f "$log"' EXIT
"$@" > "$log" 2>&1
rc=$?
cat "$log"
if [[ $rc == 77 ]]; then exit 77; fi
if [[ $rc != "$expect" ]]; then echo "run-and-match.sh: '$1' exited $rc, not $expect" >&2; exit 1; fi
missing=0
for p in "${patterns[@]}"; do
  grep -qE -- "$p" "$log" || { echo "run-and-match.sh: no line of the output matches '$p'" >&2; missing=1; }
done
exit "$missing"
