/* gt_tuner episode learning: the episodes' closed-loop data sharpen the posterior along A − BK,
 * the refreshed pre-check follows the plant the episodes ran on, bad episodes are refused with a
 * code and change nothing, and learning allocates nothing. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "alloc_count.h"
#include "gaintune/gt_rng.h"
#include "gaintune/gt_sysid.h"
#include "gaintune/gt_tuner.h"

/* A damped double integrator over dt = 0.05 s (x = [position, velocity], nu = 1). */
static const double A2[] = {1.0, 0.05, 0.0, 0.98};
static const double B2[] = {0.00125, 0.05};
static const double Q2[] = {1.0, 0.0, 0.0, 0.1};
static const double R2[] = {0.01};
/* The episodes' gain: ρ(A2 − B2 K) ≈ 0.988, stable on A2, unstable on A_BAD (ρ ≈ 1.018). */
static const double KEP[] = {1.0, 0.1};
static const double A_BAD[] = {1.0, 0.05, 0.0, 1.04};
#define H 200

/* x_{t+1} = A x_t + B u_t + sd·w_t from x_0 = x0; u_t = −K x_t + exc·n_t (K NULL: u_t = exc·n_t).
 * Fills x, u (T rows). */
static void simulate(const double *A, const double *K, double exc, double sd, const double *x0,
                     long T, gt_rng *r, double *x, double *u) {
    x[0] = x0[0], x[1] = x0[1];
    for (long t = 0; t < T; ++t) {
        double v = exc * gt_rng_normal(r);
        if (K) v -= K[0] * x[2 * t] + K[1] * x[2 * t + 1];
        u[t] = v;
        if (t + 1 == T) break;
        for (int i = 0; i < 2; ++i)
            x[2 * (t + 1) + i] = A[2 * i] * x[2 * t] + A[2 * i + 1] * x[2 * t + 1] + B2[i] * v +
                                 sd * gt_rng_normal(r);
    }
}

/* An identifier holding a random-input experiment of T samples on A (input std amp). */
static void identify_amp(gt_sysid *id, const double *A, long T, double amp, uint64_t seed) {
    assert_int_equal(gt_sysid_init(id, 2, 1, NULL), GT_OK);
    double x[2 * 400], u[400], x0[2] = {0, 0};
    assert_true(T <= 400);
    gt_rng r;
    gt_rng_seed(&r, seed);
    simulate(A, NULL, amp, 0.01, x0, T, &r, x, u);
    assert_int_equal(gt_sysid_add_episode(id, x, u, T), GT_OK);
}

static void identify(gt_sysid *id, const double *A, long T, uint64_t seed) {
    identify_amp(id, A, T, 1.0, seed);
}

static gt_tuner *make(const gt_sysid *id, int learn) {
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    s.model_samples = 200;
    s.precheck_samples = 400;
    s.learn = learn;
    s.seed = 5;
    gt_status st;
    char err[300];
    gt_tuner *t = gt_tuner_create_sysid(&s, id, NULL, Q2, R2, &st, err, sizeof err);
    if (!t) print_error("gt_tuner_create_sysid: %s\n", err);
    assert_non_null(t);
    return t;
}

/* One closed-loop episode of H samples under KEP on A2 from [1, 0] with a small dither. */
static void episode(gt_rng *r, double *x, double *u) {
    const double x0[2] = {1.0, 0.0};
    simulate(A2, KEP, 0.05, 0.01, x0, H, r, x, u);
}

/* Σ_j c_jᵀ V_N c_j · tr E[Σ] with c_j the j-th column of [I; −K]: the posterior spread of A − BK. */
static double closed_loop_spread(const gt_sysid *id, const double *K) {
    gt_sysid_post p;
    assert_int_equal(gt_sysid_posterior(id, &p), GT_OK);
    double s = 0;
    for (int j = 0; j < 2; ++j) {
        double c[3] = {j == 0, j == 1, -K[j]};
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) s += c[a] * p.V[a * 3 + b] * c[b];
    }
    return s * (p.Sigma_mean[0] + p.Sigma_mean[3]);
}

static double closed_loop_map_error(const gt_sysid *id, const double *K) {
    gt_sysid_post p;
    assert_int_equal(gt_sysid_posterior(id, &p), GT_OK);
    double A[4], B[2], e = 0;
    gt_sysid_map(&p, A, B);
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) {
            double d = (A[2 * i + j] - B[i] * K[j]) - (A2[2 * i + j] - B2[i] * K[j]);
            e += d * d;
        }
    return sqrt(e);
}

