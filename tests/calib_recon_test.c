/* gt_calib on encoder logs: raw samples, velocities rebuilt by the identifier's own prefilter
 * (gt_sysid_prefilter), fold fits by gt_sysid with the same reconstruction. The plant is a
 * continuous-time damped oscillator θ̈ = −ω²θ − cθ̇ + b(u + w) (w a zero-order-held torque
 * disturbance, white from tick to tick), RK4 at 50 sub-steps per tick; the log holds the angle
 * through a 2048-count encoder and the rig's low-passed velocity (which the rebuild ignores).
 * lag > 0: the input reaches the plant through a first-order actuator lag the 2-state model
 * does not have (biased model). */
#define _GNU_SOURCE
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "gaintune/gt_calib.h"
#include "gaintune/gt_sysid.h"

#include "alloc_count.h"

enum { NX = 2, NU = 1, EPISODES = 5, STEPS = 400 };
static const double W2 = 100.0, C = 2.0, BU = 50.0, DT = 0.01, NOISE = 0.05;
static const double STEP = 2.0 * M_PI / 2048.0;
static double logx[EPISODES * 2000 * NX], logu[EPISODES * 2000 * NU]; /* the last record() */

static void deriv(const double *x, double u, double *dx) {
    dx[0] = x[1];
    dx[1] = -W2 * x[0] - C * x[1] + BU * u;
}

