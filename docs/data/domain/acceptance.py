#!/usr/bin/env python3
"""The domain-selection acceptance figures from `gaintune bench` CSVs of this folder.

Usage: acceptance.py DIR SEED [SEED ...] [--methods a,b] [--plants p,q]
(reads DIR/PLANT_sSEED.csv and -stats.csv; one table per plant, a row per seed and method)
Per plant and seed: per method median [25th, 75th] at iterations 5, 10, 15, 20, 30, the first
iteration where the median / the 75th percentile is below 0, the posterior scale (median over
runs), and the pre-check's false rejections: rejected gains whose episode (run anyway, on the
same noise seed, not told to the tuner) completed, as a share of all suggestions whose episode
completed or would have. Percentiles interpolate linearly (as study_table.py).
"""
import collections
import csv
import math
import os
import sys


def quant(v, q):
    v = sorted(v)
    h = (len(v) - 1) * q
    lo = int(math.floor(h))
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (h - lo) * (v[hi] - v[lo])


def first_below(series, q):
    for it in sorted(series):
        if quant(series[it], q) < 0:
            return it
    return None


def main():
    args = sys.argv[1:]
    keep = plants = None
    for flag in ("--methods", "--plants"):
        if flag in args:
            i = args.index(flag)
            val = args[i + 1].split(",")
            del args[i:i + 2]
            if flag == "--methods":
                keep = val
            else:
                plants = val
    d, seeds = args[0], args[1:]
    for plant in plants or ("cartpole", "disk", "furuta", "quadcopter"):
        head = False
        for seed in seeds:
            path = os.path.join(d, "%s_s%s.csv" % (plant, seed))
            if not os.path.exists(path):
                continue
            data = collections.OrderedDict()
            for r in csv.DictReader(open(path)):
                data.setdefault(r["method"], collections.defaultdict(list))[int(r["iter"])].append(float(r["value"]))
            stats = collections.defaultdict(list)
            sp = path.replace(".csv", "-stats.csv")
            if os.path.exists(sp):
                for r in csv.DictReader(open(sp)):
                    stats[r["method"]].append(r)
            if not head:
                print("%s:\n" % plant)
                print("| seed | method | runs | it 5 | it 10 | it 15 | it 20 | it 30 | median < 0 from | 75th < 0 from | c (median) | pre-check rejections / of them would complete (share of completing suggestions) |")
                print("|---|---|---|---|---|---|---|---|---|---|---|---|")
                head = True
            for m, ser in data.items():
                if keep and m not in keep:
                    continue
                cells = []
                for it in (5, 10, 15, 20, 30):
                    v = ser.get(it)
                    cells.append("%+.3f [%+.3f, %+.3f]" % (quant(v, .5), quant(v, .25), quant(v, .75)) if v else "")
                f50, f75 = first_below(ser, .5), first_below(ser, .75)
                st = stats.get(m, [])
                c = quant([float(r["posterior_scale"]) for r in st if r["ok"] == "1"], .5) if st else float("nan")
                rej = sum(float(r["rejected_precheck"]) for r in st)
                wc = sum(float(r["precheck_would_complete"]) for r in st)
                done = sum(float(r["rollouts"]) - float(r["aborted"]) for r in st)
                share = 100 * wc / (done + wc) if done + wc > 0 else 0
                print("| %s | %s | %d | %s | %s | %s | %.3g | %.0f / %.0f (%.1f %%) |" % (
                    seed, m, len(ser[1]), " | ".join(cells), f50 or "never", f75 or "never", c, rej, wc, share))
        if head:
            print()


if __name__ == "__main__":
    main()