static void test_learning_narrows_the_posterior_along_the_closed_loop(void **state) {
    (void)state;
    gt_sysid id;
    identify(&id, A2, 40, 1);
    gt_tuner *t = make(&id, 1);
    const double s0 = closed_loop_spread(gt_tuner_sysid(t), KEP);
    const double e0 = closed_loop_map_error(gt_tuner_sysid(t), KEP);
    gt_rng r;
    gt_rng_seed(&r, 2);
    double x[2 * H], u[H];
    for (int k = 0; k < 10; ++k) {
        episode(&r, x, u);
        assert_int_equal(gt_tuner_learn_episode(t, x, u, H), GT_OK);
    }
    const double s1 = closed_loop_spread(gt_tuner_sysid(t), KEP);
    const double e1 = closed_loop_map_error(gt_tuner_sysid(t), KEP);
    print_message("# closed-loop spread %.3g -> %.3g, MAP error of A - BK %.3g -> %.3g\n", s0, s1, e0, e1);
    assert_true(s1 < 0.2 * s0);
    assert_true(e1 < e0);
    gt_tuner_info inf;
    gt_tuner_get_info(t, &inf);
    assert_int_equal(inf.learned_episodes, 10);
    assert_int_equal(inf.learned_transitions, 10 * (H - 1));
    assert_int_equal(gt_tuner_sysid(t)->transitions, 39 + 10 * (H - 1));
    assert_int_equal(inf.learn_refused, 0);
    gt_tuner_destroy(t);
}

/* The identification ran on the wrong plant (A_BAD): the pre-check rejects KEP, which is stable on
 * the plant the episodes then run on; after learning them the refreshed pre-check accepts it.
 * The reverse: identified on A2, the pre-check accepts KEP; episodes on A_BAD make it reject. */
static void test_a_refreshed_precheck_follows_the_plant_the_episodes_ran_on(void **state) {
    (void)state;
    for (int dir = 0; dir < 2; ++dir) {
        const double *A_id = dir ? A2 : A_BAD, *A_ep = dir ? A_BAD : A2;
        gt_sysid id;
        identify_amp(&id, A_id, 40, 0.3, 3);
        gt_tuner *t = make(&id, 1);
        const double f0 = gt_tuner_unstable_fraction(t, KEP);
        gt_rng r;
        gt_rng_seed(&r, 4);
        double x[2 * H], u[H];
        const double x0[2] = {1.0, 0.0};
        for (int k = 0; k < 20; ++k) {
            simulate(A_ep, KEP, 0.05, 0.01, x0, dir ? 60 : H, &r, x, u);  // A_BAD diverges: short
            assert_int_equal(gt_tuner_learn_episode(t, x, u, dir ? 60 : H), GT_OK);
        }
        const double f1 = gt_tuner_unstable_fraction(t, KEP);
        print_message("# identified on %s, episodes on %s: P[unstable] of K_ep %.2f -> %.2f\n",
                      dir ? "A2" : "A_BAD", dir ? "A_BAD" : "A2", f0, f1);
        /* the pre-check rejects when P[unstable] > precheck_threshold (0.8) */
        if (dir == 0) assert_true(f0 > GT_TUNER_DEFAULT_PRECHECK_THRESHOLD && f1 < 0.2);
        else assert_true(f0 <= GT_TUNER_DEFAULT_PRECHECK_THRESHOLD && f1 > 0.95);
        gt_tuner_destroy(t);
    }
}

