/* gt_calib: held-out multi-step calibration of the system-ID posterior. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "gaintune/gt_calib.h"

#include "alloc_count.h"

/* A damped 2-state oscillator (position, velocity) at dt = 0.01 with one input, white
 * process noise on the velocity. filter_a > 0: the logged velocity is a first-order low-pass
 * of the true one (v_obs ← v_obs + a(v − v_obs)), a hidden state the 2-state model cannot
 * represent: the identified model is biased. */
static void simulate(gt_calib *c, gt_sysid *sid, int episodes, int steps, double filter_a,
                     uint64_t seed) {
    gt_rng r;
    gt_rng_seed(&r, seed);
    const double dt = 0.01, k = 40, damp = 2, b = 5;
    for (int e = 0; e < episodes; ++e) {
        double p = gt_rng_normal(&r), v = gt_rng_normal(&r), vo = v;
        for (int t = 0; t < steps; ++t) {
            double x[2] = {p, filter_a > 0 ? vo : v};
            double u[1] = {2 * gt_rng_normal(&r)};
            double pn = p + dt * v;
            double vn = v + dt * (-k * p - damp * v + b * u[0]) + 0.02 * gt_rng_normal(&r);
            p = pn, v = vn;
            vo += filter_a * (v - vo);
            double xn[2] = {p, filter_a > 0 ? vo : v};
            assert_int_equal(gt_calib_add_transition(c, x, u, xn), GT_OK);
            if (sid) assert_int_equal(gt_sysid_add_transition(sid, x, u, xn), GT_OK);
        }
        gt_calib_end_episode(c);
        if (sid) gt_sysid_end_episode(sid);
    }
}

static void test_chi2_quantile_matches_tables(void **state) {
    (void)state;
    assert_true(fabs(gt_calib_chi2_quantile(1, 0.95) - 3.841459) < 1e-5);
    assert_true(fabs(gt_calib_chi2_quantile(2, 0.9) - 4.605170) < 1e-5);
    assert_true(fabs(gt_calib_chi2_quantile(12, 0.9) - 18.549348) < 1e-5);
    assert_true(isnan(gt_calib_chi2_quantile(0, 0.9)));
    assert_true(isnan(gt_calib_chi2_quantile(3, 1.0)));
}

static void test_factor_is_about_one_on_data_from_the_models_own_class(void **state) {
    (void)state;
    gt_status st;
    gt_calib *c = gt_calib_create(2, 1, 5000, NULL, &st);
    assert_non_null(c);
    for (uint64_t seed = 1; seed <= 3; ++seed) {
        gt_calib_reset(c);
        simulate(c, NULL, 5, 400, 0.0, seed);
        gt_calib_result r;
        assert_int_equal(gt_calib_run(c, &r), GT_OK);
        assert_int_equal(r.folds, 5);  /* one fold per episode */
        assert_true(r.predictions > 100);
        assert_int_equal(r.capped, 0);
        assert_true(r.factor >= 1.0);
        assert_true(r.factor < 1.6);
        assert_true(r.coverage_raw > 0.8);
    }
    gt_calib_destroy(c);
}

static void test_factor_exceeds_one_for_a_biased_model(void **state) {
    (void)state;
    gt_status st;
    gt_calib *c = gt_calib_create(2, 1, 5000, NULL, &st);
    assert_non_null(c);
    for (uint64_t seed = 1; seed <= 3; ++seed) {
        gt_calib_reset(c);
        simulate(c, NULL, 5, 400, 0.3, seed);  /* hidden velocity filter */
        gt_calib_result r;
        assert_int_equal(gt_calib_run(c, &r), GT_OK);
        assert_int_equal(r.capped, 0);
        assert_true(r.factor > 3.0);
        assert_true(r.coverage_raw < 0.8);
        assert_true(r.coverage > 0.8 && r.coverage > r.coverage_raw + 0.1);
        assert_true(r.worst_horizon > 1);  /* one-step residuals do not show the bias */
    }
    gt_calib_destroy(c);
}

static void test_one_long_episode_is_cut_into_blocks(void **state) {
    (void)state;
    gt_status st;
    gt_calib *c = gt_calib_create(2, 1, 5000, NULL, &st);
    assert_non_null(c);
    simulate(c, NULL, 1, 2000, 0.3, 9);
    gt_calib_result r;
    assert_int_equal(gt_calib_run(c, &r), GT_OK);
    assert_int_equal(r.folds, GT_CALIB_DEFAULT_FOLDS);
    assert_true(r.factor > 3.0);
    gt_calib_destroy(c);
}

