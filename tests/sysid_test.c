/* gt_sysid: MNIW regression on data simulated from a known linear system. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <cmocka.h>

#include "gaintune/gt_sysid.h"

#include "alloc_count.h"

enum { NX = 3, NU = 2, D = NX + NU, TMAX = 20000 };
static const double A_true[NX * NX] = {0.9, 0.2, 0.0, -0.1, 0.8, 0.3, 0.05, 0.0, 0.7};
static const double B_true[NX * NU] = {1.0, 0.0, 0.5, -0.4, 0.0, 0.8};
static double xs[TMAX * NX], us[TMAX * NU];

/* One episode from x0 = 0 with u ~ N(0, 1) and process noise N(0, sigma^2). */
static void simulate_from(gt_rng *r, long T, double sigma, double x0) {
    for (int i = 0; i < NX; ++i) xs[i] = x0 + gt_rng_normal(r);
    for (long t = 0; t < T; ++t) {
        for (int j = 0; j < NU; ++j) us[t * NU + j] = gt_rng_normal(r);
        if (t + 1 == T) break;
        for (int i = 0; i < NX; ++i) {
            double v = sigma * gt_rng_normal(r);
            for (int k = 0; k < NX; ++k) v += A_true[i * NX + k] * xs[t * NX + k];
            for (int j = 0; j < NU; ++j) v += B_true[i * NU + j] * us[t * NU + j];
            xs[(t + 1) * NX + i] = v;
        }
    }
}

static void simulate(gt_rng *r, long T, double sigma) { simulate_from(r, T, sigma, 0.0); }

static gt_sysid_post post;

static void identify(long episodes, long T, double sigma, uint64_t seed) {
    gt_sysid s;
    gt_rng r;
    gt_rng_seed(&r, seed);
    assert_int_equal(gt_sysid_init(&s, NX, NU, NULL), GT_OK);
    for (long e = 0; e < episodes; ++e) {
        simulate(&r, T, sigma);
        assert_int_equal(gt_sysid_add_episode(&s, xs, us, T), GT_OK);
    }
    assert_int_equal(s.transitions, episodes * (T - 1));
    gt_status st = gt_sysid_posterior(&s, &post);
    if (st != GT_OK) print_error("%s\n", post.message);
    assert_int_equal(st, GT_OK);
}

static double truth(int i, int j) { return j < NX ? A_true[i * NX + j] : B_true[i * NU + j - NX]; }

static void test_true_model_lies_within_three_sigma_of_the_posterior(void **state) {
    (void)state;
    identify(5, 200, 0.1, 11);
    int inside = 0;
    for (int i = 0; i < NX; ++i)
        for (int j = 0; j < D; ++j) {
            double z = fabs(post.M[i * D + j] - truth(i, j)) / post.std[i * D + j];
            assert_true(z < 3.0);
            inside += z < 1.0;
        }
    /* and the band is not uselessly wide: about 68 % of 15 entries within 1 sigma */
    assert_true(inside >= 6);
    /* noise covariance estimate near sigma^2 I */
    for (int i = 0; i < NX; ++i) assert_true(fabs(post.Sigma_mean[i * NX + i] - 0.01) < 0.002);
}

/* The posterior satisfies its defining identities on the raw data (M0 = 0, V0 = v I, Psi0 = psi I):
 * normal equations (ZᵀZ + I/v) M_Nᵀ = ZᵀY and
 * Psi_N = Psi0 + (Y − Z M_Nᵀ)ᵀ(Y − Z M_Nᵀ) + M_N M_Nᵀ / v,  nu_N = nx + 2 + T. */
