/* gt_tuner: the method pipeline shared by gaintuned and the studies. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "gaintune/gt_lqr.h"
#include "gaintune/gt_rng.h"
#include "gaintune/gt_sysid.h"
#include "gaintune/gt_tuner.h"

/* A discretised double integrator with damping (nx = 2) and a 3-state chain (nx = 3, nu = 1). */
static const double A2[] = {1.0, 0.05, 0.0, 0.98};
static const double B2[] = {0.00125, 0.05};
static const double Q2[] = {1.0, 0.0, 0.0, 0.1};
static const double R2[] = {0.01};

/* Posterior from a random-input experiment on (A, B) with process noise std sd. */
static void make_post(gt_sysid_post *post, int nx, int nu, const double *A, const double *B,
                      double sd, long T, uint64_t seed) {
    gt_sysid id;
    assert_int_equal(gt_sysid_init(&id, nx, nu, NULL), GT_OK);
    double *x = calloc((size_t)T * nx, sizeof(double)), *u = calloc((size_t)T * nu, sizeof(double));
    assert_non_null(x);
    assert_non_null(u);
    gt_rng r;
    gt_rng_seed(&r, seed);
    for (long t = 0; t < T; ++t) {
        for (int j = 0; j < nu; ++j) u[t * nu + j] = gt_rng_normal(&r);
        if (t + 1 == T) break;
        for (int i = 0; i < nx; ++i) {
            double v = sd * gt_rng_normal(&r);
            for (int k = 0; k < nx; ++k) v += A[i * nx + k] * x[t * nx + k];
            for (int j = 0; j < nu; ++j) v += B[i * nu + j] * u[t * nu + j];
            x[(t + 1) * nx + i] = v;
        }
    }
    assert_int_equal(gt_sysid_add_episode(&id, x, u, T), GT_OK);
    assert_int_equal(gt_sysid_posterior(&id, post), GT_OK);
    free(x);
    free(u);
}

/* Deterministic finite-horizon LQ cost of u = −Kx on the TRUE system from x0 = [1, 0]. */
static double lq_cost(const double *K, int *steps) {
    double x[2] = {1.0, 0.0}, J = 0;
    for (int t = 0; t < 200; ++t) {
        double u = -(K[0] * x[0] + K[1] * x[1]);
        J += Q2[0] * x[0] * x[0] + Q2[3] * x[1] * x[1] + R2[0] * u * u;
        if (fabs(x[0]) > 100 || !isfinite(J)) { *steps = t; return J; }
        double x0 = A2[0] * x[0] + A2[1] * x[1] + B2[0] * u;
        double x1 = A2[2] * x[0] + A2[3] * x[1] + B2[1] * u;
        x[0] = x0, x[1] = x1;
    }
    *steps = 200;
    return J;
}

static gt_tuner *make(gt_tuner_method m, const gt_sysid_post *post, gt_tuner_settings *out) {
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    s.method = m;
    s.model_samples = 200;
    s.seed = 7;
    if (out) *out = s;
    gt_status st;
    char err[300];
    gt_tuner *t = gt_tuner_create(&s, post, Q2, R2, &st, err, sizeof err);
    if (!t) print_error("gt_tuner_create(%s): %s\n", gt_tuner_method_name(m), err);
    assert_non_null(t);
    return t;
}

static void test_method_names_round_trip_and_remboN_sets_the_dimension(void **state) {
    (void)state;
    for (int i = 0; i < GT_TUNER_METHOD_COUNT; ++i) {
        gt_tuner_method m;
        assert_int_equal(gt_tuner_method_parse(gt_tuner_method_name((gt_tuner_method)i), &m, NULL), 0);
        assert_int_equal(m, i);
    }
    gt_tuner_method m = GT_TUNER_K_PCA;
    int de = 0;
    assert_int_equal(gt_tuner_method_parse("rembo20", &m, &de), 0);
    assert_int_equal(m, GT_TUNER_REMBO);
    assert_int_equal(de, 20);
    assert_int_equal(gt_tuner_method_parse("rembo0", &m, &de), -1);
    assert_int_equal(gt_tuner_method_parse("k-pca-dd", &m, &de), -1);
    assert_int_equal(de, 20);
}

