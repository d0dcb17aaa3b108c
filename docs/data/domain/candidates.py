#!/usr/bin/env python3
"""The candidates table of docs/RESULTS.md from docs/data/domain/dev/PLANT_sSEED_LABEL.csv.

Usage: candidates.py DIR [--strict X]   One row per setting (LABEL), per plant and seed: median
η at iterations 5 and 30, and the first iteration where the 75th percentile is below 0 (with
--strict X, in parentheses: below −X).
"""
import collections
import csv
import glob
import math
import os
import re
import sys


def quant(v, q):
    v = sorted(v)
    h = (len(v) - 1) * q
    lo = int(math.floor(h))
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (h - lo) * (v[hi] - v[lo])


def main():
    args = sys.argv[1:]
    strict = None
    if "--strict" in args:
        i = args.index("--strict")
        strict = float(args[i + 1])
        del args[i:i + 2]
    d = args[0]
    cells = collections.defaultdict(dict)
    cols, rows = [], []
    for path in sorted(glob.glob(os.path.join(d, "*_s*_*.csv"))):
        if path.endswith("-stats.csv"):
            continue
        m = re.match(r"(\w+)_s(\d+)_(.+)\.csv", os.path.basename(path))
        plant, seed, label = m.group(1), m.group(2), m.group(3)
        ser = collections.defaultdict(list)
        for r in csv.DictReader(open(path)):
            ser[int(r["iter"])].append(float(r["value"]))
        f75 = next((it for it in sorted(ser) if quant(ser[it], .75) < 0), None)
        col = "%s s%s" % (plant, seed)
        if col not in cols:
            cols.append(col)
        if label not in rows:
            rows.append(label)
        cells[label][col] = "%+.3f / %+.3f / %s" % (quant(ser[5], .5), quant(ser[30], .5), f75 or "never")
        if strict is not None:
            fs = next((it for it in sorted(ser) if quant(ser[it], .75) < -strict), None)
            cells[label][col] += " (%s)" % (fs or "never")
    print("| setting | " + " | ".join(cols) + " |")
    print("|---|" + "---|" * len(cols))
    order = ["default", "paper"] + [r for r in rows if r not in ("default", "paper")]
    for label in order:
        if label in cells:
            print("| %s | %s |" % (label, " | ".join(cells[label].get(c, "") for c in cols)))


if __name__ == "__main__":
    main()
