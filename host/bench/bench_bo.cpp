// `gaintune bench camel` and `gaintune bench speed`: the BO benchmarks (regret, CPU time per iteration, batch cost).
//
// camel: three-hump camel f(x, y) = 2x² − 1.05x⁴ + x⁶/6 + xy + y² (minimum 0 at the origin).
//   Per run r an initial box of side 0.5 inside [−5, 5]² that excludes the origin, drawn from
//   gt_rng_seed_stream(seed, r) (the same boxes for every method); clamp bounds [−5, 5]² for all
//   methods (DDA/VD never grow past them, UBQ's safety box is cut to them). The first evaluation
//   is the box centre (suggest with no data). The BO sees J = 1 + f with log_cost (log J ≥ 0);
//   the value written is the regret min_{s<=t} f(θ_s). --naive refits hyperparameters from the
//   prior with multi-start after every observation (the reference for "regret no worse than
//   refitting every iteration").
// speed: median CPU ms (CLOCK_THREAD_CPUTIME_ID) of one BO iteration (observe + refit on schedule + θ*/DDA + suggest) for
//   d × n, with the default settings and with the naive baseline (full multi-start refit from
//   the prior every iteration, full Cholesky), and the ratio; the best cost each reached on the
//   same test function (same 3 random starting points) as a regret check; peak RSS. Then, per d
//   at n = 100 (or --max-n), the batch row: median CPU ms of one gt_bo_suggest_batch of q points
//   (--batch-q, default 4) against q single gt_bo_suggest calls and against q gt_bo_suggest_pending
//   calls with the earlier points pending (the same points without the batch's shared work),
//   measured on the same BO state in the same command, with the ratios.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "gaintune/gt_bo.h"
#include "gaintune/gt_rng.h"
#include "bench_experiment.h"