static void test_parser_takes_the_config_spellings_and_ignores_case(void **state) {
    (void)state;
    gt_tuner_method m = GT_TUNER_K_PCA;
    assert_int_equal(gt_tuner_method_parse("k-ind-dda", &m, NULL), 0);
    assert_int_equal(m, GT_TUNER_K_INDEP_DDA);
    assert_int_equal(gt_tuner_method_parse("K-IND", &m, NULL), 0);
    assert_int_equal(m, GT_TUNER_K_INDEP);
    assert_int_equal(gt_tuner_method_parse("K-Pca-Dda", &m, NULL), 0);
    assert_int_equal(m, GT_TUNER_K_PCA_DDA);
    assert_int_equal(gt_tuner_method_parse("k-in", &m, NULL), -1);
    assert_int_equal(m, GT_TUNER_K_PCA_DDA); /* untouched on failure */
    assert_non_null(strstr(gt_tuner_method_list(), "k-ind-dda"));
    assert_string_equal(gt_tuner_reason_name(GT_TUNER_REASON_NONE), "none");
    assert_string_equal(gt_tuner_reason_name(GT_TUNER_REASON_PREDICTED_UNSTABLE), "predicted-unstable");
    assert_string_equal(gt_tuner_reason_name(GT_TUNER_REASON_PREDICTED_HARD), "predicted-hard");
    assert_string_equal(gt_tuner_reason_name(GT_TUNER_REASON_COUNT), "unknown");
}

/* tell returns what the GP was told: J when completed, the penalty when rejected or aborted. */
static void test_tell_returns_the_cost_the_gp_was_told(void **state) {
    (void)state;
    gt_sysid_post post;
    make_post(&post, 2, 1, A2, B2, 0.01, 400, 3);
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    s.model_samples = 200;
    s.seed = 7;
    s.penalty = 77.0;
    gt_status st;
    char err[300];
    gt_tuner *t = gt_tuner_create(&s, &post, Q2, R2, &st, err, sizeof err);
    assert_non_null(t);
    gt_tuner_query q;
    double told = 0;
    assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
    assert_int_equal(q.reason, GT_TUNER_REASON_NONE);
    assert_int_equal(gt_tuner_tell(t, &q, 3.5, 200, 200, NULL, &told), GT_OK);
    assert_true(told == 3.5);
    assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
    assert_int_equal(gt_tuner_tell(t, &q, 0.5, 10, 200, NULL, &told), GT_OK); /* aborted */
    assert_true(told == 77.0);
    gt_tuner_destroy(t);
}

/* The fingerprint is a function of what create made of the inputs, not of the evaluations. */
static void test_fingerprint_follows_the_model_not_the_evaluations(void **state) {
    (void)state;
    gt_sysid_post post, other;
    make_post(&post, 2, 1, A2, B2, 0.01, 400, 3);
    make_post(&other, 2, 1, A2, B2, 0.01, 400, 4); /* another experiment */
    gt_tuner *a = make(GT_TUNER_K_PCA_DDA, &post, NULL), *b = make(GT_TUNER_K_PCA_DDA, &post, NULL);
    gt_tuner *c = make(GT_TUNER_K_PCA_DDA, &other, NULL);
    uint64_t fa = gt_tuner_fingerprint(a, 42);
    assert_true(fa == gt_tuner_fingerprint(b, 42));
    assert_true(fa != gt_tuner_fingerprint(a, 43));
    assert_true(fa != gt_tuner_fingerprint(c, 42));
    for (int i = 0; i < 4; ++i) {
        gt_tuner_query q;
        int steps;
        assert_int_equal(gt_tuner_ask(a, &q), GT_OK);
        double J = q.verdict == GT_TUNER_RUN ? lq_cost(q.K, &steps) : 0;
        if (q.verdict != GT_TUNER_RUN) steps = 0;
        assert_int_equal(gt_tuner_tell(a, &q, J, steps, 200, NULL, NULL), GT_OK);
    }
    assert_true(fa == gt_tuner_fingerprint(a, 42));
    gt_tuner_destroy(a);
    gt_tuner_destroy(b);
    gt_tuner_destroy(c);
}

static void test_settings_validate_names_the_bad_field(void **state) {
    (void)state;
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    const char *why = NULL;
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_OK);
    s.precheck_threshold = 1.5;
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_E_INVALID_ARG);
    assert_non_null(strstr(why, "precheck_threshold"));
    gt_tuner_settings_default(&s);
    s.beta = NAN;
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_E_NOT_FINITE);
    gt_tuner_settings_default(&s);
    s.model_samples = 1;
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_E_INVALID_ARG);
    assert_non_null(strstr(why, "model_samples"));
}