static void test_short_episodes_shorten_the_horizon(void **state) {
    (void)state;
    gt_status st;
    gt_calib *c = gt_calib_create(2, 1, 5000, NULL, &st);
    assert_non_null(c);
    simulate(c, NULL, 6, 10, 0.3, 2); /* 10 transitions per episode, horizon 16 */
    gt_calib_result r;
    assert_int_equal(gt_calib_run(c, &r), GT_OK);
    assert_int_equal(r.horizon, 10);
    assert_true(r.predictions > 0);
    gt_calib_destroy(c);
}

static void test_run_is_deterministic_and_does_not_allocate(void **state) {
    (void)state;
    gt_status st;
    gt_calib *c = gt_calib_create(2, 1, 5000, NULL, &st);
    assert_non_null(c);
    simulate(c, NULL, 5, 300, 0.3, 4);
    gt_calib_result r1, r2;
#if COUNT_ALLOCS
    g_allocs = 0;
    g_counting = 1;
#endif
    assert_int_equal(gt_calib_run(c, &r1), GT_OK);
    assert_int_equal(gt_calib_run(c, &r2), GT_OK);
#if COUNT_ALLOCS
    g_counting = 0;
    assert_int_equal(g_allocs, 0);
#endif
    assert_true(r1.factor == r2.factor);
    gt_calib_destroy(c);
}

static void test_inflated_draws_spread_by_the_factor(void **state) {
    (void)state;
    gt_status st;
    gt_calib *c = gt_calib_create(2, 1, 5000, NULL, &st);
    gt_sysid sid;
    gt_sysid_post post;
    assert_int_equal(gt_sysid_init(&sid, 2, 1, NULL), GT_OK);
    simulate(c, &sid, 5, 300, 0.0, 5);
    assert_int_equal(gt_sysid_posterior(&sid, &post), GT_OK);
    gt_rng r1, r2;
    gt_rng_seed(&r1, 3);
    gt_rng_seed(&r2, 3);
    double A1[4], B1[2], A2[4], B2[2];
    for (int n = 0; n < 20; ++n) {
        gt_calib_sample(&post, 1.0, &r1, A1, B1);
        gt_calib_sample(&post, 7.0, &r2, A2, B2);  /* same draw, deviation × 7 */
        for (int i = 0; i < 2; ++i)
            for (int j = 0; j < 2; ++j) {
                double m = post.M[i * 3 + j];
                assert_true(fabs((A2[i * 2 + j] - m) - 7.0 * (A1[i * 2 + j] - m)) < 1e-9);
            }
        assert_true(fabs((B2[1] - post.M[5]) - 7.0 * (B1[1] - post.M[5])) < 1e-9);
    }
    gt_calib_destroy(c);
}

static void test_bad_input_is_refused(void **state) {
    (void)state;
    gt_status st = GT_OK;
    assert_null(gt_calib_create(0, 1, 100, NULL, &st));
    assert_int_equal(st, GT_E_DIMENSION);
    gt_calib_settings s;
    gt_calib_settings_default(&s);
    s.coverage = 1.0;
    const char *why = NULL;
    assert_int_equal(gt_calib_settings_validate(&s, &why), GT_E_INVALID_ARG);
    assert_non_null(strstr(why, "coverage"));
    assert_null(gt_calib_create(2, 1, 100, &s, &st));
    assert_int_equal(st, GT_E_INVALID_ARG);
    gt_calib *c = gt_calib_create(2, 1, 3, NULL, &st);
    assert_non_null(c);
    double x[2] = {0, NAN}, u[1] = {0}, xn[2] = {0, 0};
    assert_int_equal(gt_calib_add_transition(c, x, u, xn), GT_E_NOT_FINITE);
    x[1] = 0;
    for (int i = 0; i < 3; ++i) assert_int_equal(gt_calib_add_transition(c, x, u, xn), GT_OK);
    assert_int_equal(gt_calib_add_transition(c, x, u, xn), GT_E_CAPACITY);
    gt_calib_result r;
    assert_int_equal(gt_calib_run(c, &r), GT_E_DATA);  /* nothing to fit or hold out */
    assert_true(strlen(gt_calib_message(c)) > 0);
    gt_calib_destroy(c);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_chi2_quantile_matches_tables),
        cmocka_unit_test(test_factor_is_about_one_on_data_from_the_models_own_class),
        cmocka_unit_test(test_factor_exceeds_one_for_a_biased_model),
        cmocka_unit_test(test_one_long_episode_is_cut_into_blocks),
        cmocka_unit_test(test_short_episodes_shorten_the_horizon),
        cmocka_unit_test(test_run_is_deterministic_and_does_not_allocate),
        cmocka_unit_test(test_inflated_draws_spread_by_the_factor),
        cmocka_unit_test(test_bad_input_is_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
