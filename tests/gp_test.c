/* gt_gp: posterior against offline references, analytic gradients against finite differences,
 * incremental Cholesky, hyperparameter recovery, fantasies (batch suggestions), and bad input. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <math.h>
#include <cmocka.h>
#include "gaintune/gt_gp.h"
#include "data/gp_ref.h"

static gt_gp *ref_gp(gt_gp_kernel kind, int quad) {
    gt_gp_settings s;
    gt_gp_settings_default(&s, REF_D);
    s.kernel = kind;
    s.quadratic_mean = quad;
    for (int k = 0; k < REF_D; ++k) {
        s.lo[k] = ref_lo[k];
        s.hi[k] = ref_hi[k];
        s.mean_c[k] = ref_mc[k];
        s.mean_w[k] = ref_mw[k];
    }
    gt_status st;
    gt_gp *gp = gt_gp_create(&s, &st);
    assert_non_null(gp);
    assert_int_equal(gt_gp_set_hyper(gp, ref_h), GT_OK);
    for (int i = 0; i < REF_N; ++i) assert_int_equal(gt_gp_add(gp, ref_X + i * REF_D, ref_y[i]), GT_OK);
    return gp;
}

static void check_ref(gt_gp_kernel kind, int quad, const double *mu_ref, const double *var_ref, double lml_ref) {
    gt_gp *gp = ref_gp(kind, quad);
    for (int j = 0; j < REF_M; ++j) {
        double mu, var;
        assert_int_equal(gt_gp_predict(gp, ref_Xs + j * REF_D, &mu, &var, NULL, NULL), GT_OK);
        assert_true(fabs(mu - mu_ref[j]) < 1e-10);
        assert_true(fabs(var - var_ref[j]) < 1e-10);
    }
    double lml;
    assert_int_equal(gt_gp_log_evidence(gp, ref_h, 0, &lml, NULL), GT_OK);
    assert_true(fabs(lml - lml_ref) < 1e-9);
    gt_gp_destroy(gp);
}

static void test_posterior_matches_reference_se(void **state) {
    (void)state;
    check_ref(GT_GP_SE_ARD, 0, ref_mu_se, ref_var_se, ref_lml_se[0]);
}
static void test_posterior_matches_reference_matern52(void **state) {
    (void)state;
    check_ref(GT_GP_MATERN52_ARD, 0, ref_mu_m52, ref_var_m52, ref_lml_m52[0]);
}
static void test_posterior_matches_reference_with_quadratic_mean(void **state) {
    (void)state;
    check_ref(GT_GP_SE_ARD, 1, ref_mu_se_quad, ref_var_se_quad, ref_lml_se_quad[0]);
    check_ref(GT_GP_MATERN52_ARD, 1, ref_mu_m52_quad, ref_var_m52_quad, ref_lml_m52_quad[0]);
}

static void test_log_evidence_gradient_matches_finite_differences(void **state) {
    (void)state;
    for (int kind = 0; kind < 2; ++kind)
        for (int prior = 0; prior < 2; ++prior) {
            gt_gp *gp = ref_gp((gt_gp_kernel)kind, 1);
            double h[REF_D + 2], g[REF_D + 2], v;
            memcpy(h, ref_h, sizeof h);
            h[0] = log(0.15); /* a point away from the set hyperparameters */
            h[REF_D + 1] = log(0.3);
            assert_int_equal(gt_gp_log_evidence(gp, h, prior, &v, g), GT_OK);
            for (int j = 0; j < REF_D + 2; ++j) {
                double hp[REF_D + 2], hm[REF_D + 2], vp, vm, e = 1e-6;
                memcpy(hp, h, sizeof h);
                memcpy(hm, h, sizeof h);
                hp[j] += e;
                hm[j] -= e;
                assert_int_equal(gt_gp_log_evidence(gp, hp, prior, &vp, NULL), GT_OK);
                assert_int_equal(gt_gp_log_evidence(gp, hm, prior, &vm, NULL), GT_OK);
                double fd = (vp - vm) / (2 * e);
                assert_true(fabs(g[j] - fd) < 1e-6 * (1 + fabs(fd)));
            }
            gt_gp_destroy(gp);
        }
}