static void test_every_method_starts_from_the_map_lqr(void **state) {
    (void)state;
    gt_sysid_post post;
    make_post(&post, 2, 1, A2, B2, 1e-3, 400, 3);
    double A[4], B[2], Kmap[2];
    gt_sysid_map(&post, A, B);
    assert_int_equal(gt_dlqr(2, 1, A, B, Q2, R2, Kmap, NULL, NULL), GT_OK);
    for (int m = 0; m < GT_TUNER_METHOD_COUNT; ++m) {
        gt_tuner *t = make((gt_tuner_method)m, &post, NULL);
        gt_tuner_query q;
        assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
        assert_int_equal(q.index, 0);
        assert_int_equal(q.verdict, GT_TUNER_RUN);
        for (int i = 0; i < 2; ++i) assert_true(fabs(q.K[i] - Kmap[i]) <= 1e-9 * (1 + fabs(Kmap[i])));
        gt_tuner_info inf;
        gt_tuner_get_info(t, &inf);
        int d = m == GT_TUNER_AB ? 6 : m == GT_TUNER_QR ? 3 : 2;
        assert_int_equal(inf.d, d);
        gt_tuner_destroy(t);
    }
}

static void test_precheck_fraction_is_one_for_a_destabilising_gain_and_zero_for_the_lqr(void **state) {
    (void)state;
    static const double Au[] = {1.02, 0.05, 0.0, 1.01}; /* open-loop unstable */
    gt_sysid_post post;
    make_post(&post, 2, 1, Au, B2, 1e-3, 400, 5);
    gt_tuner *t = make(GT_TUNER_K_PCA_DDA, &post, NULL);
    double K0[2] = {0, 0}, Kmap[2];
    assert_true(gt_tuner_unstable_fraction(t, K0) == 1.0);
    gt_tuner_k_map(t, Kmap);
    assert_true(gt_tuner_unstable_fraction(t, Kmap) == 0.0);
    gt_tuner_destroy(t);
}

static void test_the_predicted_episode_flags_aborts_and_costly_gains_and_names_bad_limits(void **state) {
    (void)state;
    static const double Au[] = {1.02, 0.05, 0.0, 1.01};
    gt_sysid_post post;
    make_post(&post, 2, 1, Au, B2, 1e-3, 400, 5);
    gt_tuner *t = make(GT_TUNER_K_PCA_DDA, &post, NULL);
    double Kmap[2], K0[2] = {0, 0};
    gt_tuner_k_map(t, Kmap);
    assert_true(isnan(gt_tuner_hard_fraction(t, Kmap))); /* no episode yet */
    gt_tuner_episode e;
    gt_tuner_episode_default(&e);
    e.horizon = 200;
    e.x0[0] = 1.0;
    e.x_min[0] = -5, e.x_max[0] = 5;
    e.x_min[1] = 1, e.x_max[1] = 1; /* empty range */
    assert_int_equal(gt_tuner_set_episode(t, &e), GT_E_INVALID_ARG);
    assert_non_null(strstr(gt_tuner_message(t), "state limit 1"));
    e.x_min[1] = -INFINITY, e.x_max[1] = INFINITY;
    e.x0[1] = NAN;
    assert_int_equal(gt_tuner_set_episode(t, &e), GT_E_NOT_FINITE);
    e.x0[1] = 0;
    assert_int_equal(gt_tuner_set_episode(t, &e), GT_OK);
    assert_true(gt_tuner_hard_fraction(t, Kmap) == 0.0);  /* K_MAP against itself */
    assert_true(gt_tuner_hard_fraction(t, K0) == 1.0);    /* open loop: unstable everywhere */
    /* Stable but slow: 0.15 K_MAP settles far above 3 × its cost on every model; at 0.5 K_MAP
     * the cost stays within that factor. */
    double Ks[2] = {0.15 * Kmap[0], 0.15 * Kmap[1]}, Kh[2] = {0.5 * Kmap[0], 0.5 * Kmap[1]};
    assert_true(gt_tuner_hard_fraction(t, Kh) == 0.0);
    assert_true(gt_tuner_unstable_fraction(t, Ks) == 0.0);
    assert_true(gt_tuner_hard_fraction(t, Ks) == 1.0);
    /* A tight state limit turns K_MAP's own transient into an abort. */
    gt_tuner_destroy(t);
    t = make(GT_TUNER_K_PCA_DDA, &post, NULL);
    e.x_max[0] = 0.5;
    assert_int_equal(gt_tuner_set_episode(t, &e), GT_OK);
    assert_true(gt_tuner_hard_fraction(t, Kmap) == 1.0);
    /* The pre-check rejects on P[hard] once asked, and not before the first ask is done. */
    gt_tuner_query q;
    assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
    assert_true(q.hard_fraction == 1.0 && q.verdict == GT_TUNER_RUN); /* index 0 is never refused */
    assert_int_equal(gt_tuner_set_episode(t, &e), GT_E_STATE);
    gt_tuner_destroy(t);
}