static void test_posterior_satisfies_the_mniw_identities_on_raw_data(void **state) {
    (void)state;
    gt_sysid s;
    gt_rng r;
    gt_rng_seed(&r, 31);
    gt_sysid_settings set;
    gt_sysid_settings_default(&set);
    set.prior_v = 0.5; /* a strong prior, so the V0 terms matter */
    set.prior_psi = 0.3;
    assert_int_equal(gt_sysid_init(&s, NX, NU, &set), GT_OK);
    const long T = 60;
    simulate(&r, T, 0.2);
    assert_int_equal(gt_sysid_add_episode(&s, xs, us, T), GT_OK);
    gt_sysid_post p;
    assert_int_equal(gt_sysid_posterior(&s, &p), GT_OK);
    double lhs[D * NX] = {0}, rhs[D * NX] = {0}, psi[NX * NX] = {0};
    for (long t = 0; t + 1 < T; ++t) {
        double z[D], e[NX];
        for (int i = 0; i < NX; ++i) z[i] = xs[t * NX + i];
        for (int j = 0; j < NU; ++j) z[NX + j] = us[t * NU + j];
        for (int i = 0; i < NX; ++i) {
            double pred = 0;
            for (int k = 0; k < D; ++k) pred += p.M[i * D + k] * z[k];
            e[i] = xs[(t + 1) * NX + i] - pred;
        }
        for (int a = 0; a < D; ++a)
            for (int i = 0; i < NX; ++i) {
                double zm = 0;
                for (int b = 0; b < D; ++b) zm += z[a] * z[b] * p.M[i * D + b];
                lhs[a * NX + i] += zm;
                rhs[a * NX + i] += z[a] * xs[(t + 1) * NX + i];
            }
        for (int i = 0; i < NX; ++i)
            for (int k = 0; k < NX; ++k) psi[i * NX + k] += e[i] * e[k];
    }
    for (int a = 0; a < D; ++a)
        for (int i = 0; i < NX; ++i) {
            lhs[a * NX + i] += p.M[i * D + a] / set.prior_v;
            assert_true(fabs(lhs[a * NX + i] - rhs[a * NX + i]) < 1e-10 * (1 + fabs(rhs[a * NX + i])));
        }
    for (int i = 0; i < NX; ++i)
        for (int k = 0; k < NX; ++k) {
            double want = psi[i * NX + k] + (i == k ? set.prior_psi : 0.0);
            for (int b = 0; b < D; ++b) want += p.M[i * D + b] * p.M[k * D + b] / set.prior_v;
            assert_true(fabs(p.Psi[i * NX + k] - want) < 1e-10 * (1 + fabs(want)));
        }
    assert_true(p.nu_n == NX + 2.0 + (double)(T - 1));
    /* V_N is the inverse of ZᵀZ + I/v: (ZᵀZ + I/v) V_N = I */
    for (int a = 0; a < D; ++a)
        for (int c = 0; c < D; ++c) {
            double v = p.V[a * D + c] / set.prior_v;
            for (int b = 0; b < D; ++b) v += s.ZtZ[a * D + b] * p.V[b * D + c];
            assert_true(fabs(v - (a == c)) < 1e-10);
        }
}

static void test_band_narrows_as_data_grow(void **state) {
    (void)state;
    double prev[NX * D];
    const long lengths[3] = {50, 500, 5000};
    for (int k = 0; k < 3; ++k) {
        identify(2, lengths[k], 0.1, 5);
        double log_ratio = 0;
        for (int e = 0; e < NX * D; ++e) {
            if (k > 0) {
                double ratio = prev[e] / post.std[e];
                assert_true(ratio > 1.5); /* every entry narrows */
                log_ratio += log(ratio) / (NX * D);
            }
            prev[e] = post.std[e];
        }
        /* on average by about sqrt(10) per tenfold data (std ~ 1/sqrt(T)) */
        if (k > 0) assert_true(fabs(exp(log_ratio) - sqrt(10.0)) < 0.5);
        for (int i = 0; i < NX; ++i)
            for (int j = 0; j < D; ++j)
                assert_true(fabs(post.M[i * D + j] - truth(i, j)) < 3.0 * post.std[i * D + j]);
    }
}

