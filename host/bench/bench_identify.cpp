// The studies' system-ID experiment and `gaintune bench PLANT --identify` (contract in
// bench_experiment.h).
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "bench_experiment.h"
#include "fwi_excite.h"
#include "gaintune/gt_lqr.h"
#include "gaintune/gt_rng.h"
#include "io/rig_log.h"
#include "sim_plant.h"
#include "study_pipeline.h"

int bench_experiment_option(const char *a, const char *v, bench_experiment *x) {
    if (!std::strcmp(a, "--no-quantize")) return x->quantize = 0, 1;
    if (!std::strcmp(a, "--face-value")) return x->face_value = 1, 1;
    const bool valued = !std::strcmp(a, "--experiment") || !std::strcmp(a, "--amplitude") ||
                        !std::strcmp(a, "--signal") || !std::strcmp(a, "--hold");
    if (!valued) return 0;
    if (!v) return -1;
    char *end = nullptr;
    errno = 0;
    if (!std::strcmp(a, "--experiment")) {
        if (!std::strcmp(v, "rig")) x->kind = SIM_RECORD_RIG_EXCITE;
        else if (!std::strcmp(v, "random")) x->kind = SIM_RECORD_RANDOM_INPUT;
        else return -1;
    } else if (!std::strcmp(a, "--signal")) {
        if (!std::strcmp(v, "white")) x->signal = FWI_EXCITE_WHITE;
        else if (!std::strcmp(v, "prbs")) x->signal = FWI_EXCITE_PRBS;
        else return -1;
    } else if (!std::strcmp(a, "--amplitude")) {
        const double d = std::strtod(v, &end);
        if (errno || end == v || *end || !(d > 0) || !std::isfinite(d)) return -1;
        x->amplitude = d;
    } else {
        const long h = std::strtol(v, &end, 10);
        if (errno || end == v || *end || h < 1 || h > 1000) return -1;
        x->hold = (int)h;
    }
    return 2;
}

uint64_t bench_mix(uint64_t seed, uint64_t a, uint64_t b) {
    gt_rng r;
    gt_rng_seed_stream(&r, seed, (a << 20) ^ b);
    return gt_rng_u64(&r);
}

bool bench_parse_long(const char *s, long lo, long hi, long *out) {
    char *end;
    errno = 0;
    long v = std::strtol(s, &end, 10);
    if (errno || end == s || *end || v < lo || v > hi) return false;
    *out = v;
    return true;
}

int bench_run_experiment(const sim_task &task, uint64_t seed, const bench_experiment &x,
                         gt_sysid *id, gt_calib *cal, int *calibratable, double *seconds,
                         std::string *err) {
    char path[] = "/tmp/gaintune-study-log-XXXXXX";
    int fd = mkstemp(path);
    if (fd < 0) { *err = std::string("experiment: mkstemp: ") + std::strerror(errno); return 1; }
    close(fd);
    sim_record_settings rs;
    sim_record_settings_default(&rs);
    rs.seed = seed;
    rs.quantize = x.quantize;
    rs.experiment = x.kind;
    rs.amplitude = x.amplitude;
    rs.signal = x.signal;
    rs.hold_ticks = x.hold;
    char detail[256] = "";
    sim_record_info info;
    gt_status st = sim_record(task.name, path, &rs, &info, detail);
    int rc = 0;
    if (st != GT_OK) {
        *err = std::string("experiment: sim_record: ") + detail;
        rc = 1;
    } else {
        if (seconds) *seconds = info.seconds;
        char e2[RIG_LOG_ERR_MAX + 64];
        int calib = 0;
        if (study_identify_log_calib(path, task.nx, x.quantize && !x.face_value ? RIG_LOG_AUTO : RIG_LOG_FACE_VALUE,
                                     id, cal, &calib, e2, sizeof e2)) {
            *err = std::string("experiment: ") + e2;
            rc = 1;
        }
        if (calibratable) *calibratable = calib;
    }
    unlink(path);
    return rc;
}