static void test_tell_must_answer_the_pending_ask_and_bad_costs_change_nothing(void **state) {
    (void)state;
    gt_sysid_post post;
    make_post(&post, 2, 1, A2, B2, 1e-3, 400, 3);
    gt_tuner *t = make(GT_TUNER_K_INDEP, &post, NULL);
    gt_tuner_query q, q2;
    assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
    assert_int_equal(gt_tuner_ask(t, &q2), GT_OK);       /* the same query again */
    assert_memory_equal(q.z, q2.z, sizeof(double) * q.d);
    assert_int_equal(gt_tuner_tell(t, &q, NAN, 200, 200, NULL, NULL), GT_E_NOT_FINITE);
    assert_int_equal(gt_tuner_tell(t, &q, -1.0, 200, 200, NULL, NULL), GT_E_NOT_POSITIVE);
    assert_int_equal(gt_tuner_tell(t, &q, 1.0, 300, 200, NULL, NULL), GT_E_INVALID_ARG);
    q2.index = 5;
    assert_int_equal(gt_tuner_tell(t, &q2, 1.0, 200, 200, NULL, NULL), GT_E_STATE);
    gt_tuner_info inf;
    gt_tuner_get_info(t, &inf);
    assert_int_equal(inf.evaluations, 0);
    assert_int_equal(gt_tuner_tell(t, &q, 3.0, 200, 200, NULL, NULL), GT_OK);
    assert_int_equal(gt_tuner_tell(t, &q, 3.0, 200, 200, NULL, NULL), GT_E_STATE); /* nothing pending */
    gt_tuner_get_info(t, &inf);
    assert_int_equal(inf.evaluations, 1);
    assert_true(inf.penalty == 3.0);
    gt_tuner_destroy(t);
}

static void test_an_aborted_initial_episode_is_completed_at_its_abort_state_for_the_penalty(void **state) {
    (void)state;
    gt_sysid_post post;
    make_post(&post, 2, 1, A2, B2, 1e-3, 400, 3);
    gt_tuner *t = make(GT_TUNER_K_PCA, &post, NULL);
    gt_tuner_query q;
    assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
    assert_int_equal(gt_tuner_tell(t, &q, 2.0, 10, 100, NULL, NULL), GT_OK);
    gt_tuner_info inf;
    gt_tuner_get_info(t, &inf);
    assert_true(fabs(inf.penalty - 20.0) < 1e-12);   /* no abort state: J·H/s */
    assert_int_equal(inf.aborted, 1);
    assert_int_equal(gt_tuner_best(t, NULL, NULL, NULL), GT_E_STATE); /* no completed episode */
    gt_tuner_destroy(t);
    /* With the abort state: J + (H − s)·xᵀQx, here 2 + 90·(1·3² + 0.1·4²) = 956. */
    t = make(GT_TUNER_K_PCA, &post, NULL);
    assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
    const double xs[2] = {3.0, 4.0};
    assert_int_equal(gt_tuner_tell(t, &q, 2.0, 10, 100, xs, NULL), GT_OK);
    gt_tuner_get_info(t, &inf);
    assert_true(fabs(inf.penalty - 956.0) < 1e-9);
    /* An aborted later episode is told the penalty and never becomes the best. */
    assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
    if (q.verdict == GT_TUNER_RUN) {
        assert_int_equal(gt_tuner_tell(t, &q, 0.5, 3, 100, NULL, NULL), GT_OK);
        assert_int_equal(gt_tuner_best(t, NULL, NULL, NULL), GT_E_STATE);
    }
    gt_tuner_destroy(t);
}

