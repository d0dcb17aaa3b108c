// `gaintune bench optimum PLANT --seed S [--budget N] [--starts N] [--seeds N] [-j J]`: the
// attainable optimum of a study's task — the best linear gain found by direct search with common
// random numbers (study_optimum.h) from the nominal LQR, against that LQR on the same fresh
// seeds. The episode is the studies' (bench_study.cpp): the task's x0, horizon and limits, the
// plant with its nominal process noise seeded per episode, the rig's sensors and estimator
// (sim_task_rollout), and an aborted episode scored as the studies score a re-run:
// max(J + (H − s)·x_sᵀ Q x_s, 2·J_LQR), with J_LQR the nominal LQR's cost on the first search seed.
// Prints `J_star=… J_star_se=… J_lqr=… J_lqr_se=… eta_star=… eta_star_se=… K_star=k1,k2,…
// episodes=N` on stdout (the standard errors over the check seeds; eta_star_se of the paired
// differences) and each stage's figures on stderr.
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "sim_plant.h"
#include "sim_task.h"
#include "study_optimum.h"
#include "bench_experiment.h"

namespace {

struct episode_ctx {
    sim_task task;
    sim_plant *p = nullptr;
    double floor = 0;  // 2·J_LQR
};

double episode_cost(void *user, const double *K, uint64_t seed) {
    episode_ctx *c = static_cast<episode_ctx *>(user);
    const sim_task &t = c->task;
    sim_episode_result r;
    if (sim_task_rollout(&t, c->p, K, seed, &r) != GT_OK || r.steps < 1) return 2 * c->floor;
    if (r.steps >= t.horizon) return r.cost;
    double l = 0;
    for (int a = 0; a < t.nx; ++a)
        for (int b = 0; b < t.nx; ++b) l += r.x_final[a] * t.Q[a * t.nx + b] * r.x_final[b];
    const double J = r.cost + (double)(t.horizon - r.steps) * l;
    return std::isfinite(J) ? std::fmax(J, c->floor) : 2 * c->floor;
}

}  // namespace

extern "C" int gt_bench_optimum(int argc, char **argv) {
    const char *usage = "usage: gaintune bench optimum PLANT [--seed S] [--budget EPISODES] [--starts N] [--seeds N] [-j J]";
    if (argc < 2 || argv[1][0] == '-') {
        std::fprintf(stderr, "%s\n", usage);
        return 2;
    }
    episode_ctx c;
    if (sim_task_get(argv[1], &c.task) != GT_OK) {
        std::fprintf(stderr, "bench optimum: unknown plant '%s' (disk, furuta, cartpole, quadcopter, disk-real, furuta-real, disk-real-spi, furuta-real-spi)\n", argv[1]);
        return 2;
    }
    study_optimum_settings s;
    study_optimum_settings_default(&s);
    for (int i = 2; i < argc; ++i) {
        const char *a = argv[i];
        long v;
        const bool has = i + 1 < argc;
        if (!std::strcmp(a, "--seed") && has && bench_parse_long(argv[i + 1], 0, 0x7fffffffL, &v)) s.seed = (uint64_t)v;
        else if (!std::strcmp(a, "--budget") && has && bench_parse_long(argv[i + 1], 1, 100000000L, &v)) s.budget = v;
        else if (!std::strcmp(a, "--starts") && has && bench_parse_long(argv[i + 1], 1, 64, &v)) s.starts = (int)v;
        else if (!std::strcmp(a, "--seeds") && has && bench_parse_long(argv[i + 1], 2, 100000, &v)) s.seeds_search = (int)v;
        else if (!std::strcmp(a, "-j") && has && bench_parse_long(argv[i + 1], 1, 256, &v)) s.jobs = (int)v;
        else {
            std::fprintf(stderr, "bench optimum: unknown option or bad value at '%s'\n%s\n", a, usage);
            return 2;
        }
        ++i;
    }
    char err[256];
    if (study_optimum_settings_validate(&s, err, sizeof err)) {
        std::fprintf(stderr, "bench %s\n", err);
        return 2;
    }
    if (sim_task_make_plant(&c.task, nullptr, &c.p) != GT_OK) {
        std::fprintf(stderr, "bench optimum: cannot create the plant %s\n", argv[1]);
        return 1;
    }
    double K0[SIM_MAX_NX * SIM_MAX_NU];
    char detail[256] = "";
    if (sim_task_nominal_lqr(&c.task, c.p, K0, detail) != GT_OK) {
        std::fprintf(stderr, "bench optimum: nominal LQR: %s\n", detail);
        sim_plant_destroy(c.p);
        return 1;
    }
    // The floor of the abort score: the studies' 2·J_LQR, from one episode of K0.
    c.floor = 1e300;
    sim_episode_result r0;
    if (sim_task_rollout(&c.task, c.p, K0, 0, &r0) != GT_OK || r0.steps < c.task.horizon) {
        std::fprintf(stderr, "bench optimum: the nominal LQR does not complete the %s task\n", argv[1]);
        sim_plant_destroy(c.p);
        return 1;
    }
    c.floor = 2 * r0.cost;
    const auto t0 = std::chrono::steady_clock::now();
    study_optimum_result res;
    const int n = c.task.nx * c.task.nu;
    const int rc = study_optimum_search(&s, n, K0, episode_cost, &c, &res, err, sizeof err);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    sim_plant_destroy(c.p);
    if (rc) {
        std::fprintf(stderr, "bench %s\n", err);
        return 1;
    }
    std::fprintf(stderr, "bench optimum %s: seed %lu, %d starts, %d search / %d selection / %d check seeds, %ld episodes in %.1f s (%d jobs); K_star from %s%s, its search-set cost %.6g\n",
                 argv[1], (unsigned long)s.seed, s.starts, s.seeds_search, s.seeds_select, s.seeds_check, res.episodes + 1, secs, s.jobs,
                 res.chosen_start < 0 ? "K_LQR itself" : "start ", res.chosen_start < 0 ? "" : std::to_string(res.chosen_start).c_str(), res.J_search);
    std::printf("J_star=%.6g J_star_se=%.3g J_lqr=%.6g J_lqr_se=%.3g eta_star=%.5f eta_star_se=%.5f K_star=", res.J_star, res.J_star_se,
                res.J_0, res.J_0_se, res.eta, res.eta_se);
    for (int i = 0; i < n; ++i) std::printf("%s%.6g", i ? "," : "", res.K[i]);
    std::printf(" episodes=%ld\n", res.episodes + 1);
    return 0;
}