static void tick(double *x, double u) {
    const int n = 50;
    const double h = DT / n;
    for (int k = 0; k < n; ++k) {
        double k1[2], k2[2], k3[2], k4[2], t[2];
        deriv(x, u, k1);
        for (int i = 0; i < 2; ++i) t[i] = x[i] + 0.5 * h * k1[i];
        deriv(t, u, k2);
        for (int i = 0; i < 2; ++i) t[i] = x[i] + 0.5 * h * k2[i];
        deriv(t, u, k3);
        for (int i = 0; i < 2; ++i) t[i] = x[i] + h * k3[i];
        deriv(t, u, k4);
        for (int i = 0; i < 2; ++i) x[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    }
}

/* The log of `episodes` episodes into c (raw samples) and, when sid is given, into sid. */
static void record(gt_calib *c, gt_sysid *sid, int episodes, int steps, double lag, uint64_t seed) {
    gt_rng r;
    gt_rng_seed(&r, seed);
    const double a = 1 - exp(-2 * M_PI * 20 * DT);
    for (int e = 0; e < episodes; ++e) {
        double x[2] = {0.2 * gt_rng_normal(&r), 0}, v = 0, qprev = 0, ueff = 0;
        for (int t = 0; t < steps; ++t) {
            const double q = nearbyint(x[0] / STEP) * STEP;
            if (t > 0) v += a * ((q - qprev) / DT - v);
            qprev = q;
            const double xl[2] = {q, v}, u[1] = {gt_rng_normal(&r)};
            logx[(e * steps + t) * NX] = q, logx[(e * steps + t) * NX + 1] = v, logu[e * steps + t] = u[0];
            if (c) assert_int_equal(gt_calib_add_sample(c, xl, u), GT_OK);
            if (sid) assert_int_equal(gt_sysid_add_sample(sid, xl, u), GT_OK);
            ueff = lag > 0 ? ueff + lag * (u[0] - ueff) : u[0];
            tick(x, ueff + NOISE * gt_rng_normal(&r));
        }
        if (c) gt_calib_end_episode(c);
        if (sid) gt_sysid_end_episode(sid);
    }
}

static gt_calib *make(long cap) {
    gt_status st;
    gt_calib *c = gt_calib_create(NX, NU, cap, NULL, &st);
    assert_non_null(c);
    gt_sysid_recon rc;
    gt_sysid_recon_default(&rc, NX, DT);
    assert_int_equal(gt_calib_set_recon(c, &rc), GT_OK);
    return c;
}

/* The prefilter's transitions are the regression's: a face-value identifier fed
 * gt_sysid_prefilter's transitions has the statistics of the rebuilding one (compensation off). */
static void test_prefiltered_transitions_are_the_ones_the_regression_uses(void **state) {
    (void)state;
    gt_sysid rec, face;
    gt_sysid_recon rc;
    gt_sysid_recon_default(&rc, NX, DT);
    rc.eiv = 0;
    rc.kappa = 0.3;
    assert_int_equal(gt_sysid_init(&rec, NX, NU, NULL), GT_OK);
    assert_int_equal(gt_sysid_init(&face, NX, NU, NULL), GT_OK);
    assert_int_equal(gt_sysid_set_recon(&rec, &rc), GT_OK);
    gt_rng r;
    gt_rng_seed(&r, 3);
    enum { T = 300 };
    static double xs[T * NX], us[T * NU], fx[T * NX], fu[T * NU];
    double x[2] = {0.1, 0};
    for (int t = 0; t < T; ++t) {
        xs[t * NX] = nearbyint(x[0] / STEP) * STEP;
        xs[t * NX + 1] = 0;  /* the logged velocity is not used */
        us[t] = gt_rng_normal(&r);
        assert_int_equal(gt_sysid_add_sample(&rec, xs + t * NX, us + t), GT_OK);
        tick(x, us[t]);
    }
    const long m = gt_sysid_prefilter(&rc, NX, NU, xs, us, T, fx, fu);
    assert_int_equal(m, T - rc.smooth_len);
    for (long t = 0; t + 1 < m; ++t)
        assert_int_equal(gt_sysid_add_transition(&face, fx + t * NX, fu + t, fx + (t + 1) * NX), GT_OK);
    assert_int_equal(face.transitions, rec.transitions);
    for (int k = 0; k < 9; ++k) assert_true(fabs(face.ZtZ[k] - rec.ZtZ[k]) <= 1e-9 * fabs(rec.ZtZ[k]) + 1e-12);
    for (int k = 0; k < 6; ++k) assert_true(fabs(face.ZtY[k] - rec.ZtY[k]) <= 1e-9 * fabs(rec.ZtY[k]) + 1e-12);
    assert_int_equal(gt_sysid_prefilter(&rc, NX, NU, xs, us, rc.smooth_len, fx, fu), 0);
    assert_int_equal(gt_sysid_prefilter(NULL, NX, NU, xs, us, T, fx, fu), -1);
}

/* Measured (seeds 1..4): factor 1.000 on all four, coverage at c = 1 0.85..0.97; with a
 * half-tick actuator lag (0.5 per tick, an effect the held-out errors do not show beyond the
 * noise: coverage 0.89..0.92) also 1.000. Propagating the prefiltered residuals as white
 * noise instead gave 1.000 here but 13..19 with that lag (the moving average's correlation
 * taken for bias). */
static void test_a_rebuilt_log_of_the_models_own_class_calibrates_to_about_one(void **state) {
    (void)state;
    gt_calib *c = make(5000);
    gt_sysid sid;
    gt_sysid_recon rc;
    gt_sysid_recon_default(&rc, NX, DT);
    for (uint64_t seed = 1; seed <= 4; ++seed) {
        gt_calib_reset(c);
        assert_int_equal(gt_sysid_init(&sid, NX, NU, NULL), GT_OK);
        assert_int_equal(gt_sysid_set_recon(&sid, &rc), GT_OK);
        record(c, &sid, EPISODES, STEPS, 0.0, seed);
        assert_int_equal(gt_calib_transitions(c), sid.transitions);
        assert_int_equal(gt_calib_samples(c), EPISODES * STEPS);
        gt_calib_result r;
        assert_int_equal(gt_calib_run(c, &r), GT_OK);
        print_message("seed %d: factor %.3f unclamped %.3f coverage at 1 %.3f (h %d)\n", (int)seed,
                      r.factor, r.factor_unclamped, r.coverage_raw, r.worst_horizon);
        assert_int_equal(r.folds, EPISODES);
        assert_int_equal(r.horizon, GT_CALIB_DEFAULT_HORIZON);
        assert_true(r.predictions > 200);
        assert_true(r.factor >= 1.0 && r.factor < 1.3);
        assert_true(r.coverage_raw > 0.8);
        assert_true(r.factor_unclamped <= 1.0 && r.factor_unclamped >= GT_CALIB_MIN_FACTOR);
        gt_calib_reset(c);
        record(c, NULL, EPISODES, STEPS, 0.5, seed);
        assert_int_equal(gt_calib_run(c, &r), GT_OK);
        print_message("seed %d, half-tick lag: factor %.3f coverage at 1 %.3f\n", (int)seed, r.factor,
                      r.coverage_raw);
        assert_true(r.factor >= 1.0 && r.factor < 1.3);
    }
    gt_calib_destroy(c);
}

/* Measured (seeds 1..4): factor 9.9..11.8 with a 0.2 s actuator lag (0.05 per tick). */
static void test_a_rebuilt_log_with_an_unmodelled_actuator_lag_gets_a_factor_well_above_one(void **state) {
    (void)state;
    gt_calib *c = make(5000);
    for (uint64_t seed = 1; seed <= 4; ++seed) {
        gt_calib_reset(c);
        record(c, NULL, EPISODES, STEPS, 0.05, seed);
        gt_calib_result r;
        assert_int_equal(gt_calib_run(c, &r), GT_OK);
        print_message("seed %d: factor %.3f coverage %.3f -> %.3f (h %d)\n", (int)seed, r.factor,
                      r.coverage_raw, r.coverage, r.worst_horizon);
        assert_int_equal(r.capped, 0);
        assert_true(r.factor > 4.0);
        assert_true(r.factor_unclamped == r.factor);
        assert_true(r.coverage_raw < 0.8);
        assert_true(r.worst_horizon > 1);
    }
    gt_calib_destroy(c);
}

static void test_one_long_rebuilt_episode_is_cut_into_blocks(void **state) {
    (void)state;
    gt_calib *c = make(5000);
    record(c, NULL, 1, 2000, 0.05, 7);
    gt_calib_result r;
    assert_int_equal(gt_calib_run(c, &r), GT_OK);
    assert_int_equal(r.folds, GT_CALIB_DEFAULT_FOLDS);
    assert_true(r.factor > 3.0);
    gt_calib_destroy(c);
}

/* Samples without a reconstruction are the transitions between them: the same calibration. */
static void test_samples_at_face_value_calibrate_as_their_transitions(void **state) {
    (void)state;
    gt_status st;
    gt_calib *cs = gt_calib_create(NX, NU, 5000, NULL, &st), *ct = gt_calib_create(NX, NU, 5000, NULL, &st);
    assert_non_null(cs);
    assert_non_null(ct);
    record(cs, NULL, EPISODES, 300, 0.05, 6);
    assert_int_equal(gt_calib_transitions(cs), EPISODES * 299);
    for (int e = 0; e < EPISODES; ++e) {
        for (int t = 0; t + 1 < 300; ++t) {
            const double *x = logx + (e * 300 + t) * NX;
            assert_int_equal(gt_calib_add_transition(ct, x, logu + e * 300 + t, x + NX), GT_OK);
        }
        gt_calib_end_episode(ct);
    }
    gt_calib_result a, b;
    assert_int_equal(gt_calib_run(cs, &a), GT_OK);
    assert_int_equal(gt_calib_run(ct, &b), GT_OK);
    assert_true(a.factor > 1.0);
    assert_true(a.factor == b.factor && a.coverage_raw == b.coverage_raw && a.predictions == b.predictions);
    gt_calib_destroy(ct);
    gt_calib_destroy(cs);
}

static void test_run_on_samples_is_deterministic_and_does_not_allocate(void **state) {
    (void)state;
    gt_calib *c = make(5000);
    record(c, NULL, EPISODES, 300, 0.05, 4);
    gt_calib_result r1, r2;
#if COUNT_ALLOCS
    g_allocs = 0;
    g_counting = 1;
#endif
    gt_status a = gt_calib_run(c, &r1), b = gt_calib_run(c, &r2);
#if COUNT_ALLOCS
    g_counting = 0;
    assert_int_equal(g_allocs, 0);
#endif
    assert_int_equal(a, GT_OK);
    assert_int_equal(b, GT_OK);
    assert_true(r1.factor == r2.factor && r1.factor_unclamped == r2.factor_unclamped);
    gt_calib_destroy(c);
}

static void test_bad_samples_and_mixed_data_are_refused(void **state) {
    (void)state;
    gt_calib *c = make(20);
    double x[2] = {0, NAN}, u[1] = {0}, xn[2] = {0, 0};
    assert_int_equal(gt_calib_add_sample(c, x, u), GT_E_NOT_FINITE);
    assert_non_null(strstr(gt_calib_message(c), "non-finite"));
    assert_int_equal(gt_calib_add_sample(NULL, x, u), GT_E_INVALID_ARG);
    x[1] = 0;
    for (int i = 0; i < 20; ++i) {
        x[0] = i * STEP;
        assert_int_equal(gt_calib_add_sample(c, x, u), GT_OK);
    }
    assert_int_equal(gt_calib_add_sample(c, x, u), GT_E_CAPACITY);
    assert_non_null(strstr(gt_calib_message(c), "samples"));
    assert_int_equal(gt_calib_add_transition(c, x, u, xn), GT_E_STATE);
    gt_calib_result r;
    assert_int_equal(gt_calib_run(c, &r), GT_E_DATA);  /* too few to fit a fold */
    assert_true(strlen(gt_calib_message(c)) > 0);
    gt_calib_reset(c);
    assert_int_equal(gt_calib_samples(c), 0);
    assert_int_equal(gt_calib_add_transition(c, x, u, xn), GT_OK);
    assert_int_equal(gt_calib_add_sample(c, x, u), GT_E_STATE);
    gt_sysid_recon rc;
    gt_sysid_recon_default(&rc, NX, DT);
    rc.smooth_len = GT_SYSID_MAX_SMOOTH_LEN + 1;
    assert_int_equal(gt_calib_set_recon(c, &rc), GT_E_INVALID_ARG);
    assert_non_null(strstr(gt_calib_message(c), "smooth_len"));
    rc.smooth_len = 4;
    rc.velocity_of[1] = 1;
    assert_int_equal(gt_calib_set_recon(c, &rc), GT_E_INVALID_ARG);
    assert_non_null(strstr(gt_calib_message(c), "velocity_of"));
    assert_int_equal(gt_calib_set_recon(c, NULL), GT_OK);
    gt_calib_destroy(c);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_prefiltered_transitions_are_the_ones_the_regression_uses),
        cmocka_unit_test(test_a_rebuilt_log_of_the_models_own_class_calibrates_to_about_one),
        cmocka_unit_test(test_a_rebuilt_log_with_an_unmodelled_actuator_lag_gets_a_factor_well_above_one),
        cmocka_unit_test(test_one_long_rebuilt_episode_is_cut_into_blocks),
        cmocka_unit_test(test_samples_at_face_value_calibrate_as_their_transitions),
        cmocka_unit_test(test_run_on_samples_is_deterministic_and_does_not_allocate),
        cmocka_unit_test(test_bad_samples_and_mixed_data_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