static void test_a_transition_never_spans_two_episodes(void **state) {
    (void)state;
    gt_sysid a, b;
    assert_int_equal(gt_sysid_init(&a, NX, NU, NULL), GT_OK);
    assert_int_equal(gt_sysid_init(&b, NX, NU, NULL), GT_OK);
    gt_rng r;
    gt_rng_seed(&r, 3);
    simulate(&r, 100, 0.05);
    /* two episodes; the second starts far away: a spanning transition would be an outlier */
    static double x2[200 * NX], u2[200 * NU];
    memcpy(x2, xs, sizeof(double) * 100 * NX);
    memcpy(u2, us, sizeof(double) * 100 * NU);
    simulate_from(&r, 100, 0.05, 50.0);
    assert_int_equal(gt_sysid_add_episode(&a, x2, u2, 100), GT_OK);
    assert_int_equal(gt_sysid_add_episode(&a, xs, us, 100), GT_OK);
    for (int t = 0; t + 1 < 100; ++t) {
        assert_int_equal(gt_sysid_add_transition(&b, x2 + t * NX, u2 + t * NU, x2 + (t + 1) * NX), GT_OK);
    }
    gt_sysid_end_episode(&b);
    for (int t = 0; t + 1 < 100; ++t) {
        assert_int_equal(gt_sysid_add_transition(&b, xs + t * NX, us + t * NU, xs + (t + 1) * NX), GT_OK);
    }
    gt_sysid_end_episode(&b);
    assert_int_equal(a.transitions, 198);
    assert_int_equal(a.episodes, 2);
    assert_int_equal(b.episodes, 2);
    assert_memory_equal(a.ZtZ, b.ZtZ, sizeof a.ZtZ);
    assert_memory_equal(a.ZtY, b.ZtY, sizeof a.ZtY);
    gt_sysid_post pa;
    assert_int_equal(gt_sysid_posterior(&a, &pa), GT_OK);
    for (int i = 0; i < NX; ++i)
        for (int j = 0; j < D; ++j) assert_true(fabs(pa.M[i * D + j] - truth(i, j)) < 0.1);
}

static void test_degenerate_data_is_refused_by_name(void **state) {
    (void)state;
    gt_sysid s;
    gt_sysid_post p;
    gt_rng r;
    gt_rng_seed(&r, 9);
    assert_int_equal(gt_sysid_init(&s, NX, NU, NULL), GT_OK);
    simulate(&r, 4, 0.1); /* 3 transitions < 5 regressors */
    assert_int_equal(gt_sysid_add_episode(&s, xs, us, 4), GT_OK);
    assert_int_equal(gt_sysid_posterior(&s, &p), GT_E_DATA);
    assert_non_null(strstr(p.message, "3 transitions"));
    assert_non_null(strstr(p.message, "5 regressors"));

    simulate(&r, 300, 0.1);
    for (int t = 0; t < 300; ++t) us[t * NU + 1] = 2.5; /* constant second input */
    gt_sysid_reset(&s);
    assert_int_equal(gt_sysid_add_episode(&s, xs, us, 300), GT_OK);
    assert_int_equal(gt_sysid_posterior(&s, &p), GT_E_DATA);
    assert_non_null(strstr(p.message, "u_2 is constant"));

    for (int t = 0; t < 300; ++t) us[t * NU + 1] = 0.0;
    gt_sysid_reset(&s);
    assert_int_equal(gt_sysid_add_episode(&s, xs, us, 300), GT_OK);
    assert_int_equal(gt_sysid_posterior(&s, &p), GT_E_DATA);
    assert_non_null(strstr(p.message, "u_2 is zero"));

    for (int t = 0; t < 300; ++t) us[t * NU + 1] = -2.0 * us[t * NU]; /* collinear inputs */
    gt_sysid_reset(&s);
    assert_int_equal(gt_sysid_add_episode(&s, xs, us, 300), GT_OK);
    assert_int_equal(gt_sysid_posterior(&s, &p), GT_E_DATA);
    assert_non_null(strstr(p.message, "rank-deficient"));
    assert_non_null(strstr(p.message, "u_"));
}

