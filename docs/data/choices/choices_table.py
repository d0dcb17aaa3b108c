#!/usr/bin/env python3
"""The choices-study table from `gaintune bench cartpole` CSVs named cartpole_sSEED_LABEL.csv
(+ LABEL-stats.csv) in one folder: per setting and seed the median [25th, 75th] η at 5, 10, 30,
the first iteration with the 75th percentile below 0, the runs below 0 at 30, the episodes run
and the growth-when-flat events per run. Percentiles as tools/bench/study_table.py.
Usage: choices_table.py DIR"""
import collections, csv, math, os, sys

LABELS = [("default", "**defaults**"), ("beta-0.5", "β = 0.5"), ("beta-0.75", "β = 0.75 (the previous default)"),
          ("beta-1", "β = 1"), ("beta-3", "β = 3"), ("scale-literal", "scale λ (literal)"),
          ("gamma-0.5", "DDA γ = 0.5"), ("gamma-2", "DDA γ = 2"), ("gamma-4", "DDA γ = 4"),
          ("cap-0.5", "DDA cap = 0.5"), ("cap-2", "DDA cap = 2"), ("ucb-beta-1", "UCB β = 1"),
          ("ucb-beta-9", "UCB β = 9"), ("ucb-srinivas", "UCB Srinivas"), ("refit-full-1", "full refit every obs."),
          ("refit-full-0", "no full refit"), ("abort-extrapolate", "aborts completed at x_s"),
          ("precheck-off", "pre-check off"), ("threshold-0.5", "pre-check threshold 0.5"),
          ("threshold-0.95", "pre-check threshold 0.95")]


def quant(v, q):
    v = sorted(v)
    h = (len(v) - 1) * q
    lo = int(math.floor(h))
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (h - lo) * (v[hi] - v[lo])


def cell(v):
    return "%+.3f [%+.3f, %+.3f]" % (quant(v, .5), quant(v, .25), quant(v, .75))


d = sys.argv[1]
print("| setting | seed | iter 5 | iter 10 | iter 30 | 75th < 0 from | runs < 0 at 30 | episodes run / 30 | growth events / run |")
print("|---|---|---|---|---|---|---|---|---|")
for label, name in LABELS:
    for seed in (1, 2):
        f = os.path.join(d, "cartpole_s%d_%s.csv" % (seed, label))
        if not os.path.exists(f):
            continue
        by = collections.defaultdict(list)
        for r in csv.DictReader(open(f)):
            by[int(r["iter"])].append(float(r["value"]))
        last = max(by)
        first75 = next((str(i) for i in sorted(by) if quant(by[i], .75) < 0), "never")
        st = list(csv.DictReader(open(os.path.join(d, "cartpole_s%d_%s-stats.csv" % (seed, label)))))
        roll = sum(float(r["rollouts"]) for r in st) / len(st)
        grow = sum(float(r["grow_events"]) for r in st) / len(st)
        print("| %s | %d | %s | %s | %s | %s | %d | %.1f | %.2f |" % (name, seed, cell(by[5]), cell(by[10]), cell(by[last]),
              first75, sum(1 for x in by[last] if x < 0), roll, grow))
