// sim_task: the nominal LQR of each task stabilises it; seeded episodes repeat; unstable gains
// abort on the state limits; the cart-pole LQR balances but is clearly not optimal.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>
#include <Eigen/Dense>

extern "C" {
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>
}
#include "fwi_proto.h"
#include "gaintune/gt_lqr.h"
#include "gaintune/gt_rng.h"
#include "sim_task.h"

namespace {
struct fixture {
    sim_task t;
    sim_plant *p = nullptr;
    double K[SIM_MAX_NU * SIM_MAX_NX];
    explicit fixture(const char *name) {
        assert_int_equal(sim_task_get(name, &t), GT_OK);
        assert_int_equal(sim_task_make_plant(&t, nullptr, &p), GT_OK);
        char detail[160] = "";
        assert_int_equal(sim_task_nominal_lqr(&t, p, K, detail), GT_OK);
    }
    ~fixture() { sim_plant_destroy(p); }
};

// Reference: plain Riccati value iteration (independent of gt_dlqr's doubling).
void riccati(int nx, int nu, const double *A_, const double *B_, const double *Q_,
             const double *R_, double *K) {
    using M = Eigen::MatrixXd;
    M A(nx, nx), B(nx, nu), Q(nx, nx), R(nu, nu);
    for (int i = 0; i < nx; ++i) {
        for (int j = 0; j < nx; ++j) A(i, j) = A_[i * nx + j], Q(i, j) = Q_[i * nx + j];
        for (int j = 0; j < nu; ++j) B(i, j) = B_[i * nu + j];
    }
    for (int i = 0; i < nu; ++i)
        for (int j = 0; j < nu; ++j) R(i, j) = R_[i * nu + j];
    M P = Q, G;
    for (int it = 0; it < 200000; ++it) {
        G = (R + B.transpose() * P * B).ldlt().solve(B.transpose() * P * A);
        M Pn = A.transpose() * P * (A - B * G) + Q;
        const double d = (Pn - P).norm();
        P = Pn;
        if (d < 1e-13 * P.norm()) break;
    }
    G = (R + B.transpose() * P * B).ldlt().solve(B.transpose() * P * A);
    for (int i = 0; i < nu; ++i)
        for (int j = 0; j < nx; ++j) K[i * nx + j] = G(i, j);
}
}  // namespace

static void test_nominal_lqr_is_the_dare_solution_of_the_fd_linearisation(void **) {
    for (const char *const *n = sim_task_names(); *n; ++n) {
        fixture f(*n);
        double A[144], B[48], Kr[48];
        assert_int_equal(sim_task_linearize(&f.t, f.p, A, B), GT_OK);
        riccati(f.t.nx, f.t.nu, A, B, f.t.Q, f.t.R, Kr);
        double num = 0, den = 0;
        for (int i = 0; i < f.t.nx * f.t.nu; ++i) {
            num += (f.K[i] - Kr[i]) * (f.K[i] - Kr[i]);
            den += Kr[i] * Kr[i];
        }
        std::printf("# %s: |K - K_riccati| / |K| = %.2g, rho(A - BK) = %.4f\n", *n,
                    std::sqrt(num / den), gt_closed_loop_radius(f.t.nx, f.t.nu, A, B, f.K));
        assert_true(std::sqrt(num / den) < 1e-6);
        assert_true(gt_closed_loop_radius(f.t.nx, f.t.nu, A, B, f.K) < 1.0);
    }
}

static void test_nominal_lqr_stabilises_every_task_from_its_initial_state(void **) {
    // Final-state bounds: a settled closed loop under noise and encoder quantisation.
    const double tol[4][12] = {{0.02, 0.5},
                               {0.05, 0.02, 0.5, 0.5},
                               {0.2, 0.05, 0.5, 0.5},
                               {0.1, 0.1, 0.1, 0.2, 0.2, 0.2, 0.05, 0.05, 0.05, 0.3, 0.3, 0.3}};
    int n = 0;
    for (const char *const *name = sim_task_names(); *name; ++name, ++n) {
        fixture f(*name);
        for (uint64_t seed = 1; seed <= 5; ++seed) {
            sim_episode_result r;
            assert_int_equal(sim_task_rollout(&f.t, f.p, f.K, seed, &r), GT_OK);
            if (seed == 1) std::printf("# %s: J_LQR = %.4f\n", *name, r.cost);
            assert_int_equal(r.abort_reason, FWI_REASON_NONE);
            assert_int_equal(r.steps, f.t.horizon);
            assert_true(r.cost > 0 && std::isfinite(r.cost));
            for (int i = 0; i < f.t.nx; ++i) assert_true(std::fabs(r.x_final[i]) < tol[n][i]);
        }
    }
}

static void test_a_seeded_episode_repeats_exactly(void **) {
    fixture f("furuta");
    sim_episode_result a, b, c;
    assert_int_equal(sim_task_rollout(&f.t, f.p, f.K, 9, &a), GT_OK);
    assert_int_equal(sim_task_rollout(&f.t, f.p, f.K, 10, &c), GT_OK);
    assert_int_equal(sim_task_rollout(&f.t, f.p, f.K, 9, &b), GT_OK);
    assert_true(a.cost == b.cost && a.steps == b.steps);
    assert_memory_equal(a.x_final, b.x_final, sizeof a.x_final);
    assert_true(a.cost != c.cost);
}