static void test_nan_is_refused_with_its_position_and_adds_nothing(void **state) {
    (void)state;
    gt_sysid s;
    gt_rng r;
    gt_rng_seed(&r, 2);
    assert_int_equal(gt_sysid_init(&s, NX, NU, NULL), GT_OK);
    simulate(&r, 50, 0.1);
    assert_int_equal(gt_sysid_add_episode(&s, xs, us, 50), GT_OK);
    gt_sysid before = s;
    xs[17 * NX + 2] = NAN;
    assert_int_equal(gt_sysid_add_episode(&s, xs, us, 50), GT_E_NOT_FINITE);
    assert_non_null(strstr(s.message, "x[17][2]"));
    assert_int_equal(s.transitions, before.transitions);
    assert_memory_equal(s.ZtZ, before.ZtZ, sizeof s.ZtZ);
    xs[17 * NX + 2] = 0;
    us[3 * NU + 1] = INFINITY;
    assert_int_equal(gt_sysid_add_episode(&s, xs, us, 50), GT_E_NOT_FINITE);
    assert_non_null(strstr(s.message, "u[3][1]"));
    assert_int_equal(s.transitions, before.transitions);
    assert_int_equal(gt_sysid_init(&s, 0, 1, NULL), GT_E_DIMENSION);
    assert_int_equal(gt_sysid_init(&s, 2, GT_MAX_NU + 1, NULL), GT_E_DIMENSION);
}

static void test_samples_have_the_posterior_mean_and_covariance(void **state) {
    (void)state;
    identify(1, 60, 0.2, 21); /* little data: a wide posterior */
    static double cov[(NX * D) * (NX * D)];
    assert_int_equal(gt_sysid_covariance(&post, cov, (long)(NX * D) * (NX * D)), GT_OK);
    assert_int_equal(gt_sysid_covariance(&post, cov, 10), GT_E_CAPACITY);
    enum { N = 40000 };
    double mean[NX * D] = {0}, m2[NX * D] = {0}, c01 = 0, Ssum = 0;
    gt_rng r;
    gt_rng_seed(&r, 77);
    for (int n = 0; n < N; ++n) {
        double A[NX * NX], B[NX * NU], S[NX * NX];
        gt_sysid_sample(&post, &r, A, B, S);
        double th[NX * D];
        for (int i = 0; i < NX; ++i) {
            for (int j = 0; j < NX; ++j) th[i * D + j] = A[i * NX + j];
            for (int j = 0; j < NU; ++j) th[i * D + NX + j] = B[i * NU + j];
        }
        for (int e = 0; e < NX * D; ++e) {
            double dv = th[e] - post.M[e];
            mean[e] += th[e];
            m2[e] += dv * dv;
        }
        c01 += (th[0] - post.M[0]) * (th[D + 1] - post.M[D + 1]);
        Ssum += S[0];
    }
    for (int e = 0; e < NX * D; ++e) {
        double var = cov[e * (NX * D) + e];
        assert_true(fabs(mean[e] / N - post.M[e]) < 5.0 * sqrt(var / N));
        assert_true(fabs(m2[e] / N / var - 1.0) < 0.05);
    }
    /* a cross-row covariance Sigma_01 V_01 */
    double c = cov[0 * (NX * D) + (D + 1)];
    assert_true(fabs(c01 / N - c) < 0.05 * sqrt(cov[0] * cov[(D + 1) * (NX * D) + D + 1]));
    assert_true(fabs(Ssum / N / post.Sigma_mean[0] - 1.0) < 0.05);
    /* reproducible */
    double A1[NX * NX], B1[NX * NU], A2[NX * NX], B2[NX * NU];
    gt_rng_seed(&r, 5);
    gt_sysid_sample(&post, &r, A1, B1, NULL);
    gt_rng_seed(&r, 5);
    gt_sysid_sample(&post, &r, A2, B2, NULL);
    assert_memory_equal(A1, A2, sizeof A1);
    assert_memory_equal(B1, B2, sizeof B1);
}