static void test_posterior_gradients_match_finite_differences(void **state) {
    (void)state;
    for (int kind = 0; kind < 2; ++kind)
        for (int quad = 0; quad < 2; ++quad) {
            gt_gp *gp = ref_gp((gt_gp_kernel)kind, quad);
            for (int j = 0; j < REF_M; ++j) {
                const double *x = ref_Xs + j * REF_D;
                double mu, var, dmu[REF_D], dvar[REF_D];
                assert_int_equal(gt_gp_predict(gp, x, &mu, &var, dmu, dvar), GT_OK);
                for (int q = 0; q < REF_D; ++q) {
                    double xp[REF_D], xm[REF_D], mp, vp, mm, vm, e = 1e-6 * (ref_hi[q] - ref_lo[q]);
                    memcpy(xp, x, sizeof xp);
                    memcpy(xm, x, sizeof xm);
                    xp[q] += e;
                    xm[q] -= e;
                    assert_int_equal(gt_gp_predict(gp, xp, &mp, &vp, NULL, NULL), GT_OK);
                    assert_int_equal(gt_gp_predict(gp, xm, &mm, &vm, NULL, NULL), GT_OK);
                    double fm = (mp - mm) / (2 * e), fv = (vp - vm) / (2 * e);
                    assert_true(fabs(dmu[q] - fm) < 1e-6 * (1 + fabs(fm)));
                    assert_true(fabs(dvar[q] - fv) < 1e-6 * (1 + fabs(fv)));
                }
            }
            gt_gp_destroy(gp);
        }
}

/* The kernel's own derivative (r² → k) is checked through a one-point GP: μ(x) = k(x, x0) α. */
static void test_kernel_gradient_matches_finite_differences_near_and_at_zero_distance(void **state) {
    (void)state;
    for (int kind = 0; kind < 2; ++kind) {
        gt_gp_settings s;
        gt_gp_settings_default(&s, 2);
        s.kernel = (gt_gp_kernel)kind;
        gt_status st;
        gt_gp *gp = gt_gp_create(&s, &st);
        double x0[2] = {0.5, 0.5};
        assert_int_equal(gt_gp_add(gp, x0, 1.0), GT_OK);
        double mu, dmu[2];
        assert_int_equal(gt_gp_predict(gp, x0, &mu, NULL, dmu, NULL), GT_OK);
        assert_true(dmu[0] == 0 && dmu[1] == 0 && isfinite(mu));
        double pts[3][2] = {{0.5 + 1e-4, 0.5}, {0.6, 0.45}, {0.9, 0.1}};
        for (int p = 0; p < 3; ++p)
            for (int q = 0; q < 2; ++q) {
                double xp[2] = {pts[p][0], pts[p][1]}, xm[2] = {pts[p][0], pts[p][1]}, mp, mm, e = 1e-7;
                xp[q] += e;
                xm[q] -= e;
                assert_int_equal(gt_gp_predict(gp, pts[p], &mu, NULL, dmu, NULL), GT_OK);
                assert_int_equal(gt_gp_predict(gp, xp, &mp, NULL, NULL, NULL), GT_OK);
                assert_int_equal(gt_gp_predict(gp, xm, &mm, NULL, NULL, NULL), GT_OK);
                assert_true(fabs(dmu[q] - (mp - mm) / (2 * e)) < 1e-5 * (1 + fabs(dmu[q])));
            }
        gt_gp_destroy(gp);
    }
}

