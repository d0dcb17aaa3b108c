// The reports of `gaintune bench PLANT` (bench_study.h): CSV rows, stats, the η tables.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <algorithm>

#include "bench_study.h"

namespace study {

const char *eval_status_name(int status) {
    switch (status) {
    case EVAL_OK: return "ok";
    case EVAL_ABORTED: return "aborted";
    case EVAL_BUDGET: return "budget";
    case EVAL_REJECTED: return "rejected";
    }
    return "?";
}

bool eval_is_hard(int status, double J, double J_lqr) {
    const bool ran = status == EVAL_OK || status == EVAL_ABORTED || status == EVAL_BUDGET;
    return ran && hard_episode(status == EVAL_OK, J, J_lqr);
}

double quantile(std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    if (v.empty()) return NAN;
    double pos = q * (double)(v.size() - 1);
    size_t i = (size_t)pos;
    double f = pos - (double)i;
    return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

// Rows method,run,iter,value of the runs that completed.
int write_values(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok, const char *cmd) {
    const long nm = (long)o.methods.size(), T = o.iters;
    const size_t rowlen = row_len(T);
    FILE *f = std::fopen(o.out, "w");
    if (!f) { std::fprintf(stderr, "bench %s: cannot write %s: %s\n", cmd, o.out, std::strerror(errno)); return 1; }
    std::fprintf(f, "method,run,iter,value\n");
    for (long mi = 0; mi < nm; ++mi)
        for (long r = 0; r < o.runs; ++r) {
            size_t t = (size_t)(mi * o.runs + r);
            if (!ok[t]) continue;
            for (long i = 0; i < T; ++i)
                std::fprintf(f, "%s,%ld,%ld,%.10g\n", o.methods[(size_t)mi].label.c_str(), r, i + 1, res[t * rowlen + (size_t)i]);
        }
    if (std::fclose(f)) { std::fprintf(stderr, "bench %s: write error on %s\n", cmd, o.out); return 1; }
    return 0;
}

// Rows method,run,iter,value of one EVAL_ field of every completed run into path.
int write_eval_field(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok, const char *cmd,
                     const char *path, int field) {
    const long nm = (long)o.methods.size(), T = o.iters;
    const size_t rowlen = row_len(T);
    FILE *f = std::fopen(path, "w");
    if (!f) { std::fprintf(stderr, "bench %s: cannot write %s: %s\n", cmd, path, std::strerror(errno)); return 1; }
    std::fprintf(f, "method,run,iter,value\n");
    for (long mi = 0; mi < nm; ++mi)
        for (long r = 0; r < o.runs; ++r) {
            size_t t = (size_t)(mi * o.runs + r);
            if (!ok[t]) continue;
            const double *e = &res[t * rowlen + (size_t)T + NSTAT];
            for (long i = 0; i < T; ++i, e += EVAL_FIELDS)
                std::fprintf(f, "%s,%ld,%ld,%.10g\n", o.methods[(size_t)mi].label.c_str(), r, i + 1, e[field]);
        }
    if (std::fclose(f)) { std::fprintf(stderr, "bench %s: write error on %s\n", cmd, path); return 1; }
    return 0;
}

int write_evaluated(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok, const char *cmd) {
    return write_eval_field(o, res, ok, cmd, o.evaluated, EVAL_EVALUATED);
}

int write_confirmed(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok, const char *cmd) {
    return write_eval_field(o, res, ok, cmd, o.confirmed, EVAL_CONFIRMED);
}

// One row per (method, run): rollouts, rejections, aborts, DDA events, dimension, wall time.
int write_stats(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok, const char *cmd) {
    const long nm = (long)o.methods.size(), T = o.iters;
    const size_t rowlen = row_len(T);
    FILE *f = std::fopen(o.stats, "w");
    if (!f) { std::fprintf(stderr, "bench %s: cannot write %s: %s\n", cmd, o.stats, std::strerror(errno)); return 1; }
    std::fprintf(f, "method,run,ok,evaluations,rollouts,aborted,rejected_precheck,rejected_infeasible,rejected_invalid,dda_events,dim,kd_accepted,seconds,posterior_scale,grow_events,precheck_would_complete,wall_s_20,wall_s_40,wall_s_last,shrink_events,hard\n");
    for (long mi = 0; mi < nm; ++mi)
        for (long r = 0; r < o.runs; ++r) {
            size_t t = (size_t)(mi * o.runs + r);
            const double *s = &res[t * rowlen + (size_t)T];
            std::fprintf(f, "%s,%ld,%d,%g,%g,%g,%g,%g,%g,%g,%g,%g,%.3f,%.4g,%g,%g,%.4g,%.4g,%.4g,%g,%g\n", o.methods[(size_t)mi].label.c_str(), r, ok[t],
                         s[7], s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[9], s[8], s[10], s[11], s[12],
                         s[STAT_WALL20], s[STAT_WALL40], s[STAT_WALL_LAST], s[STAT_SHRINK], s[STAT_HARD]);
        }
    std::fclose(f);
    return 0;
}

int write_evals(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok, const char *cmd) {
    const long nm = (long)o.methods.size(), T = o.iters;
    const size_t rowlen = row_len(T);
    FILE *f = std::fopen(o.evals, "w");
    if (!f) { std::fprintf(stderr, "bench %s: cannot write %s: %s\n", cmd, o.evals, std::strerror(errno)); return 1; }
    std::fprintf(f, "method,run,iter,status,J,J_lqr,p_unstable,p_hard,steps\n");
    for (long mi = 0; mi < nm; ++mi)
        for (long r = 0; r < o.runs; ++r) {
            size_t t = (size_t)(mi * o.runs + r);
            if (!ok[t]) continue;
            const double *s = &res[t * rowlen + (size_t)T], *e = s + NSTAT;
            for (long i = 0; i < T; ++i, e += EVAL_FIELDS)
                if (std::isfinite(e[0]))
                    std::fprintf(f, "%s,%ld,%ld,%s,%.10g,%.10g,%.4g,%.4g,%g\n", o.methods[(size_t)mi].label.c_str(), r, i + 1,
                                 eval_status_name((int)e[0]), e[1], s[STAT_JLQR], e[2], e[3], e[4]);
        }
    if (std::fclose(f)) { std::fprintf(stderr, "bench %s: write error on %s\n", cmd, o.evals); return 1; }
    return 0;
}

// The median η [25 %, 75 %] table at a few iterations, rollouts / rejections per run, then the
// hard episodes per method: mean per run, runs with at least one, the most in one run.
void print_summary(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok) {
    const long nm = (long)o.methods.size(), T = o.iters;
    const size_t rowlen = row_len(T);
    std::vector<long> its;
    for (long i : {1L, 5L, 10L, 20L, 30L, 50L})
        if (i <= T) its.push_back(i);
    std::printf("%s: median eta [25%%, 75%%] over %ld runs (seed %ld)\n", o.plant.c_str(), o.runs, o.seed);
    std::printf("%-14s", "method");
    for (long i : its) std::printf("  it%-24ld", i);
    std::printf("  roll/rej\n");
    for (long mi = 0; mi < nm; ++mi) {
        std::printf("%-14s", o.methods[(size_t)mi].label.c_str());
        double rolls = 0, rej = 0;
        int n = 0;
        for (long i : its) {
            std::vector<double> v;
            for (long r = 0; r < o.runs; ++r) {
                size_t t = (size_t)(mi * o.runs + r);
                if (ok[t]) v.push_back(res[t * rowlen + (size_t)(i - 1)]);
            }
            char cell[64];
            std::snprintf(cell, sizeof cell, "%+.4f [%+.3f,%+.3f]", quantile(v, .5), quantile(v, .25), quantile(v, .75));
            std::printf("  %-26s", cell);
        }
        for (long r = 0; r < o.runs; ++r) {
            size_t t = (size_t)(mi * o.runs + r);
            if (!ok[t]) continue;
            rolls += res[t * rowlen + (size_t)T];
            rej += res[t * rowlen + (size_t)T + 2];
            ++n;
        }
        std::printf("  %.1f/%.1f\n", n ? rolls / n : 0, n ? rej / n : 0);
    }
    std::printf("hard episodes (aborted, stopped by a budget, or J > %g J_LQR) per run\n", GT_TUNER_HARD_COST_FACTOR);
    std::printf("%-14s %10s %10s %8s %6s\n", "method", "mean", "runs>=1", "max", "runs");
    for (long mi = 0; mi < nm; ++mi) {
        double sum = 0, mx = 0;
        long n = 0, any = 0;
        for (long r = 0; r < o.runs; ++r) {
            size_t t = (size_t)(mi * o.runs + r);
            if (!ok[t]) continue;
            const double h = res[t * rowlen + (size_t)T + STAT_HARD];
            sum += h, mx = std::fmax(mx, h), any += h >= 1, ++n;
        }
        std::printf("%-14s %10.3f %10ld %8g %6ld\n", o.methods[(size_t)mi].label.c_str(), n ? sum / (double)n : 0.0, any, mx, n);
    }
}

// --batch: per method, median η at 20 and 40 evaluations sequential against batched (same
// runs), and the median over runs of the wall-clock ratio batched / sequential.
void print_batch_summary(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok) {
    const long nm = (long)o.methods.size() / 2, T = o.iters;
    const size_t rowlen = row_len(T);
    std::printf("batch q=%ld against sequential, same seeds: median eta, and median wall-clock ratio batched/sequential (episode = ticks x dt + %.3g s)\n", o.batch, o.overhead);
    std::printf("%-14s %9s %9s %9s %9s %9s %9s %12s %12s\n", "method", "seq@20", "batch@20", "d@20", "seq@40", "batch@40", "d@40", "wall@20", "wall@last");
    for (long mi = 0; mi < nm; ++mi) {
        std::vector<double> e[2][2], w20, wT;
        for (long r = 0; r < o.runs; ++r) {
            size_t ts = (size_t)(mi * o.runs + r), tb = (size_t)((mi + nm) * o.runs + r);
            if (!ok[ts] || !ok[tb]) continue;
            for (int b = 0; b < 2; ++b)
                for (int j = 0; j < 2; ++j) {
                    long it = j ? 40 : 20;
                    if (it <= T) e[b][j].push_back(res[(b ? tb : ts) * rowlen + (size_t)(it - 1)]);
                }
            if (T >= 20) w20.push_back(res[tb * rowlen + (size_t)T + STAT_WALL20] / res[ts * rowlen + (size_t)T + STAT_WALL20]);
            wT.push_back(res[tb * rowlen + (size_t)T + STAT_WALL_LAST] / res[ts * rowlen + (size_t)T + STAT_WALL_LAST]);
        }
        double s20 = quantile(e[0][0], .5), b20 = quantile(e[1][0], .5), s40 = quantile(e[0][1], .5), b40 = quantile(e[1][1], .5);
        std::printf("%-14s %+9.4f %+9.4f %+9.4f %+9.4f %+9.4f %+9.4f %12.3f %12.3f\n", o.methods[(size_t)mi].label.c_str(), s20, b20,
                    b20 - s20, s40, b40, b40 - s40, quantile(w20, .5), quantile(wT, .5));
    }
}

void print_fraction_summary(const Opts &o, const std::vector<double> &res, const std::vector<int> &ok) {
    const long nm = (long)o.methods.size(), T = o.iters;
    const size_t rowlen = row_len(T);
    std::vector<long> its;
    for (long i : {10L, 20L, 30L})
        if (i <= T) its.push_back(i);
    std::printf("%s: median fraction of the attainable improvement eta_t / eta_star [25%%, 75%%], eta_star = %.4f, eta_t over %ld evaluation episode%s\n",
                o.plant.c_str(), o.eta_star, o.eval_episodes, o.eval_episodes == 1 ? "" : "s");
    const int w = o.evaluated || o.confirmed ? 20 : 14;  // room for "METHOD/evaluated"
    std::printf("%-*s", w, "method");
    for (long i : its) std::printf("  frac%-22ld", i);
    std::printf("  runs\n");
    // Row kind 0: the best-so-far gain (the values); 1: the best gain evaluated (--evaluated);
    // 2: gaintuned's confirmed best (--confirmed).
    static const char *const suffix[] = {"", "/evaluated", "/confirmed"};
    static const int field[] = {-1, EVAL_EVALUATED, EVAL_CONFIRMED};
    for (long mi = 0; mi < nm; ++mi)
        for (int kind = 0; kind < 3; ++kind) {
            if ((kind == 1 && !o.evaluated) || (kind == 2 && !o.confirmed)) continue;
            const std::string label = o.methods[(size_t)mi].label + suffix[kind];
            std::printf("%-*s", w, label.c_str());
            long n = 0;
            for (long i : its) {
                std::vector<double> v;
                for (long r = 0; r < o.runs; ++r) {
                    size_t t = (size_t)(mi * o.runs + r);
                    const double *row = &res[t * rowlen];
                    const double eta = kind ? row[(size_t)T + NSTAT + (size_t)(i - 1) * EVAL_FIELDS + (size_t)field[kind]] : row[i - 1];
                    if (ok[t]) v.push_back(eta / o.eta_star);
                }
                n = (long)v.size();
                char cell[64];
                std::snprintf(cell, sizeof cell, "%+.3f [%+.3f,%+.3f]", quantile(v, .5), quantile(v, .25), quantile(v, .75));
                std::printf("  %-26s", cell);
            }
            std::printf("  %ld\n", n);
        }
}

}  // namespace study
