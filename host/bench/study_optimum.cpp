// The attainable optimum by direct search with common random numbers (contract in study_optimum.h).
#include "study_optimum.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "gaintune/gt_rng.h"

namespace {

uint64_t set_seed(uint64_t seed, uint64_t set, uint64_t j) {
    gt_rng r;
    gt_rng_seed_stream(&r, seed, (set << 32) | j);
    return gt_rng_u64(&r);
}

struct problem {
    const study_optimum_settings *s;
    int n;
    const double *K0;
    std::vector<double> scale;
    study_cost_fn cost;
    void *user;
    long episodes = 0;

    void gain(const double *z, double *K) const {
        for (int i = 0; i < n; ++i) K[i] = K0[i] + scale[(size_t)i] * z[i];
    }
    // Mean cost of z on seeds [0, count) of set `set`; the per-seed costs into per (may be NULL).
    double score(const double *z, uint64_t set, int count, double *per) {
        double K[STUDY_OPTIMUM_MAX_N], sum = 0;
        gain(z, K);
        for (int j = 0; j < count; ++j) {
            const double c = cost(user, K, set_seed(s->seed, set, (uint64_t)j));
            if (per) per[j] = c;
            sum += c;
        }
        episodes += count;
        return sum / count;
    }
};

// Nelder–Mead from z0 on the search set until `cands` candidates are scored; best into zb.
double nelder_mead(problem &p, const double *z0, long cands, double *zb) {
    const int n = p.n, N = p.s->seeds_search;
    std::vector<std::vector<double>> x((size_t)n + 1, std::vector<double>((size_t)n));
    std::vector<double> f((size_t)n + 1), xo((size_t)n), xr((size_t)n), xe((size_t)n), xc((size_t)n);
    double fbest = INFINITY;
    std::vector<double> best(z0, z0 + n);
    long used = 0;
    auto eval = [&](const std::vector<double> &z) {
        ++used;
        const double v = p.score(z.data(), 1, N, nullptr);
        if (v < fbest) fbest = v, best = z;
        return v;
    };
    auto init = [&](const std::vector<double> &c) {
        for (int k = 0; k <= n && used < cands; ++k) {
            x[(size_t)k] = c;
            if (k > 0) x[(size_t)k][(size_t)k - 1] += p.s->step;
            f[(size_t)k] = eval(x[(size_t)k]);
        }
    };
    init(best);
    std::vector<int> idx((size_t)n + 1);
    while (used + 2 <= cands) {
        for (int k = 0; k <= n; ++k) idx[(size_t)k] = k;
        std::sort(idx.begin(), idx.end(), [&](int a, int b) { return f[(size_t)a] < f[(size_t)b]; });
        const int lo = idx[0], hi = idx[(size_t)n], nh = idx[(size_t)n - 1];
        double size = 0;
        for (int k = 0; k <= n; ++k)
            for (int i = 0; i < n; ++i) size = std::fmax(size, std::fabs(x[(size_t)k][(size_t)i] - x[(size_t)lo][(size_t)i]));
        if (size < 1e-4 && f[(size_t)hi] - f[(size_t)lo] <= 1e-9 * std::fabs(f[(size_t)lo])) {
            if (used + n + 1 > cands) break;
            init(best);  // collapsed: restart around the best point
            continue;
        }
        for (int i = 0; i < n; ++i) {
            double c = 0;
            for (int k = 0; k <= n; ++k)
                if (k != hi) c += x[(size_t)k][(size_t)i];
            xo[(size_t)i] = c / n;
        }
        for (int i = 0; i < n; ++i) xr[(size_t)i] = xo[(size_t)i] + (xo[(size_t)i] - x[(size_t)hi][(size_t)i]);
        const double fr = eval(xr);
        if (fr < f[(size_t)lo]) {
            for (int i = 0; i < n; ++i) xe[(size_t)i] = xo[(size_t)i] + 2 * (xo[(size_t)i] - x[(size_t)hi][(size_t)i]);
            const double fe = eval(xe);
            if (fe < fr) x[(size_t)hi] = xe, f[(size_t)hi] = fe;
            else x[(size_t)hi] = xr, f[(size_t)hi] = fr;
            continue;
        }
        if (fr < f[(size_t)nh]) {
            x[(size_t)hi] = xr, f[(size_t)hi] = fr;
            continue;
        }
        const bool outside = fr < f[(size_t)hi];
        const std::vector<double> &toward = outside ? xr : x[(size_t)hi];
        for (int i = 0; i < n; ++i) xc[(size_t)i] = xo[(size_t)i] + 0.5 * (toward[(size_t)i] - xo[(size_t)i]);
        const double fc = eval(xc);
        if (fc < (outside ? fr : f[(size_t)hi])) {
            x[(size_t)hi] = xc, f[(size_t)hi] = fc;
            continue;
        }
        if (used + n > cands) break;
        for (int k = 0; k <= n; ++k) {  // shrink toward the best vertex
            if (k == lo) continue;
            for (int i = 0; i < n; ++i) x[(size_t)k][(size_t)i] = x[(size_t)lo][(size_t)i] + 0.5 * (x[(size_t)k][(size_t)i] - x[(size_t)lo][(size_t)i]);
            f[(size_t)k] = eval(x[(size_t)k]);
        }
    }
    std::copy(best.begin(), best.end(), zb);
    return fbest;
}

void start_point(const study_optimum_settings *s, int n, int start, double *z) {
    gt_rng r;
    gt_rng_seed_stream(&r, s->seed, (4ULL << 32) | (uint64_t)start);
    for (int i = 0; i < n; ++i) z[i] = start == 0 ? 0.0 : s->spread * (2 * gt_rng_uniform(&r) - 1);
}

// One record per start: [start, f, episodes, z...].
bool write_all(int fd, const double *v, size_t count) {
    const char *b = reinterpret_cast<const char *>(v);
    size_t left = count * sizeof(double);
    while (left) {
        ssize_t w = write(fd, b, left);
        if (w <= 0) return false;
        b += w;
        left -= (size_t)w;
    }
    return true;
}

void fail(char *err, size_t cap, const char *msg) {
    if (err && cap) std::snprintf(err, cap, "%s", msg);
}

}  // namespace