static void test_gains_beyond_k_abs_max_are_rejected_without_a_rollout(void **state) {
    (void)state;
    gt_sysid_post post;
    make_post(&post, 2, 1, A2, B2, 1e-3, 400, 3);
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    s.method = GT_TUNER_VANILLA;
    s.vanilla_rel = 3.0;  /* box K_MAP ± 3|K_MAP|: most of it is beyond the bound below */
    s.precheck = 0;
    double A[4], B[2], Kmap[2];
    gt_sysid_map(&post, A, B);
    assert_int_equal(gt_dlqr(2, 1, A, B, Q2, R2, Kmap, NULL, NULL), GT_OK);
    s.k_abs_max = 1.05 * fmax(fabs(Kmap[0]), fabs(Kmap[1]));
    gt_tuner *t = gt_tuner_create(&s, &post, Q2, R2, NULL, NULL, 0);
    assert_non_null(t);
    int rejected = 0, runs = 0;
    for (int i = 0; i < 12; ++i) {
        gt_tuner_query q;
        assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
        int steps;
        double J = 0;
        if (q.verdict == GT_TUNER_RUN) {
            for (int k = 0; k < 2; ++k) assert_true(fabs(q.K[k]) <= s.k_abs_max);
            J = lq_cost(q.K, &steps);
            ++runs;
        } else {
            assert_int_equal(q.verdict, GT_TUNER_REJECT_INVALID);
            assert_int_equal(q.reason, GT_TUNER_REASON_K_ABOVE_MAX);
            assert_string_equal(gt_tuner_reason_name(q.reason), "K-above-k_abs_max");
            assert_non_null(strstr(q.detail, "k_abs_max"));
            steps = 0;
            ++rejected;
        }
        assert_int_equal(gt_tuner_tell(t, &q, J, steps, 200, NULL, NULL), GT_OK);
    }
    gt_tuner_info inf;
    gt_tuner_get_info(t, &inf);
    assert_true(rejected > 0);
    assert_int_equal(inf.rejected_invalid, rejected);
    assert_int_equal(inf.rollouts, runs);
    assert_int_equal(inf.evaluations, 12);
    gt_tuner_destroy(t);
}

/* Runs n evaluations on the true LQ cost; returns best J / J(K_MAP); fills z (n × d) if given. */
static double tune(gt_tuner_method m, const gt_sysid_post *post, int n, double *zs, int *rollouts) {
    gt_tuner *t = make(m, post, NULL);
    double J0 = NAN;
    for (int i = 0; i < n; ++i) {
        gt_tuner_query q;
        assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
        int steps = 0;
        double J = 0;
        if (q.verdict == GT_TUNER_RUN) J = lq_cost(q.K, &steps);
        if (i == 0) J0 = J;
        if (zs) memcpy(zs + (size_t)i * q.d, q.z, sizeof(double) * q.d);
        assert_int_equal(gt_tuner_tell(t, &q, J, steps, 200, NULL, NULL), GT_OK);
    }
    double Jb;
    assert_int_equal(gt_tuner_best(t, NULL, &Jb, NULL), GT_OK);
    gt_tuner_info inf;
    gt_tuner_get_info(t, &inf);
    if (rollouts) *rollouts = inf.rollouts;
    gt_tuner_destroy(t);
    return Jb / J0;
}

static void test_same_seed_same_evaluations(void **state) {
    (void)state;
    gt_sysid_post post;
    make_post(&post, 2, 1, A2, B2, 0.02, 60, 11);
    double za[15 * 2], zb[15 * 2];
    double ra = tune(GT_TUNER_K_PCA_DDA, &post, 15, za, NULL);
    double rb = tune(GT_TUNER_K_PCA_DDA, &post, 15, zb, NULL);
    assert_memory_equal(za, zb, sizeof za);
    assert_true(ra == rb);
}

/* A poor model (few noisy transitions) makes K_MAP suboptimal on the true plant: the paper's
 * method must improve on it, and never report a best worse than where it started. */
static void test_k_pca_dda_improves_on_the_map_lqr_of_a_poor_model(void **state) {
    (void)state;
    int improved = 0;
    for (uint64_t seed = 1; seed <= 4; ++seed) {
        gt_sysid_post post;
        make_post(&post, 2, 1, A2, B2, 0.05, 40, 100 + seed);
        double r = tune(GT_TUNER_K_PCA_DDA, &post, 20, NULL, NULL);
        assert_true(r <= 1.0);
        improved += r < 0.999;
    }
    assert_true(improved >= 3);
}

