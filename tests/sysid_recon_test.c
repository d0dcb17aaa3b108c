/* gt_sysid on encoder logs: velocities rebuilt from quantised angles against the logged
 * (low-passed) velocities at face value, the data checks that name what a log lacks, and the
 * closed loop through the rig's velocity filter. The plant is a continuous-time damped
 * oscillator θ̈ = −ω²θ − cθ̇ + b·u under zero-order-held input, integrated with RK4 at 100
 * sub-steps per tick; its exact discretisation is the reference. */
#define _GNU_SOURCE
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "gaintune/gt_lqr.h"
#include "gaintune/gt_sysid.h"

#include "alloc_count.h"

enum { NX = 2, NU = 1, TMAX = 4000 };
static const double W2 = 100.0, C = 2.0, BU = 50.0, DT = 0.01;
static const double STEP = 2.0 * M_PI / 2048.0; /* encoder resolution */
static double xs[TMAX * NX], us[TMAX * NU];

static void deriv(const double *x, double u, double *dx) {
    dx[0] = x[1];
    dx[1] = -W2 * x[0] - C * x[1] + BU * u;
}

static void step(double *x, double u) {
    const int n = 100;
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

/* Exact discretisation by the same integrator on the basis vectors. */
static void reference(double *A, double *B) {
    for (int j = 0; j < NX; ++j) {
        double x[2] = {j == 0, j == 1};
        step(x, 0);
        A[0 * NX + j] = x[0], A[1 * NX + j] = x[1];
    }
    double x[2] = {0, 0};
    step(x, 1);
    B[0] = x[0], B[1] = x[1];
}

/* One logged episode of T ticks as a rig records it: the angle through the encoder, the
 * velocity the rig's 20 Hz low-pass of the differenced counts, u ~ N(0, amp²) clipped. */
static void record(gt_rng *r, long T, double amp, double clip) {
    double x[2] = {0, 0}, v = 0, qprev = 0;
    const double a = 1 - exp(-2 * M_PI * 20 * DT);
    for (long t = 0; t < T; ++t) {
        const double q = nearbyint(x[0] / STEP) * STEP;
        if (t > 0) v += a * ((q - qprev) / DT - v);
        qprev = q;
        xs[t * NX] = q;
        xs[t * NX + 1] = v;
        double u = amp * gt_rng_normal(r);
        if (u > clip) u = clip;
        if (u < -clip) u = -clip;
        us[t] = u;
        step(x, u);
    }
}

/* Largest relative error of the MAP against the reference over the entries of A and of B
 * above 1 % of the largest (each matrix on its own). */
static double max_rel_error(const gt_sysid_post *p) {
    double A[4], B[2], Ar[4], Br[2], e[6];
    int n = 0;
    gt_sysid_map(p, A, B);
    reference(Ar, Br);
    double am = 0, bm = 0;
    for (int i = 0; i < 4; ++i) am = fmax(am, fabs(Ar[i]));
    for (int i = 0; i < 2; ++i) bm = fmax(bm, fabs(Br[i]));
    for (int i = 0; i < 4; ++i)
        if (fabs(Ar[i]) > 0.01 * am) e[n++] = fabs(A[i] - Ar[i]) / fabs(Ar[i]);
    for (int i = 0; i < 2; ++i)
        if (fabs(Br[i]) > 0.01 * bm) e[n++] = fabs(B[i] - Br[i]) / fabs(Br[i]);
    double worst = 0;
    for (int i = 0; i < n; ++i) worst = fmax(worst, e[i]);
    return worst;
}

static gt_status identify(int recon, long episodes, long T, double amp, double clip,
                          gt_sysid_post *p, gt_sysid *s) {
    gt_rng r;
    gt_rng_seed(&r, 5);
    assert_int_equal(gt_sysid_init(s, NX, NU, NULL), GT_OK);
    if (recon) {
        gt_sysid_recon rc;
        gt_sysid_recon_default(&rc, NX, DT);
        assert_int_equal(gt_sysid_set_recon(s, &rc), GT_OK);
    }
    for (long e = 0; e < episodes; ++e) {
        record(&r, T, amp, clip);
        assert_int_equal(gt_sysid_add_episode(s, xs, us, T), GT_OK);
    }
    return gt_sysid_posterior(s, p);
}

static void test_face_value_filtered_velocities_miss_the_plant_and_rebuilt_ones_find_it(void **st) {
    (void)st;
    gt_sysid s;
    gt_sysid_post p;
    assert_int_equal(identify(0, 3, 300, 1.0, 1e9, &p, &s), GT_OK);
    const double face = max_rel_error(&p);
    assert_int_equal(identify(1, 3, 300, 1.0, 1e9, &p, &s), GT_OK);
    const double rebuilt = max_rel_error(&p);
    print_message("largest relative error: face value %.3f, rebuilt %.4f\n", face, rebuilt);
    assert_true(face > 0.10);
    assert_true(rebuilt < 0.03);
}

static void test_kappa_of_continuous_time_physics_is_one_half(void **st) {
    (void)st;
    gt_rng r;
    gt_rng_seed(&r, 9);
    gt_sysid_recon rc;
    gt_sysid_recon_default(&rc, NX, DT);
    gt_sysid_kappa_est k;
    assert_int_equal(gt_sysid_kappa_init(&k, NX, NU, rc.velocity_of), GT_OK);
    for (int e = 0; e < 3; ++e) {
        record(&r, 300, 1.0, 1e9);
        for (long t = 0; t < 300; ++t) gt_sysid_kappa_add(&k, t == 0, xs + t * NX, us + t);
    }
    double kappa = -1;
    assert_int_equal(gt_sysid_kappa_result(&k, &kappa), GT_OK);
    print_message("kappa %.3f\n", kappa);
    assert_true(fabs(kappa - 0.5) < 0.05);
}

static void expect_data_error(gt_status got, const gt_sysid_post *p, const char *a, const char *b) {
    print_message("%s\n", p->message);
    assert_int_equal(got, GT_E_DATA);
    if (!strstr(p->message, a) || !strstr(p->message, b))
        fail_msg("'%s' lacks '%s' or '%s'", p->message, a, b);
}

static void test_a_log_that_cannot_identify_the_plant_names_what_is_missing(void **st) {
    (void)st;
    gt_sysid s;
    gt_sysid_post p;
    /* too short: 1 episode of 20 ticks leaves 14 rebuilt transitions for 3 regressors */
    expect_data_error(identify(1, 1, 20, 1.0, 1e9, &p, &s), &p, "too little data", "need at least 30");
    /* saturated: N(0, 1) clipped at ±0.3 sits at the clip in ~76 % of the ticks */
    expect_data_error(identify(1, 3, 300, 1.0, 0.3, &p, &s), &p, "u_1 is saturated", "of 885 transitions");
    /* no excitation: 1 mV never moves the encoder off its count; 6 mV by a count or two */
    expect_data_error(identify(1, 3, 300, 1e-3, 1e9, &p, &s), &p, "state x_1 is zero in all 885",
                      "A column 1");
    expect_data_error(identify(1, 3, 300, 6e-3, 1e9, &p, &s), &p, "state x_1 moves by",
                      "quantisation steps");
    /* NaN: refused at the sample, naming the entry */
    assert_int_equal(gt_sysid_init(&s, NX, NU, NULL), GT_OK);
    const double x[2] = {0, NAN}, u[1] = {0};
    assert_int_equal(gt_sysid_add_sample(&s, x, u), GT_E_NOT_FINITE);
    assert_non_null(strstr(s.message, "x_2"));
    assert_int_equal(s.transitions, 0);
}

static void test_a_wrong_velocity_layout_is_named(void **st) {
    (void)st;
    /* claim x_1 is the velocity of x_2: the rebuilt rate does not follow the logged x_1 */
    gt_rng r;
    gt_rng_seed(&r, 5);
    gt_sysid s;
    gt_sysid_post p;
    assert_int_equal(gt_sysid_init(&s, NX, NU, NULL), GT_OK);
    gt_sysid_recon rc;
    gt_sysid_recon_default(&rc, NX, DT);
    rc.velocity_of[0] = 1, rc.velocity_of[1] = -1;
    assert_int_equal(gt_sysid_set_recon(&s, &rc), GT_OK);
    for (int e = 0; e < 3; ++e) {
        record(&r, 300, 1.0, 1e9);
        assert_int_equal(gt_sysid_add_episode(&s, xs, us, 300), GT_OK);
    }
    gt_status got = gt_sysid_posterior(&s, &p);
    assert_int_equal(got, GT_E_DATA);
    print_message("%s\n", p.message);
    assert_non_null(strstr(p.message, "velocity layout"));
}

static void test_filtered_radius_is_the_plain_one_without_filter_and_grows_with_lag(void **st) {
    (void)st;
    double A[4], B[2], K[2];
    reference(A, B);
    const double Q[4] = {1, 0, 0, 0.01}, R[1] = {0.01};
    assert_int_equal(gt_dlqr(NX, NU, A, B, Q, R, K, NULL, NULL), GT_OK);
    const double plain = gt_closed_loop_radius(NX, NU, A, B, K);
    assert_true(fabs(gt_sysid_filtered_radius(NX, NU, A, B, K, NULL, 0.5, DT) - plain) < 1e-12);
    const int vel[2] = {-1, 0};
    /* raw backward difference, then heavier low-passes: the loop loses its margin */
    const double r0 = gt_sysid_filtered_radius(NX, NU, A, B, K, vel, 0.0, DT);
    const double r9 = gt_sysid_filtered_radius(NX, NU, A, B, K, vel, 0.9, DT);
    print_message("rho: true states %.4f, raw difference %.4f, pole 0.9 %.4f\n", plain, r0, r9);
    assert_true(plain < 1 && r0 > plain && r9 > r0);
    assert_true(isnan(gt_sysid_filtered_radius(NX, NU, A, B, K, vel, 1.0, DT)));
}


/* The augmented matrix against the loop itself: plant, the rig's filter recursion and
 * u = −K x̂ run step by step; the growth rate of the state over the last steps is ρ. */
static void test_filtered_radius_is_the_growth_rate_of_the_simulated_loop(void **st) {
    (void)st;
    double A[4], B[2];
    reference(A, B);
    const double K[2] = {3.0, 1.0};
    const int vel[2] = {-1, 0};
    const double pole = 0.7;
    const double rho = gt_sysid_filtered_radius(NX, NU, A, B, K, vel, pole, DT);
    double x[2] = {0.01, -0.2}, v = 0.05, qprev = 0.0, logn = 0;
    const int N = 4000, W = 2000;
    for (int k = 0; k < N; ++k) {
        v = pole * v + (1 - pole) * (x[0] - qprev) / DT;
        qprev = x[0];
        const double u = -(K[0] * x[0] + K[1] * v);
        const double x0 = A[0] * x[0] + A[1] * x[1] + B[0] * u;
        const double x1 = A[2] * x[0] + A[3] * x[1] + B[1] * u;
        x[0] = x0, x[1] = x1;
        /* renormalise the whole loop state (x, last angle, filter) to stay finite */
        const double n = sqrt(x[0] * x[0] + x[1] * x[1] + qprev * qprev + v * v);
        if (k >= N - W) logn += log(n);
        x[0] /= n, x[1] /= n, qprev /= n, v /= n;
    }
    const double rate = exp(logn / W);
    const double plain = gt_closed_loop_radius(NX, NU, A, B, K);
    print_message("rho %.6f (true states %.6f), simulated growth %.6f\n", rho, plain, rate);
    assert_true(fabs(rho - plain) > 5e-3); /* the filter is in the loop */
    assert_true(fabs(rate - rho) < 1e-4);
}

static void test_rebuilding_and_the_posterior_do_not_allocate(void **st) {
    (void)st;
#if COUNT_ALLOCS
    gt_rng r;
    gt_rng_seed(&r, 5);
    record(&r, 900, 1.0, 1e9);
    gt_sysid s;
    gt_sysid_post p;
    gt_sysid_recon rc;
    gt_sysid_recon_default(&rc, NX, DT);
    gt_sysid_kappa_est k;
    double kappa = 0;
    g_allocs = 0;
    g_counting = 1;
    gt_status a = gt_sysid_kappa_init(&k, NX, NU, rc.velocity_of);
    for (long t = 0; t < 900; ++t) gt_sysid_kappa_add(&k, t == 0, xs + t * NX, us + t);
    gt_status b = gt_sysid_kappa_result(&k, &kappa);
    gt_status c = gt_sysid_init(&s, NX, NU, NULL);
    rc.kappa = kappa;
    gt_status d = gt_sysid_set_recon(&s, &rc);
    gt_status e = gt_sysid_add_episode(&s, xs, us, 900);
    gt_status f = gt_sysid_posterior(&s, &p);
    const int vel[2] = {-1, 0};
    const double K[2] = {1, 0.1};
    double rho = gt_sysid_filtered_radius(NX, NU, p.M, p.M + 2, K, vel, 0.5, DT);
    g_counting = 0;
    assert_int_equal(a | b | c | d | e | f, GT_OK);
    assert_true(isfinite(rho));
    assert_int_equal(g_allocs, 0);
#else
    skip();
#endif
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_face_value_filtered_velocities_miss_the_plant_and_rebuilt_ones_find_it),
        cmocka_unit_test(test_kappa_of_continuous_time_physics_is_one_half),
        cmocka_unit_test(test_a_log_that_cannot_identify_the_plant_names_what_is_missing),
        cmocka_unit_test(test_a_wrong_velocity_layout_is_named),
        cmocka_unit_test(test_filtered_radius_is_the_plain_one_without_filter_and_grows_with_lag),
        cmocka_unit_test(test_filtered_radius_is_the_growth_rate_of_the_simulated_loop),
        cmocka_unit_test(test_rebuilding_and_the_posterior_do_not_allocate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