static void test_incremental_cholesky_equals_a_full_factorisation(void **state) {
    (void)state;
    gt_gp *inc = ref_gp(GT_GP_MATERN52_ARD, 0); /* hyperparameters set first, points added one by one */
    gt_gp_settings s;
    gt_gp_settings_default(&s, REF_D);
    for (int k = 0; k < REF_D; ++k) { s.lo[k] = ref_lo[k]; s.hi[k] = ref_hi[k]; }
    gt_status st;
    gt_gp *full = gt_gp_create(&s, &st);
    for (int i = 0; i < REF_N; ++i) assert_int_equal(gt_gp_add(full, ref_X + i * REF_D, ref_y[i]), GT_OK);
    assert_int_equal(gt_gp_set_hyper(full, ref_h), GT_OK); /* O(n³) from scratch */
    for (int j = 0; j < REF_M; ++j) {
        double m1, v1, m2, v2;
        assert_int_equal(gt_gp_predict(inc, ref_Xs + j * REF_D, &m1, &v1, NULL, NULL), GT_OK);
        assert_int_equal(gt_gp_predict(full, ref_Xs + j * REF_D, &m2, &v2, NULL, NULL), GT_OK);
        assert_true(fabs(m1 - m2) < 1e-13 && fabs(v1 - v2) < 1e-13);
    }
    gt_gp_destroy(inc);
    gt_gp_destroy(full);
}

/* Draws y ~ GP(0, SE(λ)) + noise at n random points with a hand-written Cholesky. */
static void sample_gp(int n, int d, const double *ls, double noise, uint64_t seed, double *X, double *y) {
    static double K[120 * 120];
    gt_rng r;
    gt_rng_seed(&r, seed);
    for (int i = 0; i < n * d; ++i) X[i] = gt_rng_uniform(&r);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j <= i; ++j) {
            double r2 = 0;
            for (int k = 0; k < d; ++k) r2 += pow((X[i * d + k] - X[j * d + k]) / ls[k], 2);
            K[i * n + j] = exp(-0.5 * r2) + (i == j ? noise * noise + 1e-10 : 0);
        }
    for (int i = 0; i < n; ++i)
        for (int j = 0; j <= i; ++j) {
            double s = K[i * n + j];
            for (int k = 0; k < j; ++k) s -= K[i * n + k] * K[j * n + k];
            K[i * n + j] = i == j ? sqrt(s) : s / K[j * n + j];
        }
    double z[120];
    for (int i = 0; i < n; ++i) z[i] = gt_rng_normal(&r);
    for (int i = 0; i < n; ++i) {
        y[i] = 0;
        for (int k = 0; k <= i; ++k) y[i] += K[i * n + k] * z[k];
    }
}

static void test_fit_recovers_a_known_lengthscale(void **state) {
    (void)state;
    enum { N = 100, DD = 2 };
    static double X[N * DD], y[N];
    double ls_true[DD] = {0.15, 3.0}; /* dim 1 nearly irrelevant */
    sample_gp(N, DD, ls_true, 0.02, 11, X, y);
    gt_gp_settings s;
    gt_gp_settings_default(&s, DD);
    s.kernel = GT_GP_SE_ARD;
    gt_status st;
    gt_gp *gp = gt_gp_create(&s, &st);
    for (int i = 0; i < N; ++i) assert_int_equal(gt_gp_add(gp, X + i * DD, y[i]), GT_OK);
    gt_gp_fit_settings f;
    gt_gp_fit_settings_default(&f);
    f.random_starts = 3;
    f.max_evals = 200;
    gt_rng r;
    gt_rng_seed(&r, 1);
    double before, after, h[DD + 2], ls[DD];
    gt_gp_hyper(gp, h);
    assert_int_equal(gt_gp_log_evidence(gp, h, 1, &before, NULL), GT_OK);
    assert_int_equal(gt_gp_fit(gp, &f, &r), GT_OK);
    gt_gp_hyper(gp, h);
    assert_int_equal(gt_gp_log_evidence(gp, h, 1, &after, NULL), GT_OK);
    assert_true(after > before);
    gt_gp_lengthscales(gp, ls);
    print_message("fitted lengthscales %g %g (true %g %g)\n", ls[0], ls[1], ls_true[0], ls_true[1]);
    assert_true(ls[0] > ls_true[0] / 1.5 && ls[0] < ls_true[0] * 1.5);
    assert_true(ls[1] > 1.0);
    gt_gp_destroy(gp);
}