static void test_ab_and_qr_infeasible_parameters_are_rejected_not_run(void **state) {
    (void)state;
    gt_sysid_post post;
    make_post(&post, 2, 1, A2, B2, 0.02, 60, 11);
    for (int m = GT_TUNER_AB; m <= GT_TUNER_QR; ++m) {
        int rollouts = 0;
        double r = tune((gt_tuner_method)m, &post, 12, NULL, &rollouts);
        assert_true(r <= 1.0);
        assert_true(rollouts >= 1 && rollouts <= 12);
    }
}

static void test_a_fixed_penalty_scores_an_unsendable_initial_policy_and_goes_on(void **state) {
    (void)state;
    static gt_sysid_post post;
    make_post(&post, 2, 1, A2, B2, 0.01, 400, 3);
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    s.model_samples = 200;
    s.seed = 7;
    s.k_abs_max = 1e-6; /* every K is beyond it, the MAP LQR too */
    gt_status st;
    char err[300];
    /* without a fixed penalty the initial policy must be runnable */
    gt_tuner *t = gt_tuner_create(&s, &post, Q2, R2, &st, err, sizeof err);
    assert_non_null(t);
    gt_tuner_query q;
    assert_int_equal(gt_tuner_ask(t, &q), GT_E_STATE);
    gt_tuner_destroy(t);
    s.penalty = 123.0;
    t = gt_tuner_create(&s, &post, Q2, R2, &st, err, sizeof err);
    assert_non_null(t);
    for (int i = 0; i < 3; ++i) {
        assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
        assert_int_equal(q.index, i);
        assert_int_equal(q.verdict, GT_TUNER_REJECT_INVALID);
        assert_int_equal(gt_tuner_tell(t, &q, NAN, 0, 0, NULL, NULL), GT_OK);
    }
    gt_tuner_info ti;
    gt_tuner_get_info(t, &ti);
    assert_int_equal(ti.rejected_invalid, 3);
    assert_int_equal(ti.rollouts, 0);
    assert_true(ti.penalty == 123.0);
    assert_true(isnan(ti.initial_cost));
    assert_int_equal(gt_tuner_best(t, NULL, NULL, NULL), GT_E_STATE);
    gt_tuner_destroy(t);
}

/* Shrink on failures counts the penalties: two aborted episodes in a row (each told the initial
 * cost, which is no worse than the best by more than shrink_rel) shrink the box when
 * shrink_penalty is 1, and leave it when 0. */
static void test_penalties_count_as_failures_for_the_shrink_when_asked(void **state) {
    (void)state;
    gt_sysid_post post;
    make_post(&post, 2, 1, A2, B2, 0.01, 400, 3);
    for (int pen = 0; pen < 2; ++pen) {
        gt_tuner_settings s;
        gt_tuner_settings_default(&s);
        s.model_samples = 200;
        s.seed = 7;
        s.adapt.flat_rel = 0;
        s.adapt.shrink_fails = 2;
        s.adapt.shrink_rel = 0.5;
        s.shrink_penalty = pen;
        gt_status st;
        char err[300];
        gt_tuner *t = gt_tuner_create(&s, &post, Q2, R2, &st, err, sizeof err);
        assert_non_null(t);
        gt_tuner_query q;
        double lo0[GT_MAX_DIM], hi0[GT_MAX_DIM], lo[GT_MAX_DIM], hi[GT_MAX_DIM];
        assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
        assert_int_equal(gt_tuner_tell(t, &q, 3.5, 200, 200, NULL, NULL), GT_OK);
        gt_tuner_box(t, lo0, hi0);
        for (int k = 0; k < 2; ++k) {
            assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
            assert_int_equal(gt_tuner_tell(t, &q, 0.5, 10, 200, NULL, NULL), GT_OK); /* aborted */
        }
        gt_tuner_info inf;
        gt_tuner_get_info(t, &inf);
        assert_int_equal(inf.shrink_events, pen);
        gt_tuner_box(t, lo, hi);
        for (int k = 0; k < inf.d; ++k) {
            if (pen) assert_true(hi[k] - lo[k] < hi0[k] - lo0[k]);
            else assert_true(hi[k] - lo[k] >= hi0[k] - lo0[k]);
        }
        gt_tuner_destroy(t);
    }
}

/* A censored tell (the rig stopped the episode at a cost budget b): five completed evaluations,
 * then the sixth query's episode is stopped. The GP is told a cost >= b from its own
 * predictive, deterministic, larger for a larger budget, close to b when b is far above what the
 * model expects; it counts as an aborted episode, never the best, and as a failure for the
 * shrink rule. */