namespace {

struct id_row {
    double seconds = NAN, err = NAN, err_max = NAN, eta = NAN;
    long transitions = 0;
    int completes = 0;
};

double median(std::vector<double> v) {
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Median (and *worst) over the entries of [A B] whose truth exceeds 1 % of its largest |entry|
// of |estimate − truth| / |truth|.
double rel_error(int nx, int nu, const double *A, const double *B, const double *At, const double *Bt,
                 double *worst) {
    std::vector<double> est, tru;
    for (int i = 0; i < nx; ++i) {
        for (int j = 0; j < nx; ++j) est.push_back(A[i * nx + j]), tru.push_back(At[i * nx + j]);
        for (int j = 0; j < nu; ++j) est.push_back(B[i * nu + j]), tru.push_back(Bt[i * nu + j]);
    }
    double big = 0;
    for (double v : tru) big = std::fmax(big, std::fabs(v));
    std::vector<double> e;
    for (size_t k = 0; k < tru.size(); ++k)
        if (std::fabs(tru[k]) > 0.01 * big) e.push_back(std::fabs(est[k] - tru[k]) / std::fabs(tru[k]));
    *worst = e.empty() ? NAN : *std::max_element(e.begin(), e.end());
    return median(e);
}

// Run r of the study's seed S: its plant, experiment and evaluation seed (bench_study.cpp).
int identify_run(const sim_task &task, uint64_t S, long r, const bench_experiment &x, id_row *row,
                 std::string *err) {
    sim_plant_settings ps;
    sim_plant_settings_default(&ps);
    ps.seed = bench_mix(S, (uint64_t)r, 3);
    sim_plant *p = nullptr;
    if (sim_task_make_plant(&task, &ps, &p) != GT_OK) { *err = "plant create failed"; return 1; }
    const uint64_t eval_seed = bench_mix(S, (uint64_t)r, 1u << 19);
    double Knom[SIM_MAX_NX * SIM_MAX_NU], At[SIM_MAX_NX * SIM_MAX_NX], Bt[SIM_MAX_NX * SIM_MAX_NU];
    char detail[256] = "";
    gt_sysid id;
    gt_sysid_post post;
    sim_episode_result nom, res;
    int rc = 1;
    if (sim_task_nominal_lqr(&task, p, Knom, detail) != GT_OK) *err = std::string("nominal LQR: ") + detail;
    else if (sim_task_linearize(&task, p, At, Bt) != GT_OK) *err = "linearize failed";
    else if (sim_task_rollout(&task, p, Knom, eval_seed, &nom) != GT_OK || nom.steps < task.horizon)
        *err = "the nominal LQR does not complete the task";
    else if (gt_sysid_init(&id, task.nx, task.nu, nullptr) != GT_OK) *err = "sysid init";
    else if (bench_run_experiment(task, bench_mix(S, (uint64_t)r, 2), x, &id, nullptr, nullptr, &row->seconds, err)) {
    } else if (gt_sysid_posterior(&id, &post) != GT_OK) *err = std::string("sysid: ") + post.message;
    else {
        double A[SIM_MAX_NX * SIM_MAX_NX], B[SIM_MAX_NX * SIM_MAX_NU], Km[SIM_MAX_NX * SIM_MAX_NU];
        gt_sysid_map(&post, A, B);
        row->transitions = post.transitions;
        row->err = rel_error(task.nx, task.nu, A, B, At, Bt, &row->err_max);
        if (gt_dlqr(task.nx, task.nu, A, B, task.Q, task.R, Km, nullptr, nullptr) == GT_OK &&
            sim_task_rollout(&task, p, Km, eval_seed, &res) == GT_OK && res.steps >= task.horizon) {
            row->completes = 1;
            row->eta = (res.cost - nom.cost) / nom.cost;
        }
        rc = 0;
    }
    sim_plant_destroy(p);
    return rc;
}

}  // namespace

int bench_identify(const char *plant, long runs, long seed, const bench_experiment &x, const char *out) {
    sim_task task;
    if (sim_task_get(plant, &task) != GT_OK) return 2;
    std::vector<id_row> rows((size_t)runs);
    int failed = 0;
    for (long r = 0; r < runs; ++r) {
        std::string err;
        if (identify_run(task, (uint64_t)seed, r, x, &rows[(size_t)r], &err)) {
            std::fprintf(stderr, "bench %s --identify: run %ld: %s\n", plant, r, err.c_str());
            failed = 1;
        }
    }
    if (out) {
        FILE *f = std::fopen(out, "w");
        if (!f) { std::fprintf(stderr, "bench %s: cannot write %s: %s\n", plant, out, std::strerror(errno)); return 1; }
        std::fprintf(f, "run,seconds,transitions,map_lqr_completes,median_rel_error,map_lqr_eta,max_rel_error\n");
        for (long r = 0; r < runs; ++r) {
            const id_row &w = rows[(size_t)r];
            std::fprintf(f, "%ld,%.4f,%ld,%d,%.6g,%.6g,%.6g\n", r, w.seconds, w.transitions, w.completes, w.err, w.eta, w.err_max);
        }
        if (std::fclose(f)) { std::fprintf(stderr, "bench %s: write error on %s\n", plant, out); return 1; }
    }
    std::vector<double> errs, worst, etas;
    int done = 0;
    double smax = 0;
    for (const id_row &w : rows) {
        if (std::isfinite(w.err)) errs.push_back(w.err), worst.push_back(w.err_max);
        if (w.completes) etas.push_back(w.eta);
        done += w.completes;
        if (std::isfinite(w.seconds)) smax = std::fmax(smax, w.seconds);
    }
    std::printf("%s --identify over %ld runs (seed %ld, %s experiment, %s): data <= %.3f s per run\n",
                plant, runs, seed, x.kind == SIM_RECORD_RIG_EXCITE ? "the rig's" : "the random-input",
                !x.quantize ? "true states" : x.face_value ? "rig sensors at face value" : "rig sensors", smax);
    std::printf("  MAP LQR completes the task: %d / %ld; its median eta when it does: %+.4f\n", done, runs, median(etas));
    std::printf("  median relative error of A, B (entries > 1 %% of the largest): %.2f %%; its worst entry: %.1f %% (median over runs)\n",
                100 * median(errs), 100 * median(worst));
    return failed;
}