static void test_non_positive_pivot_is_an_error_and_changes_nothing(void **state) {
    (void)state;
    gt_gp *gp = ref_gp(GT_GP_SE_ARD, 0);
    double h[REF_D + 2];
    memcpy(h, ref_h, sizeof h);
    h[REF_D + 1] = -40; /* σ_n² = e^-80: a duplicate point makes K singular */
    assert_int_equal(gt_gp_set_hyper(gp, h), GT_OK);
    double mu0, v0, mu1, v1;
    assert_int_equal(gt_gp_predict(gp, ref_Xs, &mu0, &v0, NULL, NULL), GT_OK);
    assert_int_equal(gt_gp_add(gp, ref_X, 0.3), GT_E_NOT_PD);
    assert_int_equal(gt_gp_count(gp), REF_N);
    assert_int_equal(gt_gp_predict(gp, ref_Xs, &mu1, &v1, NULL, NULL), GT_OK);
    assert_true(mu0 == mu1 && v0 == v1 && isfinite(mu1));
    gt_gp_destroy(gp);
}

static void test_bad_input_is_rejected_and_changes_nothing(void **state) {
    (void)state;
    gt_gp *gp = ref_gp(GT_GP_MATERN52_ARD, 0);
    double x[REF_D] = {0, 0.1, NAN}, mu0, mu1;
    assert_int_equal(gt_gp_predict(gp, ref_Xs, &mu0, NULL, NULL, NULL), GT_OK);
    assert_int_equal(gt_gp_add(gp, x, 1.0), GT_E_NOT_FINITE);
    assert_int_equal(gt_gp_add(gp, ref_X, INFINITY), GT_E_NOT_FINITE);
    assert_int_equal(gt_gp_predict(gp, x, &mu1, NULL, NULL, NULL), GT_E_NOT_FINITE);
    double h[REF_D + 2] = {0, 0, NAN, 0, 0};
    assert_int_equal(gt_gp_set_hyper(gp, h), GT_E_NOT_FINITE);
    double blo[REF_D] = {0, 0, 0}, bhi[REF_D] = {1, 0, 1};
    assert_int_equal(gt_gp_set_box(gp, blo, bhi), GT_E_INVALID_ARG);
    assert_int_equal(gt_gp_count(gp), REF_N);
    assert_int_equal(gt_gp_predict(gp, ref_Xs, &mu1, NULL, NULL, NULL), GT_OK);
    assert_true(mu0 == mu1);
    gt_gp_destroy(gp);
    gt_gp_settings s;
    gt_status st = GT_OK;
    const char *why;
    gt_gp_settings_default(&s, GT_MAX_DIM + 1);
    assert_null(gt_gp_create(&s, &st));
    assert_int_equal(st, GT_E_DIMENSION);
    gt_gp_settings_default(&s, 2);
    s.noise_sd = 10;
    assert_int_equal(gt_gp_settings_validate(&s, &why), GT_E_INVALID_ARG);
    assert_true(strstr(why, "noise_sd") != NULL);
}

static void test_box_change_keeps_the_model_in_raw_coordinates(void **state) {
    (void)state;
    gt_gp *gp = ref_gp(GT_GP_SE_ARD, 0);
    double mu0, v0, mu1, v1, lo[REF_D], hi[REF_D];
    assert_int_equal(gt_gp_predict(gp, ref_Xs, &mu0, &v0, NULL, NULL), GT_OK);
    for (int k = 0; k < REF_D; ++k) { lo[k] = ref_lo[k] - 0.3; hi[k] = ref_hi[k] + 0.7; }
    assert_int_equal(gt_gp_set_box(gp, lo, hi), GT_OK);
    assert_int_equal(gt_gp_predict(gp, ref_Xs, &mu1, &v1, NULL, NULL), GT_OK);
    assert_true(fabs(mu0 - mu1) < 1e-10 && fabs(v0 - v1) < 1e-10);
    gt_gp_destroy(gp);
}