static double censored_after_five(double budget_factor, gt_tuner_info *inf, double *J0, gt_status *st) {
    gt_sysid_post post;
    make_post(&post, 2, 1, A2, B2, 0.01, 400, 3);
    gt_tuner_settings s;
    gt_tuner *t = make(GT_TUNER_K_PCA_DDA, &post, &s);
    gt_tuner_query q;
    for (int i = 0; i < 5; ++i) {
        assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
        int steps;
        double J = lq_cost(q.K, &steps);
        if (i == 0) *J0 = J;
        if (i == 0) {
            /* the initial policy is the reference: never censored */
            assert_int_equal(gt_tuner_tell_censored(t, &q, J, NULL), GT_E_STATE);
        }
        assert_int_equal(gt_tuner_tell(t, &q, J, steps, 200, NULL, NULL), GT_OK);
    }
    assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
    assert_int_equal(gt_tuner_tell_censored(t, &q, NAN, NULL), GT_E_INVALID_ARG);
    assert_int_equal(gt_tuner_tell_censored(t, &q, 0.0, NULL), GT_E_INVALID_ARG);
    assert_int_equal(gt_tuner_tell_censored(t, &q, INFINITY, NULL), GT_E_INVALID_ARG);
    double told = NAN;
    *st = gt_tuner_tell_censored(t, &q, budget_factor * *J0, &told);
    gt_tuner_get_info(t, inf);
    /* told once: the same query again is not pending */
    assert_int_equal(gt_tuner_tell_censored(t, &q, budget_factor * *J0, NULL), GT_E_STATE);
    gt_tuner_destroy(t);
    return told;
}

static void test_a_censored_tell_gives_the_gp_its_own_truncated_mean_above_the_budget(void **state) {
    (void)state;
    gt_tuner_info inf;
    double J0;
    gt_status st;
    const double t3 = censored_after_five(3.0, &inf, &J0, &st);
    assert_int_equal(st, GT_OK);
    assert_true(isfinite(t3) && t3 > 3.0 * J0); /* the truncated mean lies above its bound */
    assert_int_equal(inf.evaluations, 6);
    assert_int_equal(inf.rollouts, 6);
    assert_int_equal(inf.aborted, 1);
    assert_int_equal(inf.budget_stops, 1);
    assert_true(inf.best_index >= 0 && inf.best_index < 5 && inf.best_cost < t3);
    /* deterministic */
    gt_tuner_info inf2;
    double J02;
    assert_true(censored_after_five(3.0, &inf2, &J02, &st) == t3);
    /* a larger budget gives a larger told cost; far above the model's expectation it is just above b */
    const double t30 = censored_after_five(30.0, &inf2, &J02, &st);
    const double t1e6 = censored_after_five(1e6, &inf2, &J02, &st);
    printf("# J0 %.9g: told %.9g at b = 3 J0, %.9g at 30 J0, %.9g at 1e6 J0\n", J0, t3, t30, t1e6);
    assert_true(t30 >= 30.0 * J0 && t30 > t3);
    assert_true(t1e6 >= 1e6 * J0 && t1e6 < 1.01e6 * J0);
    /* a budget below what the model expects there: the told cost is above the budget */
    const double tlow = censored_after_five(1e-3, &inf2, &J02, &st);
    assert_true(tlow > 1e-3 * J0 && isfinite(tlow));
}

static void test_censored_tells_count_as_failures_for_the_shrink(void **state) {
    (void)state;
    gt_sysid_post post;
    make_post(&post, 2, 1, A2, B2, 0.01, 400, 3);
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    s.model_samples = 200;
    s.seed = 7;
    s.adapt.flat_rel = 0;
    s.adapt.shrink_fails = 2;
    s.adapt.shrink_rel = 1e6; /* no cost is "much worse": only the failure flag counts */
    s.cost_budget = 3;
    gt_tuner *t = gt_tuner_create(&s, &post, Q2, R2, NULL, NULL, 0);
    assert_non_null(t);
    gt_tuner_query q;
    assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
    assert_int_equal(gt_tuner_tell(t, &q, 3.5, 200, 200, NULL, NULL), GT_OK);
    for (int k = 0; k < 2; ++k) {
        assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
        double told;
        assert_int_equal(gt_tuner_tell_censored(t, &q, 3.5 * s.cost_budget, &told), GT_OK);
        assert_true(told >= 3.5 * s.cost_budget);
    }
    gt_tuner_info inf;
    gt_tuner_get_info(t, &inf);
    assert_int_equal(inf.shrink_events, 1);
    assert_int_equal(inf.budget_stops, 2);
    gt_tuner_destroy(t);
}