static void test_bad_episodes_are_refused_with_a_code_and_change_nothing(void **state) {
    (void)state;
    gt_sysid id;
    identify(&id, A2, 40, 1);
    gt_tuner *t = make(&id, 1);
    const double f0 = gt_tuner_unstable_fraction(t, KEP);
    const long n0 = gt_tuner_sysid(t)->transitions;
    gt_rng r;
    gt_rng_seed(&r, 2);
    double x[2 * H], u[H];
    episode(&r, x, u);
    x[2 * 17 + 1] = NAN;
    assert_int_equal(gt_tuner_learn_episode(t, x, u, H), GT_E_NOT_FINITE);
    assert_non_null(strstr(gt_tuner_message(t), "x[17][1]"));
    episode(&r, x, u);
    u[3] = INFINITY;
    assert_int_equal(gt_tuner_learn_episode(t, x, u, H), GT_E_NOT_FINITE);
    episode(&r, x, u);
    assert_int_equal(gt_tuner_learn_episode(t, x, u, 1), GT_E_INVALID_ARG);
    assert_int_equal(gt_tuner_learn_episode(t, NULL, u, H), GT_E_INVALID_ARG);
    /* Closed-loop data a billion times the experiment's size: the normalised Gram is singular
     * (u = −K x exactly), and the posterior is refused, not broken. */
    for (int k = 0; k < H; ++k) {
        x[2 * k] = 1e9 * gt_rng_normal(&r), x[2 * k + 1] = 1e9 * gt_rng_normal(&r);
        u[k] = -(KEP[0] * x[2 * k] + KEP[1] * x[2 * k + 1]);
    }
    assert_int_equal(gt_tuner_learn_episode(t, x, u, H), GT_E_DATA);
    assert_non_null(strstr(gt_tuner_message(t), "rank-deficient"));
    gt_tuner_info inf;
    gt_tuner_get_info(t, &inf);
    assert_int_equal(inf.learn_refused, 5);
    assert_int_equal(inf.learned_episodes, 0);
    assert_int_equal(gt_tuner_sysid(t)->transitions, n0);
    assert_true(gt_tuner_unstable_fraction(t, KEP) == f0);
    gt_tuner_destroy(t);
    /* Learning off, or a tuner without its identifier: GT_E_STATE. */
    episode(&r, x, u);
    t = make(&id, 0);
    assert_int_equal(gt_tuner_learn_episode(t, x, u, H), GT_E_STATE);
    gt_tuner_destroy(t);
    gt_sysid_post post;
    assert_int_equal(gt_sysid_posterior(&id, &post), GT_OK);
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    s.learn = 1;
    gt_status st;
    t = gt_tuner_create(&s, &post, Q2, R2, &st, NULL, 0);
    assert_non_null(t);
    assert_null(gt_tuner_sysid(t));
    assert_int_equal(gt_tuner_learn_episode(t, x, u, H), GT_E_STATE);
    gt_tuner_destroy(t);
    s.learn = 2;
    const char *why = NULL;
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_E_INVALID_ARG);
    assert_non_null(strstr(why, "learn"));
}

/* With the identifier's velocity reconstruction on, an episode is rebuilt as the identification
 * was (the last smooth_len + 1 samples form no transition); one too short forms none: GT_E_DATA. */
static void test_an_encoder_identifier_rebuilds_the_episode_and_refuses_a_short_one(void **state) {
    (void)state;
    gt_sysid id;
    assert_int_equal(gt_sysid_init(&id, 2, 1, NULL), GT_OK);
    gt_sysid_recon rc;
    gt_sysid_recon_default(&rc, 2, 0.05);
    rc.eiv = 0;
    assert_int_equal(gt_sysid_set_recon(&id, &rc), GT_OK);
    gt_rng r;
    gt_rng_seed(&r, 6);
    double x[2 * 400], u[400], x0[2] = {0, 0};
    simulate(A2, NULL, 1.0, 0.001, x0, 400, &r, x, u);
    assert_int_equal(gt_sysid_add_episode(&id, x, u, 400), GT_OK);
    gt_tuner *t = make(&id, 1);
    episode(&r, x, u);
    assert_int_equal(gt_tuner_learn_episode(t, x, u, H), GT_OK);
    gt_tuner_info inf;
    gt_tuner_get_info(t, &inf);
    assert_int_equal(inf.learned_transitions, H - rc.smooth_len - 1);
    assert_int_equal(gt_tuner_learn_episode(t, x, u, rc.smooth_len + 1), GT_E_DATA);
    assert_non_null(strstr(gt_tuner_message(t), "no transition"));
    gt_tuner_destroy(t);
}

static void test_learning_allocates_nothing(void **state) {
    (void)state;
    gt_sysid id;
    identify(&id, A2, 40, 1);
    gt_tuner *t = make(&id, 1);
    gt_rng r;
    gt_rng_seed(&r, 2);
    double x[2 * H], u[H];
    episode(&r, x, u);
#if COUNT_ALLOCS
    g_allocs = 0;
    g_counting = 1;
#endif
    gt_status a = gt_tuner_learn_episode(t, x, u, H);
    gt_status b = gt_tuner_learn_episode(t, x, u, 1);
    double f = gt_tuner_unstable_fraction(t, KEP);
#if COUNT_ALLOCS
    g_counting = 0;
    assert_int_equal(g_allocs, 0);
#endif
    assert_int_equal(a, GT_OK);
    assert_int_equal(b, GT_E_INVALID_ARG);
    assert_true(f >= 0 && f <= 1);
    gt_tuner_destroy(t);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_learning_narrows_the_posterior_along_the_closed_loop),
        cmocka_unit_test(test_a_refreshed_precheck_follows_the_plant_the_episodes_ran_on),
        cmocka_unit_test(test_bad_episodes_are_refused_with_a_code_and_change_nothing),
        cmocka_unit_test(test_an_encoder_identifier_rebuilds_the_episode_and_refuses_a_short_one),
        cmocka_unit_test(test_learning_allocates_nothing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
