#!/bin/bash
# The examples of `trajlut --help`, `trajlut query --help` and the README's quick start that
# read a table or solve a cell, run as written on tables of the shipped examples: catch.sqlite
# (examples/catch.yaml, all 27 cells) and capture.sqlite (examples/capture.yaml on a 2-point
# grid, 64 cells: the examples' values lie inside the full grid's ranges, which it shares).
# Each must exit 0.  Usage: examples_test.sh BIN_DIR SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
work=$(mktemp -d /tmp/trajlut-examples.XXXXXX)
trap 'rm -rf "$work"' EXIT
cd "$work"
mkdir -p build examples
ln -s "$bin" build/bin
for f in "$src"/examples/*; do ln -s "$f" examples/; done
export PATH="$bin:$PATH"

trajlut run examples/catch.yaml --db catch.sqlite --threads 2 >/dev/null 2>&1
trajlut run examples/capture.yaml --db capture.sqlite --grid-points 2 --threads 2 >/dev/null 2>&1

# The example lines of a help text: "  trajlut query ..." with "\" continuations joined.
help_examples() {
  awk '/^Examples/ {on = 1; next} on && /^  trajlut / {line = $0; while (line ~ /\\$/) {
         sub(/\\$/, "", line); getline nxt; line = line nxt } print line }' |
    grep -E "^ *trajlut (query|solve) " || true
}
# The README's quick-start lines that query or solve.
readme_examples() {
  sed -n '/^```sh/,/^```/p' "$src/README.md" | grep -E "^build/bin/trajlut (query|solve) " || true
}

n=0
while IFS= read -r cmd; do
  [ -n "$cmd" ] || continue
  echo "+ $cmd"
  if ! out=$(bash -o pipefail -c "$cmd" 2>&1); then
    echo "$out" | tail -5
    echo "FAIL: example exited non-zero: $cmd"
    exit 1
  fi
  n=$((n + 1))
done < <({ trajlut --help | help_examples; trajlut query --help | help_examples; readme_examples; })
if [ "$n" -lt 6 ]; then
  echo "FAIL: found only $n examples (the help texts or the README changed shape?)"
  exit 1
fi
echo "OK: $n examples ran"