static void test_model_file_round_trips_and_malformed_files_name_the_line(void **state) {
    (void)state;
    identify(3, 100, 0.1, 4);
    char path[] = "/tmp/gt_sysid_test_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    char m[200];
    assert_int_equal(gt_sysid_posterior_save(&post, path, m, sizeof m), GT_OK);
    gt_sysid_post q;
    assert_int_equal(gt_sysid_posterior_load(&q, path), GT_OK);
    assert_int_equal(q.nx, NX);
    assert_int_equal(q.nu, NU);
    assert_int_equal(q.transitions, post.transitions);
    assert_true(q.nu_n == post.nu_n);
    assert_memory_equal(q.M, post.M, sizeof(double) * NX * D);
    assert_memory_equal(q.V, post.V, sizeof(double) * D * D);
    assert_memory_equal(q.Psi, post.Psi, sizeof(double) * NX * NX);
    /* break row 2 of V */
    FILE *f = fopen(path, "r");
    char text[20000];
    size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = 0;
    char *v = strstr(text, "\nV 5 5\n");
    assert_non_null(v);
    char *row2 = strchr(strchr(v + 1, '\n') + 1, '\n') + 1;
    row2[0] = 'x';
    int line = 1;
    for (char *p = text; p < row2; ++p) line += *p == '\n';
    f = fopen(path, "w");
    fputs(text, f);
    fclose(f);
    assert_int_equal(gt_sysid_posterior_load(&q, path), GT_E_PARSE);
    char want[64];
    snprintf(want, sizeof want, ":%d: block V row 2", line);
    if (!strstr(q.message, want)) print_error("%s\n", q.message);
    assert_non_null(strstr(q.message, want));
    remove(path);
    assert_int_equal(gt_sysid_posterior_load(&q, path), GT_E_IO);
}

static void test_streaming_and_sampling_do_not_allocate(void **state) {
    (void)state;
#if COUNT_ALLOCS
    gt_sysid s;
    gt_rng r;
    gt_rng_seed(&r, 1);
    simulate(&r, 1000, 0.1);
    assert_int_equal(gt_sysid_init(&s, NX, NU, NULL), GT_OK);
    gt_sysid_post p;
    double A[NX * NX], B[NX * NU];
    g_allocs = 0;
    g_counting = 1;
    gt_status st = gt_sysid_add_episode(&s, xs, us, 1000);
    gt_status st2 = gt_sysid_posterior(&s, &p);
    for (int i = 0; i < 100; ++i) gt_sysid_sample(&p, &r, A, B, NULL);
    g_counting = 0;
    assert_int_equal(st, GT_OK);
    assert_int_equal(st2, GT_OK);
    assert_int_equal(g_allocs, 0);
#else
    skip();
#endif
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_true_model_lies_within_three_sigma_of_the_posterior),
        cmocka_unit_test(test_posterior_satisfies_the_mniw_identities_on_raw_data),
        cmocka_unit_test(test_band_narrows_as_data_grow),
        cmocka_unit_test(test_a_transition_never_spans_two_episodes),
        cmocka_unit_test(test_degenerate_data_is_refused_by_name),
        cmocka_unit_test(test_nan_is_refused_with_its_position_and_adds_nothing),
        cmocka_unit_test(test_samples_have_the_posterior_mean_and_covariance),
        cmocka_unit_test(test_model_file_round_trips_and_malformed_files_name_the_line),
        cmocka_unit_test(test_streaming_and_sampling_do_not_allocate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
