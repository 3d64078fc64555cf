#!/usr/bin/env bash
# Before/after table of trajlut-bench-collision's CPU rows: best of the runs per
# binary and row, and each side's ratio to FCL's fastest way (best of all runs:
# FCL's code is the same in both binaries; full-result rows against FCL with
# nearest points, the others against distances only).
#
#   bench/collision/compare-cpu-runs.sh NEW_RUN... -- OLD_RUN...
#
# A run is the whole output of `trajlut-bench-collision` (e.g. --fcl-pairs 100000).
# Alternate the binaries when producing them (new 1, old 1, new 2, old 2): the
# dev VM's rates drift by several per cent over minutes.
set -euo pipefail
usage() { echo "usage: $0 NEW_RUN... -- OLD_RUN..." >&2; exit 2; }
new=() old=() side=new
for f in "$@"; do
  if [[ $f == -- ]]; then side=old; continue; fi
  [[ -r $f ]] || { echo "$0: cannot read $f" >&2; exit 2; }
  if [[ $side == new ]]; then new+=("$f"); else old+=("$f"); fi
done
(( ${#new[@]} > 0 && ${#old[@]} > 0 )) || usage

# One line per measurement: side, key (pair|precision|variant), rate.
extract() {
  awk -v side="$1" '
    ($1 == "cpu1" || $1 == "trajcpu") && NF >= 7 {
      variant = $4; for (i = 5; i <= NF - 5; ++i) variant = variant " " $i
      print side "\t" $2 "|" $3 "|" variant "\t" $(NF - 4)
    }
    $1 == "fcl1" && $3 == "double" && ($4 == "points," || $4 == "distance,") {
      print "fcl\t" $2 "|" $4 "\t" $NF
    }' "${@:2}"
}
{ extract new "${new[@]}"; extract old "${old[@]}"; } | awk -F'\t' '
  { if (!($1 SUBSEP $2 in best) || $3 + 0 > best[$1, $2]) best[$1, $2] = $3 + 0
    if ($1 == "new") {
      split($2, k, "|")
      if (!(k[1] in seen_pair)) { seen_pair[k[1]] = 1; pairs[++np] = k[1] }
      if (!(k[3] in seen_var)) { seen_var[k[3]] = 1; vars[++nv_] = k[3] }
    } }
  END {
    printf "best of each binary'"'"'s runs, pairs/s; x F = ours / FCL'"'"'s fastest way (best of all runs)\n"
    for (p = 1; p <= 2; ++p) {
      prec = p == 1 ? "double" : "float"
      printf "\n%s:\n%-16s | %-20s| %9s %9s %7s | %7s %7s\n", prec, "pair", "variant", "new", "old", "new/old", "x F new", "x F old"
      for (i = 1; i <= np; ++i) for (j = 1; j <= nv_; ++j) {
        key = pairs[i] "|" prec "|" vars[j]; if (!(("new", key) in best)) continue
        nv = best["new", key]; ov = best["old", key]
        f = best["fcl", pairs[i] "|" (index(vars[j], "full") ? "points," : "distance,")]
        xf = (prec == "double" && f > 0) ? sprintf("%7.1f %7.1f", nv / f, ov / f) : ""
        printf "%-16s | %-20s| %9.3e %9.3e %7.2f | %s\n", pairs[i], vars[j], nv, ov, (ov > 0 ? nv / ov : 0), xf
      }
    }
    printf "\nFCL 0.7 fastest way, pairs/s (best of all runs): points / distance\n"
    for (i = 1; i <= np; ++i)
      printf "%-16s %9.3e %9.3e\n", pairs[i], best["fcl", pairs[i] "|points,"], best["fcl", pairs[i] "|distance,"]
  }'
