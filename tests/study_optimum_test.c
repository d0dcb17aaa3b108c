/* study_optimum_search: the direct search of `gaintune bench optimum` on problems whose answer is
 * known — a noiseless linear plant whose LQR gain minimises the quadratic cost (the search must
 * not beat it by more than rounding, and must find it from a detuned start), a noisy quadratic
 * scored with common random numbers (the fresh-seed check reports the truth within its error),
 * the same result on one or two processes, and the budget refused when too small. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "gaintune/gt_lqr.h"
#include "gaintune/gt_rng.h"
#include "bench/study_optimum.h"

/* A damped double integrator at 20 Hz; the horizon is long enough for the tail to vanish. */
static const double A2[] = {1.0, 0.05, 0.0, 0.98};
static const double B2[] = {0.00125, 0.05};
static const double Q2[] = {1.0, 0.0, 0.0, 0.1};
static const double R2[] = {0.01};
enum { H = 2000 };

/* Σ_{t<H} xᵀQx + uᵀRu from x0 = [1, 0] under u = −Kx; the seed is ignored (no noise). */
static double lq_cost(void *user, const double *K, uint64_t seed) {
    (void)user, (void)seed;
    double x0 = 1, x1 = 0, J = 0;
    for (int t = 0; t < H; ++t) {
        const double u = -(K[0] * x0 + K[1] * x1);
        J += Q2[0] * x0 * x0 + Q2[3] * x1 * x1 + R2[0] * u * u;
        if (!isfinite(J) || J > 1e12) return 1e12;  /* unstable: a bounded penalty */
        const double n0 = A2[0] * x0 + A2[1] * x1 + B2[0] * u, n1 = A2[2] * x0 + A2[3] * x1 + B2[1] * u;
        x0 = n0, x1 = n1;
    }
    return J;
}

static study_optimum_settings small(void) {
    study_optimum_settings s;
    study_optimum_settings_default(&s);
    s.budget = 6000;
    s.starts = 3;
    s.seeds_search = 4;
    s.seeds_select = 4;
    s.seeds_check = 4;
    return s;
}

static void lqr_gain(double *K) {
    gt_lqr_info info;
    assert_int_equal(gt_dlqr(2, 1, A2, B2, Q2, R2, K, NULL, &info), GT_OK);
}

static void test_search_from_the_lqr_does_not_beat_the_lq_minimum(void **state) {
    (void)state;
    double K[2];
    lqr_gain(K);
    const double J_lqr = lq_cost(NULL, K, 0);
    study_optimum_settings s = small();
    study_optimum_result r;
    char err[256] = "";
    assert_int_equal(study_optimum_search(&s, 2, K, lq_cost, NULL, &r, err, sizeof err), 0);
    printf("# J_lqr = %.12g, J_star = %.12g, eta = %.3g, K_star = [%.6g, %.6g], K_lqr = [%.6g, %.6g]\n", J_lqr, r.J_star,
           r.eta, r.K[0], r.K[1], K[0], K[1]);
    assert_true(r.J_star >= J_lqr * (1 - 1e-9));
    assert_true(r.eta > -1e-9 && r.eta <= 0);
    assert_true(r.J_0 == J_lqr);
    assert_true(r.episodes <= s.budget);
}

static void test_search_from_a_detuned_gain_finds_the_lqr(void **state) {
    (void)state;
    double K[2], K0[2];
    lqr_gain(K);
    K0[0] = 1.35 * K[0];
    K0[1] = 0.7 * K[1];
    const double J_lqr = lq_cost(NULL, K, 0), J0 = lq_cost(NULL, K0, 0);
    study_optimum_settings s = small();
    study_optimum_result r;
    char err[256] = "";
    assert_int_equal(study_optimum_search(&s, 2, K0, lq_cost, NULL, &r, err, sizeof err), 0);
    printf("# detuned J0 = %.6g, J_lqr = %.8g, J_star = %.8g, K_star = [%.5g, %.5g], K_lqr = [%.5g, %.5g]\n", J0, J_lqr, r.J_star,
           r.K[0], r.K[1], K[0], K[1]);
    assert_true(J0 > 1.01 * J_lqr);
    assert_true(r.J_star >= J_lqr * (1 - 1e-9));
    assert_true(r.J_star <= J_lqr * (1 + 1e-6));
    assert_true(fabs(r.K[0] / K[0] - 1) < 1e-2 && fabs(r.K[1] / K[1] - 1) < 1e-2);
    assert_true(fabs(r.eta - (J_lqr - J0) / J0) < 1e-6);
}