/* Fantasies (kriging believer): the target is the posterior mean, so only the variance moves. */
static void test_a_fantasy_keeps_the_mean_and_has_the_variance_of_a_real_point(void **state) {
    (void)state;
    gt_gp *gp = ref_gp(GT_GP_MATERN52_ARD, 1);
    gt_gp *real = ref_gp(GT_GP_MATERN52_ARD, 1);
    const double *xf = ref_Xs; /* the fantasy sits at the first test point */
    assert_int_equal(gt_gp_fantasy_add(gp, xf), GT_OK);
    assert_int_equal(gt_gp_fantasy_count(gp), 1);
    assert_int_equal(gt_gp_add(real, xf, 0.123), GT_OK); /* the variance does not depend on y */
    assert_int_equal(gt_gp_set_hyper(real, ref_h), GT_OK);
    gt_gp *plain = ref_gp(GT_GP_MATERN52_ARD, 1);
    for (int j = 0; j < REF_M; ++j) {
        const double *x = ref_Xs + j * REF_D;
        double mu0, v0, dm0[REF_D], mu, v, dm[REF_D], mur, vr;
        assert_int_equal(gt_gp_predict(plain, x, &mu0, &v0, dm0, NULL), GT_OK);
        assert_int_equal(gt_gp_predict(gp, x, &mu, &v, dm, NULL), GT_OK);
        assert_int_equal(gt_gp_predict(real, x, &mur, &vr, NULL, NULL), GT_OK);
        assert_memory_equal(&mu, &mu0, sizeof mu);
        assert_memory_equal(dm, dm0, sizeof dm);
        assert_true(v <= v0);
        assert_true(fabs(v - vr) < 1e-12);
        if (j == 0) { /* at the fantasy: v0 σn² / (v0 + σn²) */
            double h[REF_D + 2];
            gt_gp_hyper(gp, h);
            double sn2 = exp(2 * h[REF_D + 1]);
            assert_true(fabs(v - v0 * sn2 / (v0 + sn2)) < 1e-10 * (1 + v0));
            assert_true(v < 0.5 * v0);
        }
    }
    gt_gp_destroy(gp);
    gt_gp_destroy(real);
    gt_gp_destroy(plain);
}

static void test_variance_gradient_with_fantasies_matches_finite_differences(void **state) {
    (void)state;
    gt_gp *gp = ref_gp(GT_GP_SE_ARD, 0);
    assert_int_equal(gt_gp_fantasy_add(gp, ref_Xs), GT_OK);
    assert_int_equal(gt_gp_fantasy_add(gp, ref_Xs + REF_D), GT_OK);
    for (int j = 2; j < REF_M; ++j) {
        const double *x = ref_Xs + j * REF_D;
        double var, dvar[REF_D];
        assert_int_equal(gt_gp_predict(gp, x, NULL, &var, NULL, dvar), GT_OK);
        for (int q = 0; q < REF_D; ++q) {
            double xp[REF_D], xm[REF_D], vp, vm, e = 1e-6 * (ref_hi[q] - ref_lo[q]);
            memcpy(xp, x, sizeof xp);
            memcpy(xm, x, sizeof xm);
            xp[q] += e;
            xm[q] -= e;
            assert_int_equal(gt_gp_predict(gp, xp, NULL, &vp, NULL, NULL), GT_OK);
            assert_int_equal(gt_gp_predict(gp, xm, NULL, &vm, NULL, NULL), GT_OK);
            double fv = (vp - vm) / (2 * e);
            assert_true(fabs(dvar[q] - fv) < 1e-6 * (1 + fabs(fv)));
        }
    }
    gt_gp_destroy(gp);
}

