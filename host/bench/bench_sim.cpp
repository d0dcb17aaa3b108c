// gaintune bench sim: real-time factor of each ODE plant at its task's control rate, one 5 s-class
// task episode (the task horizon) run through the firmware controller in process, as the paper
// studies run it. One line per plant: `NAME realtime_factor=X`.
// RTF = simulated seconds / CPU seconds of this one thread (CLOCK_THREAD_CPUTIME_ID), best of 5
// batches: the figure for one core, whatever else shares the machine. The wall-clock RTF of the
// same batch goes to stderr (equal on an idle core).
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "sim_rig.h"

namespace {
double clock_s(clockid_t id) {
    struct timespec ts;
    clock_gettime(id, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
}  // namespace

extern "C" int gt_bench_sim(int argc, char **argv) {
    int batches = 5, per_batch = 20;
    const char *only = nullptr;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--episodes") && i + 1 < argc) {
            per_batch = std::atoi(argv[++i]);
            if (per_batch < 1) {
                std::fprintf(stderr, "bench sim: --episodes needs a positive count\n");
                return 2;
            }
        } else if (!std::strcmp(argv[i], "--system") && i + 1 < argc) {
            only = argv[++i];
        } else {
            std::fprintf(stderr, "bench sim: unknown argument '%s' (--episodes N, --system NAME)\n", argv[i]);
            return 2;
        }
    }
    for (const char *const *n = sim_task_names(); *n; ++n) {
        if (only && std::strcmp(only, *n)) continue;
        sim_rig_settings s;
        sim_rig_settings_default(&s);
        s.state_decimation = 0;  // in process nobody listens (as in the studies)
        s.status_period_us = 0;
        sim_rig *r = nullptr;
        char detail[SIM_RIG_DETAIL_CAP] = "";
        if (sim_rig_create(*n, &s, nullptr, &r, detail) != GT_OK) {
            std::fprintf(stderr, "bench sim: %s\n", detail);
            return 1;
        }
        const sim_task *t = sim_rig_task(r);
        sim_episode_result e;
        if (sim_rig_episode(r, sim_rig_nominal_K(r), 0, &e, detail) != GT_OK) {  // warm-up
            std::fprintf(stderr, "bench sim: %s\n", detail);
            sim_rig_destroy(r);
            return 1;
        }
        double best = 1e300, best_wall = 1e300;
        uint64_t seed = 1;
        for (int b = 0; b < batches; ++b) {
            const double t0 = clock_s(CLOCK_THREAD_CPUTIME_ID), w0 = clock_s(CLOCK_MONOTONIC);
            for (int k = 0; k < per_batch; ++k) {
                if (sim_rig_episode(r, sim_rig_nominal_K(r), seed++, &e, detail) != GT_OK) {
                    std::fprintf(stderr, "bench sim: %s\n", detail);
                    sim_rig_destroy(r);
                    return 1;
                }
            }
            const double el = clock_s(CLOCK_THREAD_CPUTIME_ID) - t0;
            const double wall = clock_s(CLOCK_MONOTONIC) - w0;
            if (el < best) best = el;
            if (wall < best_wall) best_wall = wall;
        }
        const double sim_s = per_batch * t->horizon * t->dt;
        std::printf("%s realtime_factor=%.0f\n", *n, sim_s / best);
        std::fflush(stdout);
        std::fprintf(stderr, "# %s: %d x %d ticks at %g s, wall-clock realtime factor %.0f\n", *n,
                     per_batch, t->horizon, t->dt, sim_s / best_wall);
        sim_rig_destroy(r);
    }
    return 0;
}