static void test_unstable_gains_are_aborted_by_the_state_limits(void **) {
    for (const char *const *n = sim_task_names(); *n; ++n) {
        fixture f(*n);
        double K[48];
        for (int i = 0; i < f.t.nx * f.t.nu; ++i) K[i] = -f.K[i];  // positive feedback
        sim_episode_result r;
        assert_int_equal(sim_task_rollout(&f.t, f.p, K, 1, &r), GT_OK);
        std::printf("# %s: -K_LQR aborted after %d ticks (reason %d)\n", *n, r.steps, r.abort_reason);
        assert_int_equal(r.abort_reason, FWI_REASON_STATE_LIMIT);
        assert_true(r.steps < f.t.horizon);
        int outside = 0;
        for (int i = 0; i < f.t.nx; ++i)
            outside |= r.x_final[i] < f.t.x_min[i] || r.x_final[i] > f.t.x_max[i];
        assert_true(outside);
    }
}

// The paper's setting: the nominal LQR balances the cart-pole from [0, 45°, 2 m/s, 0] but is far
// from the best linear policy. A crude random search (±15 % per gain, 150 trials, 3 noise seeds
// each, accept only trials that never abort) must find a K at least 10 % cheaper.
static void test_cartpole_lqr_balances_but_is_clearly_not_optimal(void **) {
    fixture f("cartpole");
    auto cost = [&](const double *K, bool *ok) {
        double J = 0;
        *ok = true;
        for (uint64_t s = 100; s < 103; ++s) {
            sim_episode_result r;
            assert_int_equal(sim_task_rollout(&f.t, f.p, K, s, &r), GT_OK);
            J += r.cost / 3;
            if (r.abort_reason) *ok = false;
        }
        return J;
    };
    bool ok;
    const double J0 = cost(f.K, &ok);
    assert_true(ok);
    double best = J0, Kb[4], Kt[4];
    std::memcpy(Kb, f.K, sizeof Kb);
    gt_rng rng;
    gt_rng_seed(&rng, 1);
    for (int it = 0; it < 150; ++it) {
        for (int i = 0; i < 4; ++i) Kt[i] = Kb[i] * (1 + 0.3 * (gt_rng_uniform(&rng) - 0.5));
        const double J = cost(Kt, &ok);
        if (ok && J < best) best = J, std::memcpy(Kb, Kt, sizeof Kb);
    }
    std::printf("# cartpole: J_LQR = %.1f, random search best %.1f (%.1f %% lower)\n", J0, best,
                100 * (1 - best / J0));
    assert_true(best < 0.9 * J0);
}

// The trace is what the controller saw: its rows are y_t and sat(−K y_t) of every tick, then the
// final measurement; tracing does not change the episode (completed and aborted ones).
static void test_a_traced_episode_is_the_same_episode_and_logs_each_tick(void **) {
    for (const char *name : {"furuta", "cartpole"}) {
        fixture f(name);
        const int nx = f.t.nx, nu = f.t.nu, cap = f.t.horizon + 1;
        double K[48];
        for (int flip = 0; flip < 2; ++flip) {
            for (int i = 0; i < nx * nu; ++i) K[i] = flip ? -f.K[i] : f.K[i];  // flip: aborts
            std::vector<double> x((size_t)cap * nx), u((size_t)cap * nu);
            sim_episode_trace tr{x.data(), u.data(), cap, -1};
            sim_episode_result a, b;
            assert_int_equal(sim_task_rollout(&f.t, f.p, K, 5, &a), GT_OK);
            assert_int_equal(sim_task_rollout_traced(&f.t, f.p, K, 5, nullptr, &b, &tr), GT_OK);
            assert_true(a.cost == b.cost && a.steps == b.steps && a.abort_reason == b.abort_reason);
            assert_memory_equal(a.x_final, b.x_final, sizeof a.x_final);
            assert_int_equal(tr.n, b.steps + 1);
            assert_memory_equal(x.data(), f.t.x0, sizeof(double) * nx);  // tick 0 runs from x0
            assert_memory_equal(&x[(size_t)b.steps * nx], b.x_final, sizeof(double) * nx);
            for (int k = 0; k < b.steps; ++k)
                for (int j = 0; j < nu; ++j) {
                    double v = 0;
                    for (int i = 0; i < nx; ++i) v -= K[j * nx + i] * x[(size_t)k * nx + i];
                    v = std::fmin(f.t.u_max[j], std::fmax(f.t.u_min[j], v));
                    assert_true(std::fabs(u[(size_t)k * nu + j] - v) <= 1e-12 * (1 + std::fabs(v)));
                }
            if (flip) assert_true(b.steps < f.t.horizon);
        }
        sim_episode_trace none{nullptr, nullptr, 4, 0};
        sim_episode_result r;
        assert_int_equal(sim_task_rollout_traced(&f.t, f.p, f.K, 5, nullptr, &r, &none), GT_E_INVALID_ARG);
    }
}

static void test_bad_episode_input_is_rejected(void **) {
    fixture f("disk");
    double K[2] = {NAN, 0};
    sim_episode_result r;
    assert_int_equal(sim_task_rollout(&f.t, f.p, K, 1, &r), GT_E_NOT_FINITE);
    sim_task other;
    assert_int_equal(sim_task_get("furuta", &other), GT_OK);
    assert_int_equal(sim_task_rollout(&other, f.p, f.K, 1, &r), GT_E_DIMENSION);
    assert_int_equal(sim_task_get("pendubot", &other), GT_E_INVALID_ARG);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_nominal_lqr_is_the_dare_solution_of_the_fd_linearisation),
        cmocka_unit_test(test_nominal_lqr_stabilises_every_task_from_its_initial_state),
        cmocka_unit_test(test_a_seeded_episode_repeats_exactly),
        cmocka_unit_test(test_unstable_gains_are_aborted_by_the_state_limits),
        cmocka_unit_test(test_cartpole_lqr_balances_but_is_clearly_not_optimal),
        cmocka_unit_test(test_a_traced_episode_is_the_same_episode_and_logs_each_tick),
        cmocka_unit_test(test_bad_episode_input_is_rejected),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