static void test_clearing_fantasies_restores_the_gp_bit_for_bit(void **state) {
    (void)state;
    gt_gp *gp = ref_gp(GT_GP_MATERN52_ARD, 0);
    gt_gp *never = ref_gp(GT_GP_MATERN52_ARD, 0);
    for (int j = 0; j < 3; ++j) assert_int_equal(gt_gp_fantasy_add(gp, ref_Xs + j * REF_D), GT_OK);
    gt_gp_fantasy_clear(gp);
    assert_int_equal(gt_gp_fantasy_count(gp), 0);
    for (int round = 0; round < 2; ++round) {
        for (int j = 0; j < REF_M; ++j) {
            double a[2 + 2 * REF_D], b[2 + 2 * REF_D];
            const double *x = ref_Xs + j * REF_D;
            assert_int_equal(gt_gp_predict(gp, x, &a[0], &a[1], a + 2, a + 2 + REF_D), GT_OK);
            assert_int_equal(gt_gp_predict(never, x, &b[0], &b[1], b + 2, b + 2 + REF_D), GT_OK);
            assert_memory_equal(a, b, sizeof a);
        }
        /* then real data on top of the dropped fantasy rows: still the same model */
        for (int j = 0; j < 2; ++j) assert_int_equal(gt_gp_fantasy_add(gp, ref_Xs + (j + 3) * REF_D), GT_OK);
        double x[REF_D] = {0.21, -0.4, 0.33};
        assert_int_equal(gt_gp_add(gp, x, 0.7), GT_OK); /* drops the fantasies first */
        assert_int_equal(gt_gp_fantasy_count(gp), 0);
        assert_int_equal(gt_gp_add(never, x, 0.7), GT_OK);
    }
    gt_gp_destroy(gp);
    gt_gp_destroy(never);
}

static void test_fantasies_are_bounded_and_checked(void **state) {
    (void)state;
    gt_gp *gp = ref_gp(GT_GP_SE_ARD, 0);
    double bad[REF_D] = {0.1, NAN, 0.2};
    assert_int_equal(gt_gp_fantasy_add(gp, bad), GT_E_NOT_FINITE);
    assert_int_equal(gt_gp_fantasy_add(gp, NULL), GT_E_INVALID_ARG);
    for (int i = 0; i < GT_MAX_PENDING; ++i) {
        double x[REF_D] = {0.05 * i, 0.1, -0.05 * i};
        assert_int_equal(gt_gp_fantasy_add(gp, x), GT_OK);
    }
    assert_int_equal(gt_gp_fantasy_add(gp, ref_Xs), GT_E_CAPACITY);
    assert_int_equal(gt_gp_fantasy_count(gp), GT_MAX_PENDING);
    assert_int_equal(gt_gp_set_hyper(gp, ref_h), GT_OK); /* a refactorisation drops them */
    assert_int_equal(gt_gp_fantasy_count(gp), 0);
    gt_gp_destroy(gp);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_posterior_matches_reference_se),
        cmocka_unit_test(test_posterior_matches_reference_matern52),
        cmocka_unit_test(test_posterior_matches_reference_with_quadratic_mean),
        cmocka_unit_test(test_log_evidence_gradient_matches_finite_differences),
        cmocka_unit_test(test_posterior_gradients_match_finite_differences),
        cmocka_unit_test(test_kernel_gradient_matches_finite_differences_near_and_at_zero_distance),
        cmocka_unit_test(test_incremental_cholesky_equals_a_full_factorisation),
        cmocka_unit_test(test_fit_recovers_a_known_lengthscale),
        cmocka_unit_test(test_non_positive_pivot_is_an_error_and_changes_nothing),
        cmocka_unit_test(test_bad_input_is_rejected_and_changes_nothing),
        cmocka_unit_test(test_box_change_keeps_the_model_in_raw_coordinates),
        cmocka_unit_test(test_a_fantasy_keeps_the_mean_and_has_the_variance_of_a_real_point),
        cmocka_unit_test(test_variance_gradient_with_fantasies_matches_finite_differences),
        cmocka_unit_test(test_clearing_fantasies_restores_the_gp_bit_for_bit),
        cmocka_unit_test(test_fantasies_are_bounded_and_checked),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