extern "C" {

void study_optimum_settings_default(study_optimum_settings *s) {
    s->budget = STUDY_OPTIMUM_BUDGET;
    s->starts = 6;
    s->spread = 0.5;
    s->step = 0.1;
    s->seeds_search = 16;
    s->seeds_select = 48;
    s->seeds_check = 64;
    s->seed = 1;
    s->jobs = 1;
}

int study_optimum_settings_validate(const study_optimum_settings *s, char *err, size_t cap) {
    char m[256];
    if (!s) return fail(err, cap, "optimum: no settings"), -1;
    if (s->starts < 1 || s->starts > 64) return fail(err, cap, "optimum: starts must be in [1, 64]"), -1;
    if (!(s->spread > 0 && s->spread <= 1) || !(s->step > 0 && s->step <= 1))
        return fail(err, cap, "optimum: spread and step must be in (0, 1]"), -1;
    if (s->seeds_search < 2 || s->seeds_select < 2 || s->seeds_check < 2)
        return fail(err, cap, "optimum: every seed count must be at least 2"), -1;
    if (s->jobs < 1 || s->jobs > 256) return fail(err, cap, "optimum: jobs must be in [1, 256]"), -1;
    const long fixed = (long)(s->starts + 1) * s->seeds_select + 2L * s->seeds_check;
    const long min_search = (long)s->starts * s->seeds_search * 8;  // ≥ 8 candidates a start
    if (s->budget < fixed + min_search) {
        std::snprintf(m, sizeof m, "optimum: budget %ld is below the %ld episodes its stages need (%ld for selection and check, %ld for 8 candidates per start)",
                      s->budget, fixed + min_search, fixed, min_search);
        return fail(err, cap, m), -1;
    }
    return 0;
}

int study_optimum_search(const study_optimum_settings *s, int n, const double *K0,
                         study_cost_fn cost, void *user, study_optimum_result *out, char *err,
                         size_t cap) {
    if (!s || !K0 || !cost || !out) return fail(err, cap, "optimum: null argument"), -1;
    if (n < 1 || n > STUDY_OPTIMUM_MAX_N) return fail(err, cap, "optimum: gain size out of range"), -1;
    if (study_optimum_settings_validate(s, err, cap)) return -1;
    double kmax = 0;
    for (int i = 0; i < n; ++i) {
        if (!std::isfinite(K0[i])) return fail(err, cap, "optimum: K0 has a non-finite entry"), -1;
        kmax = std::fmax(kmax, std::fabs(K0[i]));
    }
    if (!(kmax > 0)) return fail(err, cap, "optimum: K0 is zero (no scale for the search)"), -1;
    problem p;
    p.s = s, p.n = n, p.K0 = K0, p.cost = cost, p.user = user;
    for (int i = 0; i < n; ++i) p.scale.push_back(std::fmax(std::fabs(K0[i]), 1e-3 * kmax));
    const long fixed = (long)(s->starts + 1) * s->seeds_select + 2L * s->seeds_check;
    const long cands = (s->budget - fixed) / s->starts / s->seeds_search;
    const size_t rec = 3 + (size_t)n;
    std::vector<double> res((size_t)s->starts * rec, NAN);
    auto run_start = [&](int k, double *r) {
        double z0[STUDY_OPTIMUM_MAX_N];
        start_point(s, n, k, z0);
        const long e0 = p.episodes;
        r[0] = k;
        r[1] = nelder_mead(p, z0, cands, r + 3);
        r[2] = (double)(p.episodes - e0);
    };
    const int jobs = std::min(s->jobs, s->starts);
    if (jobs <= 1) {
        for (int k = 0; k < s->starts; ++k) run_start(k, &res[(size_t)k * rec]);
    } else {
        std::vector<pid_t> pids;
        std::vector<int> fds;
        bool bad = false;
        for (int c = 0; c < jobs && !bad; ++c) {
            char path[] = "/tmp/gaintune-optimum-XXXXXX";
            int fd = mkstemp(path);
            if (fd < 0) { bad = true; break; }
            unlink(path);
            std::fflush(nullptr);
            pid_t pid = fork();
            if (pid < 0) { close(fd); bad = true; break; }
            if (pid == 0) {
                std::vector<double> r(rec);
                for (int k = c; k < s->starts; k += jobs) {
                    run_start(k, r.data());
                    if (!write_all(fd, r.data(), rec)) _exit(3);
                }
                _exit(0);
            }
            pids.push_back(pid);
            fds.push_back(fd);
        }
        for (size_t c = 0; c < pids.size(); ++c) {
            int wst;
            waitpid(pids[c], &wst, 0);
            if (!WIFEXITED(wst) || WEXITSTATUS(wst) != 0) bad = true;
            lseek(fds[c], 0, SEEK_SET);
            std::vector<double> r(rec);
            for (;;) {
                size_t got = 0, need = rec * sizeof(double);
                char *b = reinterpret_cast<char *>(r.data());
                while (got < need) {
                    ssize_t g = read(fds[c], b + got, need - got);
                    if (g <= 0) break;
                    got += (size_t)g;
                }
                if (got < need) break;
                const int k = (int)r[0];
                if (k < 0 || k >= s->starts) { bad = true; break; }
                std::copy(r.begin(), r.end(), res.begin() + (long)((size_t)k * rec));
            }
            close(fds[c]);
        }
        if (bad) return fail(err, cap, "optimum: a search process failed (fork, temp file or write)"), -1;
        for (int k = 0; k < s->starts; ++k) {
            if (!std::isfinite(res[(size_t)k * rec + 2])) return fail(err, cap, "optimum: a start returned no result"), -1;
            p.episodes += (long)res[(size_t)k * rec + 2];
        }
    }
    // Selection on a fresh set: every start's best and K0 itself.
    const std::vector<double> zero((size_t)n, 0.0);
    int chosen = -1;
    double f_sel = p.score(zero.data(), 2, s->seeds_select, nullptr);
    for (int k = 0; k < s->starts; ++k) {
        const double f = p.score(&res[(size_t)k * rec + 3], 2, s->seeds_select, nullptr);
        if (f < f_sel) f_sel = f, chosen = k;
    }
    const double *zs = chosen < 0 ? zero.data() : &res[(size_t)chosen * rec + 3];
    // Check on fresh seeds, K_star and K0 paired.
    const int M = s->seeds_check;
    std::vector<double> a((size_t)M), b((size_t)M);
    const double Js = p.score(zs, 3, M, a.data()), J0 = p.score(zero.data(), 3, M, b.data());
    double va = 0, vb = 0, vd = 0;
    for (int j = 0; j < M; ++j) {
        va += (a[(size_t)j] - Js) * (a[(size_t)j] - Js);
        vb += (b[(size_t)j] - J0) * (b[(size_t)j] - J0);
        const double d = (a[(size_t)j] - b[(size_t)j]) - (Js - J0);
        vd += d * d;
    }
    std::memset(out, 0, sizeof *out);
    p.gain(zs, out->K);
    out->J_star = Js;
    out->J_0 = J0;
    out->J_star_se = std::sqrt(va / (M - 1) / M);
    out->J_0_se = std::sqrt(vb / (M - 1) / M);
    out->eta = (Js - J0) / J0;
    out->eta_se = std::sqrt(vd / (M - 1) / M) / J0;
    out->J_search = chosen < 0 ? NAN : res[(size_t)chosen * rec + 1];
    out->chosen_start = chosen;
    out->episodes = p.episodes;
    return 0;
}

}  // extern "C"