/* A noisy quadratic bowl: minimum 10 at K* = [2, −3, 0.5]; each seed multiplies the cost by
 * (1 + 0.05 ε) and adds 0.5 ε' (ε, ε' standard normal from the seed), so its mean is the bowl. */
static const double KSTAR[3] = {2.0, -3.0, 0.5};
static double bowl_mean(const double *K) {
    const double h[3] = {4.0, 1.0, 20.0};
    double q = 10;
    for (int i = 0; i < 3; ++i) q += h[i] * (K[i] - KSTAR[i]) * (K[i] - KSTAR[i]);
    return q;
}
static double bowl(void *user, const double *K, uint64_t seed) {
    (void)user;
    gt_rng r;
    gt_rng_seed(&r, seed);
    const double e = gt_rng_normal(&r), e2 = gt_rng_normal(&r);
    return bowl_mean(K) * (1 + 0.05 * e) + 0.5 * e2;
}

static void test_noisy_search_reports_its_gain_honestly_on_fresh_seeds(void **state) {
    (void)state;
    const double K0[3] = {2.6, -2.4, 0.6};  /* +30 %, −20 %, +20 % */
    study_optimum_settings s;
    study_optimum_settings_default(&s);
    s.budget = 20000;
    s.starts = 3;
    study_optimum_result r;
    char err[256] = "";
    assert_int_equal(study_optimum_search(&s, 3, K0, bowl, NULL, &r, err, sizeof err), 0);
    const double eta_true = (bowl_mean(r.K) - bowl_mean(K0)) / bowl_mean(K0);
    const double eta_min = (10 - bowl_mean(K0)) / bowl_mean(K0);
    printf("# K_star = [%.4g, %.4g, %.4g], J_star = %.4f ± %.3f, eta = %.4f ± %.4f, true eta of K_star %.4f, attainable %.4f\n",
           r.K[0], r.K[1], r.K[2], r.J_star, r.J_star_se, r.eta, r.eta_se, eta_true, eta_min);
    assert_true(bowl_mean(r.K) < 10.1);                      /* within 1 % of the minimum */
    assert_true(fabs(r.eta - eta_true) < 4 * r.eta_se + 1e-3); /* the check is unbiased */
    assert_true(r.eta > eta_min - 4 * r.eta_se);              /* never beats the minimum */
    assert_true(r.eta_se > 0 && r.J_star_se > 0);
    assert_true(r.episodes <= s.budget);
}

static void test_two_processes_give_the_result_of_one(void **state) {
    (void)state;
    const double K0[3] = {2.6, -2.4, 0.6};
    study_optimum_settings s = small();
    study_optimum_result a, b;
    char err[256] = "";
    assert_int_equal(study_optimum_search(&s, 3, K0, bowl, NULL, &a, err, sizeof err), 0);
    s.jobs = 2;
    assert_int_equal(study_optimum_search(&s, 3, K0, bowl, NULL, &b, err, sizeof err), 0);
    assert_memory_equal(a.K, b.K, sizeof a.K);
    assert_true(a.J_star == b.J_star && a.eta == b.eta && a.episodes == b.episodes);
}

static void test_a_budget_below_the_stages_is_refused_by_name(void **state) {
    (void)state;
    study_optimum_settings s;
    study_optimum_settings_default(&s);
    s.budget = 500;
    char err[256] = "";
    assert_int_equal(study_optimum_settings_validate(&s, err, sizeof err), -1);
    assert_non_null(strstr(err, "budget 500"));
    const double K0[2] = {1, 1};
    study_optimum_result r;
    assert_int_equal(study_optimum_search(&s, 2, K0, lq_cost, NULL, &r, err, sizeof err), -1);
    const double Kz[2] = {0, 0};
    s.budget = STUDY_OPTIMUM_BUDGET;
    assert_int_equal(study_optimum_search(&s, 2, Kz, lq_cost, NULL, &r, err, sizeof err), -1);
    assert_non_null(strstr(err, "K0 is zero"));
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_search_from_the_lqr_does_not_beat_the_lq_minimum),
        cmocka_unit_test(test_search_from_a_detuned_gain_finds_the_lqr),
        cmocka_unit_test(test_noisy_search_reports_its_gain_honestly_on_fresh_seeds),
        cmocka_unit_test(test_two_processes_give_the_result_of_one),
        cmocka_unit_test(test_a_budget_below_the_stages_is_refused_by_name),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