/* risk_max cuts the initial box about its centre while a face centre is predicted unstable above
 * it: with a wide box (β = 8) on a poorly identified model the faces are risky, the box shrinks
 * by the factor info.box_cut (never below the paper's box), and with risk_max 0 nothing changes. */
static void test_risky_faces_cut_the_initial_box_down_to_its_floor(void **state) {
    (void)state;
    gt_sysid_post post;
    make_post(&post, 2, 1, A2, B2, 0.05, 40, 101);
    double lo[2][GT_MAX_DIM], hi[2][GT_MAX_DIM];
    gt_tuner_info inf[2];
    for (int on = 0; on < 2; ++on) {
        gt_tuner_settings s;
        gt_tuner_settings_default(&s);
        s.model_samples = 200;
        s.seed = 7;
        s.beta = 8;
        s.risk_max = on ? 0.05 : 0;
        gt_status st;
        char err[300];
        gt_tuner *t = gt_tuner_create(&s, &post, Q2, R2, &st, err, sizeof err);
        assert_non_null(t);
        gt_tuner_box(t, lo[on], hi[on]);
        gt_tuner_get_info(t, &inf[on]);
        gt_tuner_destroy(t);
    }
    assert_true(isnan(inf[0].risk_initial) && inf[0].box_cut == 1);
    print_message("face-centre risk %.2f, cut %.3f\n", inf[1].risk_initial, inf[1].box_cut);
    assert_true(inf[1].risk_initial > 0.05);
    /* the floor: the paper's box, β 0.75 of 8 (below shrink_min of the β = 8 box) */
    assert_true(inf[1].box_cut < 1 && inf[1].box_cut >= GT_TUNER_PAPER_BETA / 8 - 1e-12);
    for (int k = 0; k < inf[0].d; ++k) {
        const double c0 = 0.5 * (lo[0][k] + hi[0][k]), c1 = 0.5 * (lo[1][k] + hi[1][k]);
        assert_true(fabs(c0 - c1) < 1e-9 * (hi[0][k] - lo[0][k]));
        assert_true(fabs((hi[1][k] - lo[1][k]) - inf[1].box_cut * (hi[0][k] - lo[0][k])) < 1e-9 * (hi[0][k] - lo[0][k]));
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_method_names_round_trip_and_remboN_sets_the_dimension),
        cmocka_unit_test(test_parser_takes_the_config_spellings_and_ignores_case),
        cmocka_unit_test(test_tell_returns_the_cost_the_gp_was_told),
        cmocka_unit_test(test_penalties_count_as_failures_for_the_shrink_when_asked),
        cmocka_unit_test(test_a_censored_tell_gives_the_gp_its_own_truncated_mean_above_the_budget),
        cmocka_unit_test(test_censored_tells_count_as_failures_for_the_shrink),
        cmocka_unit_test(test_risky_faces_cut_the_initial_box_down_to_its_floor),
        cmocka_unit_test(test_fingerprint_follows_the_model_not_the_evaluations),
        cmocka_unit_test(test_settings_validate_names_the_bad_field),
        cmocka_unit_test(test_every_method_starts_from_the_map_lqr),
        cmocka_unit_test(test_precheck_fraction_is_one_for_a_destabilising_gain_and_zero_for_the_lqr),
        cmocka_unit_test(test_the_predicted_episode_flags_aborts_and_costly_gains_and_names_bad_limits),
        cmocka_unit_test(test_tell_must_answer_the_pending_ask_and_bad_costs_change_nothing),
        cmocka_unit_test(test_an_aborted_initial_episode_is_completed_at_its_abort_state_for_the_penalty),
        cmocka_unit_test(test_gains_beyond_k_abs_max_are_rejected_without_a_rollout),
        cmocka_unit_test(test_same_seed_same_evaluations),
        cmocka_unit_test(test_k_pca_dda_improves_on_the_map_lqr_of_a_poor_model),
        cmocka_unit_test(test_ab_and_qr_infeasible_parameters_are_rejected_not_run),
        cmocka_unit_test(test_a_fixed_penalty_scores_an_unsendable_initial_policy_and_goes_on),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