namespace {

const char *const METHODS[] = {"dda", "vd", "ubq", "vanilla"};
const gt_bo_domain DOMAINS[] = {GT_BO_DDA, GT_BO_VD, GT_BO_UBQ, GT_BO_VANILLA};
constexpr int NMETHODS = 4;

double camel(const double *z) {
    double x = z[0], y = z[1], x2 = x * x;
    return 2 * x2 - 1.05 * x2 * x2 + x2 * x2 * x2 / 6 + x * y + y * y;
}

// The naive baseline: what a straightforward BO does each iteration — refit the hyperparameters
// from scratch (prior median + 2 random starts, up to 100 evaluations each, no warm start) and
// refactorise K in O(n³). Same GP, acquisition and optimiser code otherwise.
void naive_settings(gt_bo_settings *s) {
    s->adapt.refit_every = 1;
    s->adapt.refit_full_every = 1;
    s->refit_full_evals = 100;
    s->refit_starts = 2;
    s->refit_warm = 0;
    s->incremental = 0;
}

// The camel and speed benches measure gt_bo's DDA alone, with the settings they were chosen and
// timed with: γ = 4 (chosen on bench camel, seeds 1 and 2; 1, 2 and 4 tried), a full refit every
// 5th observation, no growth when flat, no shrink on failures, no √d lengthscale prior.
const double CAMEL_DDA_GAMMA = 4.0;

void dda_alone_settings(gt_bo_settings *s, int dim) {
    gt_bo_settings_default(s, dim);
    gt_bo_adapt_dda_alone(&s->adapt);
    s->adapt.dda_gamma = CAMEL_DDA_GAMMA;
}

// One camel run of one method; writes iters regret values.
double g_dda_gamma = CAMEL_DDA_GAMMA, g_dda_cap = GT_BO_DEFAULT_DDA_CAP;

int camel_run(int method, int run, int iters, uint64_t seed, bool naive, double *regret) {
    gt_rng r;
    gt_rng_seed_stream(&r, seed, (uint64_t)run);
    double lo[2];
    do {
        lo[0] = -5 + 9.5 * gt_rng_uniform(&r);
        lo[1] = -5 + 9.5 * gt_rng_uniform(&r);
    } while (lo[0] <= 0 && lo[0] + 0.5 >= 0 && lo[1] <= 0 && lo[1] + 0.5 >= 0);
    gt_bo_settings s;
    dda_alone_settings(&s, 2);
    s.domain = DOMAINS[method];
    for (int k = 0; k < 2; ++k) {
        s.lo[k] = lo[k];
        s.hi[k] = lo[k] + 0.5;
        s.clamp_lo[k] = -5;
        s.clamp_hi[k] = 5;
    }
    s.seed = gt_rng_u64(&r);
    s.adapt.dda_gamma = g_dda_gamma;
    s.adapt.dda_cap = g_dda_cap;
    if (naive) naive_settings(&s);
    gt_status st;
    gt_bo *bo = gt_bo_create(&s, &st);
    if (!bo) {
        std::fprintf(stderr, "bench camel: gt_bo_create: %s\n", gt_strerror(st));
        return 1;
    }
    double z[2], best = INFINITY;
    for (int t = 0; t < iters; ++t) {
        if ((st = gt_bo_suggest(bo, z)) != GT_OK) break;
        double f = camel(z);
        best = std::min(best, f);
        regret[t] = std::fabs(best);
        if ((st = gt_bo_observe(bo, z, 1.0 + f)) != GT_OK) break;
        gt_bo_event ev;
        while (gt_bo_next_event(bo, &ev)) {}
    }
    if (st != GT_OK) std::fprintf(stderr, "bench camel: %s run %d: %s (%s)\n", METHODS[method], run, gt_strerror(st), gt_bo_message(bo));
    gt_bo_destroy(bo);
    return st == GT_OK ? 0 : 1;
}

double median(double *v, size_t n) {  // sorts v in place
    std::sort(v, v + n);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

extern "C" int gt_bench_camel(int argc, char **argv) {
    long runs = 50, iters = 40, seed = 1, jobs = sysconf(_SC_NPROCESSORS_ONLN);
    const char *out = nullptr;
    bool naive = false;
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        bool has = i + 1 < argc;
        if (!std::strcmp(a, "--runs") && has) { if (!bench_parse_long(argv[++i], 1, 100000, &runs)) goto bad; }
        else if (!std::strcmp(a, "--iters") && has) { if (!bench_parse_long(argv[++i], 1, GT_MAX_OBS, &iters)) goto bad; }
        else if (!std::strcmp(a, "--seed") && has) { if (!bench_parse_long(argv[++i], 0, 0x7fffffffL, &seed)) goto bad; }
        else if (!std::strcmp(a, "--out") && has) out = argv[++i];
        else if (!std::strcmp(a, "-j") && has) { if (!bench_parse_long(argv[++i], 1, 256, &jobs)) goto bad; }
        else if (!std::strcmp(a, "--naive")) naive = true;
        else if (!std::strcmp(a, "--dda-gamma") && has) { char *e; g_dda_gamma = std::strtod(argv[++i], &e); if (*e || !(g_dda_gamma > 0)) goto bad; }
        else if (!std::strcmp(a, "--dda-cap") && has) { char *e; g_dda_cap = std::strtod(argv[++i], &e); if (*e || !(g_dda_cap > 0)) goto bad; }
        else {
            std::fprintf(stderr, "bench camel: unknown or incomplete option '%s' (usage: --runs N --iters T --seed S --out FILE.csv [-j N] [--naive] [--dda-gamma G] [--dda-cap C])\n", a);
            return 2;
        }
        continue;
    bad:
        std::fprintf(stderr, "bench camel: bad value '%s' for %s\n", argv[i], a);
        return 2;
    }
    if (jobs < 1) jobs = 1;
    const long ntask = NMETHODS * runs;
    std::vector<double> res((size_t)ntask * iters, NAN);
    int failed = 0;
    if (jobs == 1) {
        for (long t = 0; t < ntask; ++t) failed |= camel_run((int)(t / runs), (int)(t % runs), (int)iters, (uint64_t)seed, naive, &res[(size_t)t * iters]);
    } else {
        // Children write their tasks' rows (binary) into unlinked temp files; the parent merges.
        std::vector<int> fds;
        std::vector<pid_t> pids;
        for (long c = 0; c < jobs; ++c) {
            char path[] = "/tmp/gaintune-camel-XXXXXX";
            int fd = mkstemp(path);
            if (fd < 0) { std::fprintf(stderr, "bench camel: mkstemp: %s\n", std::strerror(errno)); return 1; }
            unlink(path);
            std::fflush(nullptr);
            pid_t p = fork();
            if (p < 0) { std::fprintf(stderr, "bench camel: fork: %s\n", std::strerror(errno)); return 1; }
            if (p == 0) {
                int f = 0;
                std::vector<double> row((size_t)iters);
                for (long t = c; t < ntask; t += jobs) {
                    f |= camel_run((int)(t / runs), (int)(t % runs), (int)iters, (uint64_t)seed, naive, row.data());
                    if (write(fd, row.data(), sizeof(double) * iters) != (ssize_t)(sizeof(double) * iters)) f = 1;
                }
                _exit(f);
            }
            fds.push_back(fd);
            pids.push_back(p);
        }
        for (long c = 0; c < jobs; ++c) {
            int status = 0;
            waitpid(pids[c], &status, 0);
            if (!WIFEXITED(status) || WEXITSTATUS(status)) failed = 1;
            lseek(fds[c], 0, SEEK_SET);
            for (long t = c; t < ntask; t += jobs)
                if (read(fds[c], &res[(size_t)t * iters], sizeof(double) * iters) != (ssize_t)(sizeof(double) * iters)) failed = 1;
            close(fds[c]);
        }
    }
    if (out) {
        FILE *f = std::fopen(out, "w");
        if (!f) { std::fprintf(stderr, "bench camel: cannot write %s: %s\n", out, std::strerror(errno)); return 1; }
        std::fprintf(f, "method,run,iter,value\n");
        for (long t = 0; t < ntask; ++t)
            for (long i = 0; i < iters; ++i)
                std::fprintf(f, "%s,%ld,%ld,%.10g\n", METHODS[t / runs], t % runs, i + 1, res[(size_t)t * iters + i]);
        if (std::fclose(f)) { std::fprintf(stderr, "bench camel: error writing %s\n", out); return 1; }
    }
    const int marks[] = {1, 5, 10, 20, 40};
    std::printf("camel: median regret over %ld runs%s (seed %ld)\n%-8s", runs, naive ? ", naive refit" : "", seed, "method");
    for (int m : marks)
        if (m <= iters) std::printf(" %11s%-2d", "it", m);
    std::printf("\n");
    std::vector<double> v((size_t)runs);  // one buffer: the table allocates the same for any T
    for (int m = 0; m < NMETHODS; ++m) {
        std::printf("%-8s", METHODS[m]);
        for (int mk : marks) {
            if (mk > iters) continue;
            for (long r = 0; r < runs; ++r) v[(size_t)r] = res[((size_t)m * runs + r) * iters + mk - 1];
            std::printf(" %13.4g", median(v.data(), v.size()));
        }
        std::printf("\n");
    }
    if (failed) std::fprintf(stderr, "bench camel: some runs failed (see above)\n");
    return failed ? 1 : 0;
}

namespace {

double speed_fn(const double *z, int d) {  // smooth, mildly multimodal, >= 1
    double s = 1.0;
    for (int i = 0; i < d; ++i) {
        double t = z[i] - 0.3 - 0.4 * (double)i / d;
        s += t * t + 0.05 * (1.0 + std::sin(7.0 * z[i] + i));
    }
    return s;
}

// CPU time of this thread: the machine is shared, and wall time would count other processes.
double cpu_ms() {
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

// Median (and mean) ms per iteration in windows of w iterations ending at each n of ns.
void time_bo(int d, bool naive, const int *ns, int nn, double *med, double *mean, double *bestJ, uint64_t seed = 0) {
    gt_bo_settings s;
    dda_alone_settings(&s, d);
    s.seed = 7 + seed;
    if (naive) naive_settings(&s);
    gt_status st;
    gt_bo *bo = gt_bo_create(&s, &st);
    gt_rng r;
    gt_rng_seed(&r, 99 + seed);
    double z[GT_MAX_DIM];
    // Random design first so every size has a realistic spread of points.
    int n = 0, w = 5;
    for (int j = 0; j < nn; ++j) {
        std::vector<double> ms;
        while (n < ns[j]) {
            bool timed = n >= ns[j] - w;
            double t0 = cpu_ms();
            if (n < 3) {
                for (int k = 0; k < d; ++k) z[k] = gt_rng_uniform(&r);
            } else if ((st = gt_bo_suggest(bo, z)) != GT_OK) break;
            if ((st = gt_bo_observe(bo, z, speed_fn(z, d))) != GT_OK) break;
            double t1 = cpu_ms();
            if (timed && n >= 3) ms.push_back(t1 - t0);
            gt_bo_event ev;
            while (gt_bo_next_event(bo, &ev)) {}
            ++n;
        }
        if (st != GT_OK) std::fprintf(stderr, "bench speed: d=%d n=%d: %s (%s)\n", d, n, gt_strerror(st), gt_bo_message(bo));
        med[j] = ms.empty() ? NAN : median(ms.data(), ms.size());
        double sum = 0;
        for (double v : ms) sum += v;
        mean[j] = ms.empty() ? NAN : sum / ms.size();
        double zb[GT_MAX_DIM];
        if (gt_bo_best(bo, zb, &bestJ[j]) != GT_OK) bestJ[j] = NAN;
    }
    gt_bo_destroy(bo);
}

// The batch row: a BO fed n points as in time_bo, then reps rounds of q singles, q pending
// suggestions and one batch of q, each timed on the same state.
void time_batch(int d, int n, int q, int reps, double *single, double *pending, double *batch, double *mind) {
    gt_bo_settings s;
    dda_alone_settings(&s, d);
    s.seed = 7;
    gt_status st;
    gt_bo *bo = gt_bo_create(&s, &st);
    gt_rng r;
    gt_rng_seed(&r, 99);
    std::vector<double> z((size_t)q * d), zp((size_t)q * d);
    for (int i = 0; i < n && st == GT_OK; ++i) {
        if (i < 3) {
            for (int k = 0; k < d; ++k) z[k] = gt_rng_uniform(&r);
        } else if ((st = gt_bo_suggest(bo, z.data())) != GT_OK) break;
        st = gt_bo_observe(bo, z.data(), speed_fn(z.data(), d));
        gt_bo_event ev;
        while (gt_bo_next_event(bo, &ev)) {}
    }
    std::vector<double> ts, tp, tb;
    for (int k = 0; k < reps && st == GT_OK; ++k) {
        double t0 = cpu_ms();
        for (int i = 0; i < q && st == GT_OK; ++i) st = gt_bo_suggest(bo, z.data());
        double t1 = cpu_ms();
        for (int i = 0; i < q && st == GT_OK; ++i) st = gt_bo_suggest_pending(bo, zp.data(), i, zp.data() + (size_t)i * d);
        double t2 = cpu_ms();
        if (st == GT_OK) st = gt_bo_suggest_batch(bo, nullptr, 0, q, z.data());
        double t3 = cpu_ms();
        ts.push_back(t1 - t0);
        tp.push_back(t2 - t1);
        tb.push_back(t3 - t2);
    }
    if (st != GT_OK) std::fprintf(stderr, "bench speed: batch d=%d n=%d: %s (%s)\n", d, n, gt_strerror(st), gt_bo_message(bo));
    *single = ts.empty() ? NAN : median(ts.data(), ts.size());
    *pending = tp.empty() ? NAN : median(tp.data(), tp.size());
    *batch = tb.empty() ? NAN : median(tb.data(), tb.size());
    *mind = INFINITY;  // closest pair of the batch (search coordinates)
    for (int i = 0; i < q; ++i)
        for (int j = 0; j < i; ++j) {
            double s2 = 0;
            for (int k = 0; k < d; ++k) s2 += (z[(size_t)i * d + k] - z[(size_t)j * d + k]) * (z[(size_t)i * d + k] - z[(size_t)j * d + k]);
            *mind = std::min(*mind, std::sqrt(s2));
        }
    gt_bo_destroy(bo);
}

}  // namespace

extern "C" int gt_bench_speed(int argc, char **argv) {
    const char *out = nullptr;
    long maxn = 200;
    int ds[4] = {2, 4, 12, 48}, nd = 4;
    long rseeds = 0, bq = 4;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
        else if (!std::strcmp(argv[i], "--max-n") && i + 1 < argc) {
            if (!bench_parse_long(argv[++i], 10, 200, &maxn)) { std::fprintf(stderr, "bench speed: bad --max-n '%s'\n", argv[i]); return 2; }
        } else if (!std::strcmp(argv[i], "--regret-seeds") && i + 1 < argc) {
            if (!bench_parse_long(argv[++i], 0, 100, &rseeds)) { std::fprintf(stderr, "bench speed: bad --regret-seeds '%s'\n", argv[i]); return 2; }
        } else if (!std::strcmp(argv[i], "--batch-q") && i + 1 < argc) {
            if (!bench_parse_long(argv[++i], 1, GT_MAX_PENDING, &bq)) { std::fprintf(stderr, "bench speed: bad --batch-q '%s' (1..%d)\n", argv[i], GT_MAX_PENDING); return 2; }
        } else if (!std::strcmp(argv[i], "--dims") && i + 1 < argc) {  // e.g. 4,48
            nd = 0;
            for (char *p = argv[++i], *e; *p && nd < 4; p = *e ? e + 1 : e) {
                long v = std::strtol(p, &e, 10);
                if (e == p || v < 1 || v > GT_MAX_DIM || (*e && *e != ',')) { std::fprintf(stderr, "bench speed: bad --dims '%s'\n", argv[i]); return 2; }
                ds[nd++] = (int)v;
            }
        } else {
            std::fprintf(stderr, "bench speed: unknown option '%s' (usage: [--out FILE.csv] [--max-n N] [--dims d1,d2,..] [--regret-seeds K] [--batch-q Q])\n", argv[i]);
            return 2;
        }
    }
    int ns[] = {10, 30, 100, 200}, nn = 0;
    while (nn < 4 && ns[nn] <= maxn) ++nn;
    FILE *f = nullptr;
    if (out && !(f = std::fopen(out, "w"))) { std::fprintf(stderr, "bench speed: cannot write %s: %s\n", out, std::strerror(errno)); return 1; }
    if (f) std::fprintf(f, "d,n,ms_median,ms_mean,naive_ms_median,naive_ms_mean,ratio,best_J,naive_best_J,peak_rss_kb\n");
    std::printf("bench speed: CPU ms per BO iteration (observe + refit + theta*/DDA + suggest), 5 iterations ending at n\n");
    std::printf("%4s %4s %10s %10s %12s %12s %8s %9s %9s %10s\n", "d", "n", "ms_med", "ms_mean", "naive_med", "naive_mean", "ratio", "best_J", "naive_J", "peak_kB");
    for (int di = 0; di < nd; ++di) {
        const int d = ds[di];
        double m[4], a[4], nm[4], na[4], bj[4], nbj[4];
        time_bo(d, false, ns, nn, m, a, bj);
        time_bo(d, true, ns, nn, nm, na, nbj);
        struct rusage ru;
        getrusage(RUSAGE_SELF, &ru);
        for (int j = 0; j < nn; ++j) {
            std::printf("%4d %4d %10.3f %10.3f %12.3f %12.3f %8.1f %9.4f %9.4f %10ld\n", d, ns[j], m[j], a[j], nm[j], na[j], nm[j] / m[j], bj[j], nbj[j], ru.ru_maxrss);
            if (f) std::fprintf(f, "%d,%d,%.4f,%.4f,%.4f,%.4f,%.2f,%.6g,%.6g,%ld\n", d, ns[j], m[j], a[j], nm[j], na[j], nm[j] / m[j], bj[j], nbj[j], ru.ru_maxrss);
        }
        std::fflush(stdout);
    }
    if (f && std::fclose(f)) { std::fprintf(stderr, "bench speed: error writing %s\n", out); return 1; }
    const int bn = maxn < 100 ? (int)maxn : 100;
    std::printf("batch: median CPU ms over 9 rounds on one BO state at n = %d: %ld x gt_bo_suggest, %ld x gt_bo_suggest_pending (earlier points pending), one gt_bo_suggest_batch of %ld\n", bn, bq, bq, bq);
    std::printf("%4s %4s %3s %10s %11s %10s %13s %14s %10s\n", "d", "n", "q", "singles", "pendings", "batch", "batch/single", "batch/pending", "min_dist");
    for (int di = 0; di < nd; ++di) {
        double ts, tp, tb, md;
        time_batch(ds[di], bn, (int)bq, 9, &ts, &tp, &tb, &md);
        std::printf("%4d %4d %3ld %10.3f %11.3f %10.3f %13.3f %14.3f %10.3g\n", ds[di], bn, bq, ts, tp, tb, tb / ts, tb / tp, md);
        std::fflush(stdout);
    }
    if (rseeds > 0) {  // regret check over several seeds: best cost after 100 iterations
        std::printf("regret check: mean best J after 100 iterations over %ld seeds (same starts for both)\n", rseeds);
        std::printf("%4s %10s %10s\n", "d", "default", "naive");
        const int n100[1] = {100};
        for (int di = 0; di < nd; ++di) {
            double sd = 0, sn = 0, m, a, b;
            for (long k = 1; k <= rseeds; ++k) {
                time_bo(ds[di], false, n100, 1, &m, &a, &b, (uint64_t)k);
                sd += b;
                time_bo(ds[di], true, n100, 1, &m, &a, &b, (uint64_t)k);
                sn += b;
            }
            std::printf("%4d %10.4f %10.4f\n", ds[di], sd / rseeds, sn / rseeds);
            std::fflush(stdout);
        }
    }
    return 0;
}
