#!/usr/bin/env python3
"""Judges "stop a start that is not going to be feasible" rules on the output of
`trajlut-bench-planner stall` (one line per SLSQP run: cell kind start end iterations
reason [cost] | scaled violation per iteration).  For each rule: how many runs that ended
feasible it would have stopped (results lost), and the share of the iterations of the
runs that ended infeasible it would have saved.

    bench/planner/stall-rules.py STALL_OUTPUT...
"""
import itertools
import math
import statistics
import sys

runs = []  # (kind, end feasible, iterations, violations)
for name in sys.argv[1:]:
    for line in open(name):
        if line.startswith("#") or "|" not in line:
            continue
        head, trace = line.split("|", 1)
        h = head.split()
        runs.append((h[1], h[3] == "feas", int(h[4]), [float(t) for t in trace.split()]))
if not runs:
    sys.exit("stall-rules.py: no runs in " + " ".join(sys.argv[1:]))
feasible = [r for r in runs if r[1]]
infeasible = [r for r in runs if not r[1]]
infeasible_iters = sum(r[2] for r in infeasible)
if len(infeasible) < 2 or len(feasible) < 2:
    sys.exit("stall-rules.py: needs at least two runs that end feasible and two that end infeasible")
for kind in ("cold", "seed"):
    k = [r for r in runs if r[0] == kind]
    print(f"{kind}: {len(k)} runs; ended feasible {sum(r[1] for r in k)} ({sum(r[2] for r in k if r[1])} iterations), "
          f"infeasible {sum(not r[1] for r in k)} ({sum(r[2] for r in k if not r[1])} iterations)")
deciles = lambda xs: [round(x, 2) for x in statistics.quantiles(xs, n=10)]
print("ended infeasible: smallest scaled violation of the run, deciles", deciles([min(r[3]) for r in infeasible]))
print("ended infeasible: iterations, deciles", deciles([r[2] for r in infeasible]))
first = [next((i for i, x in enumerate(r[3]) if x <= 1), None) for r in feasible]
print("ended feasible: first feasible iterate as a fraction of the run, deciles",
      deciles([f / len(r[3]) for f, r in zip(first, feasible) if f is not None]))


def report(label, stop):
    lost = saved = 0
    for r in runs:
        k = stop(r[3])
        if k is None or k >= r[2]:
            continue
        if r[1]:
            lost += 1
        else:
            saved += r[2] - k
    print(f"  {label}: ended-feasible runs stopped {lost:5d} of {len(feasible)}; "
          f"ended-infeasible iterations saved {saved / infeasible_iters:.2f}")


def stalled(v, k0, w, eps, vmin):
    """Stop at k >= k0 when the last w iterates did not improve the best violation by eps and it is above vmin."""
    best = list(itertools.accumulate(v, min))
    for k in range(max(k0, w), len(v)):
        if min(v[k - w + 1:k + 1]) > (1 - eps) * best[k - w] and best[k] > vmin:
            return k + 1
    return None


print("rule A: stall (no eps-improvement of the best violation within w iterations, after k0, above vmin)")
for k0, w, eps, vmin in itertools.product([10, 30], [5, 20], [0.01, 0.1], [1, 10, 100]):
    report(f"k0={k0:2d} w={w:2d} eps={eps:4.2f} vmin={vmin:3g}", lambda v: stalled(v, k0, w, eps, vmin))
print("rule B: no iterate with scaled violation <= x by iteration n")
for x, n in itertools.product([1, 3, 10], [20, 30, 40, 50, 60]):
    report(f"x={x:2g} n={n:2d}", lambda v: n if not any(t <= x for t in v[:n]) else None)
