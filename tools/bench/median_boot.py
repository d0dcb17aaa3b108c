#!/usr/bin/env python3
"""Median fraction of the attainable improvement, eta_t / eta_star, of a study CSV
(`gaintune bench PLANT --out F.csv`, rows method,run,iter,value) at 10, 20 and 30 evaluations,
with a bootstrap 90 % interval of the median over the runs (2000 resamples, seeded).

usage: median_boot.py F.csv ETA_STAR [--method NAME]
The median is the linear-interpolation quantile `gaintune bench` prints (bench_study_report.cpp).
"""
import csv
import random
import sys


def median(v):
    v = sorted(v)
    p = 0.5 * (len(v) - 1)
    i = int(p)
    f = p - i
    return v[i] * (1 - f) + v[i + 1] * f if i + 1 < len(v) else v[i]


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    path, eta = sys.argv[1], float(sys.argv[2])
    method = sys.argv[4] if len(sys.argv) > 4 and sys.argv[3] == "--method" else None
    runs = {}
    for r in csv.DictReader(open(path)):
        if method and r["method"] != method:
            continue
        runs.setdefault((r["method"], int(r["run"])), {})[int(r["iter"])] = float(r["value"])
    if not runs:
        sys.exit(f"{path}: no rows")
    rng = random.Random(1)
    cells = []
    for it in (10, 20, 30):
        v = [runs[k][it] / eta for k in runs if it in runs[k]]
        if not v:
            continue
        b = sorted(median(rng.choices(v, k=len(v))) for _ in range(2000))
        cells.append(f"frac{it} {median(v):.3f} (90% [{b[100]:.3f}, {b[1900]:.3f}])")
    print(f"{path}: {len(runs)} runs: " + "; ".join(cells))


if __name__ == "__main__":
    main()
