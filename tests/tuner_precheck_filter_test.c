/* gt_tuner's pre-check with the rig's velocity filter (precheck_filter_hz): the loop it judges is
 * K applied to estimated states, so a gain that is stable on true states but not through the
 * filter's lag is rejected with the filter on and let through with it off. */
#define _GNU_SOURCE
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "gaintune/gt_lqr.h"
#include "gaintune/gt_rng.h"
#include "gaintune/gt_sysid.h"
#include "gaintune/gt_tuner.h"

/* A damped double integrator at DT = 0.05 s: x = [position; velocity]. */
static const double DT = 0.05, FC = 2.0;
static const double A2[] = {1.0, 0.05, 0.0, 0.98};
static const double B2[] = {0.00125, 0.05};
static const double Q2[] = {1.0, 0.0, 0.0, 0.1};
static const double R2[] = {0.01};

/* A tight posterior: T transitions of random input with process noise 1e-4. */
static void make_post(gt_sysid_post *post) {
    gt_sysid id;
    assert_int_equal(gt_sysid_init(&id, 2, 1, NULL), GT_OK);
    enum { T = 2000 };
    static double x[T * 2], u[T];
    gt_rng r;
    gt_rng_seed(&r, 11);
    x[0] = x[1] = 0;
    for (long t = 0; t < T; ++t) {
        u[t] = gt_rng_normal(&r);
        if (t + 1 == T) break;
        for (int i = 0; i < 2; ++i)
            x[(t + 1) * 2 + i] = A2[i * 2] * x[t * 2] + A2[i * 2 + 1] * x[t * 2 + 1] + B2[i] * u[t] +
                                 1e-4 * gt_rng_normal(&r);
    }
    assert_int_equal(gt_sysid_add_episode(&id, x, u, T), GT_OK);
    assert_int_equal(gt_sysid_posterior(&id, post), GT_OK);
}

static gt_tuner *make(const gt_sysid_post *post, double filter_hz) {
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    s.method = GT_TUNER_K_INDEP;
    s.model_samples = 200;
    s.seed = 3;
    s.precheck_filter_hz = filter_hz;
    s.precheck_dt = DT;
    char err[300];
    gt_status st;
    gt_tuner *t = gt_tuner_create(&s, post, Q2, R2, &st, err, sizeof err);
    if (!t) print_error("gt_tuner_create: %s\n", err);
    assert_non_null(t);
    return t;
}

/* A gain stable on true states (ρ ≤ 0.97) that the FC filter's lag destabilises (ρ ≥ 1.03). */
static int lag_unstable_gain(double *K) {
    const int vel[2] = {-1, 0};
    const double pole = exp(-2 * M_PI * FC * DT);
    for (double kd = 1; kd <= 40; kd += 0.5)
        for (double kp = 1; kp <= 400; kp *= 1.25) {
            const double k[2] = {kp, kd};
            if (gt_closed_loop_radius(2, 1, A2, B2, k) <= 0.97 &&
                gt_sysid_filtered_radius(2, 1, A2, B2, k, vel, pole, DT) >= 1.03) {
                K[0] = kp, K[1] = kd;
                return 1;
            }
        }
    return 0;
}

static void test_a_gain_only_the_filtered_loop_destabilises_is_rejected_only_with_the_filter(void **st) {
    (void)st;
    double K[2];
    assert_true(lag_unstable_gain(K));
    gt_sysid_post post;
    make_post(&post);
    gt_tuner *plain = make(&post, 0), *filt = make(&post, FC);
    assert_true(gt_tuner_unstable_fraction(plain, K) == 0.0);
    assert_true(gt_tuner_unstable_fraction(filt, K) == 1.0);
    double Kmap[2];
    gt_tuner_k_map(filt, Kmap);  /* the MAP LQR is gentle enough for the filtered loop */
    assert_true(gt_tuner_unstable_fraction(filt, Kmap) == 0.0);
    gt_tuner_destroy(plain);
    gt_tuner_destroy(filt);
}

static void test_filter_settings_are_validated_by_name(void **st) {
    (void)st;
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    assert_true(s.precheck_filter_hz == 0.0);
    const char *why = NULL;
    s.precheck_filter_hz = 20;
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_E_INVALID_ARG);
    assert_non_null(strstr(why, "precheck_dt"));
    s.precheck_dt = 0.004;
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_OK);
    s.precheck_filter_hz = -1;
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_E_INVALID_ARG);
    assert_non_null(strstr(why, "precheck_filter_hz"));
    s.precheck_filter_hz = NAN;
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_E_NOT_FINITE);
}

static void test_an_odd_state_count_with_the_filter_is_refused_naming_the_layout(void **st) {
    (void)st;
    static const double A3[] = {1, 0.05, 0, 0, 1, 0.05, 0, 0, 0.98}, B3[] = {0, 0, 0.05};
    static const double Q3[] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, R3[] = {1};
    gt_sysid id;
    assert_int_equal(gt_sysid_init(&id, 3, 1, NULL), GT_OK);
    gt_rng r;
    gt_rng_seed(&r, 2);
    double x[3] = {0, 0, 0};
    for (int t = 0; t < 400; ++t) {
        double u = gt_rng_normal(&r), xn[3];
        for (int i = 0; i < 3; ++i)
            xn[i] = A3[i * 3] * x[0] + A3[i * 3 + 1] * x[1] + A3[i * 3 + 2] * x[2] + B3[i] * u +
                    1e-3 * gt_rng_normal(&r);
        assert_int_equal(gt_sysid_add_transition(&id, x, &u, xn), GT_OK);
        memcpy(x, xn, sizeof x);
    }
    gt_sysid_post post;
    assert_int_equal(gt_sysid_posterior(&id, &post), GT_OK);
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    s.precheck_filter_hz = 20;
    s.precheck_dt = 0.05;
    gt_status code;
    char err[300] = "";
    assert_null(gt_tuner_create(&s, &post, Q3, R3, &code, err, sizeof err));
    assert_int_equal(code, GT_E_INVALID_ARG);
    assert_non_null(strstr(err, "nx even"));
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_a_gain_only_the_filtered_loop_destabilises_is_rejected_only_with_the_filter),
        cmocka_unit_test(test_filter_settings_are_validated_by_name),
        cmocka_unit_test(test_an_odd_state_count_with_the_filter_is_refused_naming_the_layout),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
