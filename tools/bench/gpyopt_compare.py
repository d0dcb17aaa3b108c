#!/usr/bin/env python3
"""Time GPyOpt 1.2.6 on the BO problem of `gaintune bench speed`, against gaintune, one run.

Same problem as host/bench/bench_bo.cpp (bo helper's `bench speed`): minimise
    f(z) = 1 + sum_i [(z_i - 0.3 - 0.4 i/d)^2 + 0.05 (1 + sin(7 z_i + i))]  on [0, 1]^d,
GP with an ARD Matern-5/2 kernel on log f (gaintune models log J; here Y = log f too),
normalised outputs, GP-UCB/LCB with sqrt(beta) = 2 (gaintune's default beta = 4 is
GPyOpt's acquisition_weight = 2). For each (d, n): n points (3 uniform random, then BO
iterations so the design has a realistic spread), then `--iters` further BO iterations timed one
by one; the median per iteration (model refit + acquisition optimisation + suggestion) is the
figure, as in `gaintune bench speed`. GPyOpt runs with its defaults otherwise (GPy model
optimised with its default restarts; L-BFGS acquisition optimiser). Process CPU time is used,
not wall time, because the machine is shared.

Usage: gpyopt_compare.py --gaintune build/bin/gaintune [--sizes 4x30,48x100] [--iters 5]
Prints gaintune's output, then one line per size:
    d=.. n=.. gpyopt_ms=.. gaintune_ms=.. ratio=.. (speed-table row d=.. n=.., column ms_med: '...')
gaintune_ms is the ms_med column of the speed table's row for (d, n) (speed_table.py), and the
line quotes that row.
"""
import argparse
import os
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import speed_table  # noqa: E402


def speed_fn(z, d):
    i = np.arange(d)
    t = z - 0.3 - 0.4 * i / d
    return 1.0 + np.sum(t * t + 0.05 * (1.0 + np.sin(7.0 * z + i)), axis=-1)


def time_gpyopt(d, n, iters, seed):
    import GPy
    import GPyOpt

    rng = np.random.default_rng(99 + seed)
    domain = [{"name": "z%d" % i, "type": "continuous", "domain": (0.0, 1.0)} for i in range(d)]
    f = lambda Z: np.log(speed_fn(np.atleast_2d(Z), d)).reshape(-1, 1)
    X = rng.uniform(size=(3, d))
    Y = f(X)

    def step(X, Y):
        bo = GPyOpt.methods.BayesianOptimization(
            f=None, domain=domain, X=X, Y=Y, model_type="GP",
            kernel=GPy.kern.Matern52(input_dim=d, ARD=True),
            acquisition_type="LCB", acquisition_weight=2.0, normalize_Y=True,
            exact_feval=False, de_duplication=False)
        x = bo.suggest_next_locations()
        return x

    # Grow the design with BO suggestions up to n (untimed), then time `iters` steps.
    while X.shape[0] < n:
        x = step(X, Y)
        X, Y = np.vstack([X, x]), np.vstack([Y, f(x)])
    ms = []
    for _ in range(iters):
        t0 = time.process_time()
        x = step(X, Y)
        ms.append(1e3 * (time.process_time() - t0))
        X, Y = np.vstack([X, x]), np.vstack([Y, f(x)])
    return float(np.median(ms))


def gaintune_speed_output(exe, dims, maxn):
    out = subprocess.run([exe, "bench", "speed", "--dims", ",".join(map(str, dims)), "--max-n", str(maxn)],
                         check=True, capture_output=True, text=True).stdout
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--gaintune", required=True)
    ap.add_argument("--sizes", default="4x30,48x100")
    ap.add_argument("--iters", type=int, default=5)
    a = ap.parse_args()
    sizes = [tuple(int(v) for v in s.split("x")) for s in a.sizes.split(",")]
    dims = sorted({d for d, _ in sizes})
    maxn = max(n for _, n in sizes)
    table = gaintune_speed_output(a.gaintune, dims, maxn)
    sys.stdout.write(table)
    try:
        rows = speed_table.parse(table)
    except speed_table.SpeedTableError as e:
        sys.exit("gpyopt_compare: %s" % e)
    for d, n in sizes:
        g, used = speed_table.describe(d, n, rows)
        p = time_gpyopt(d, n, a.iters, 0)
        ratio = p / g if g else float("nan")
        print("d=%d n=%d gpyopt_ms=%.1f gaintune_ms=%s ratio=%.1f (%s)"
              % (d, n, p, "%.3f" % g if g else "n/a", ratio, used))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
