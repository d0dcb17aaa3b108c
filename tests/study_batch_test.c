/* study_tune_async: the studies' pipeline on several simulated rigs — one rig is study_tune ask
 * for ask; several rigs tell every evaluation exactly once, in completion order, on a clock that
 * never goes back, the same way twice. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "gaintune/gt_rng.h"
#include "bench/study_batch.h"

static const double A2[] = {1.0, 0.05, 0.0, 0.98};
static const double B2[] = {0.00125, 0.05};
static const double Q2[] = {1.0, 0.0, 0.0, 0.1};
static const double R2[] = {0.01};
enum { H = 200, ITERS = 14, MAXLOG = 64 };

static void make_id(gt_sysid *idp) {
    enum { T = 400 };
    gt_sysid id;
    assert_int_equal(gt_sysid_init(&id, 2, 1, NULL), GT_OK);
    static double x[T * 2], u[T];
    gt_rng r;
    gt_rng_seed(&r, 3);
    memset(x, 0, sizeof x);
    for (int t = 0; t < T; ++t) {
        u[t] = gt_rng_normal(&r);
        if (t + 1 == T) break;
        for (int i = 0; i < 2; ++i)
            x[(t + 1) * 2 + i] = A2[i * 2] * x[t * 2] + A2[i * 2 + 1] * x[t * 2 + 1] + B2[i] * u[t] + 0.01 * gt_rng_normal(&r);
    }
    assert_int_equal(gt_sysid_add_episode(&id, x, u, T), GT_OK);
    *idp = id;
}

static void make_post(gt_sysid_post *post) {
    gt_sysid id;
    make_id(&id);
    assert_int_equal(gt_sysid_posterior(&id, post), GT_OK);
}

typedef struct Log {
    int n;
    int index[MAXLOG];
    double z0[MAXLOG], told[MAXLOG], clock[MAXLOG];
    double clk;
    double busy_seconds;
} Log;

static int episode(void *user, const gt_tuner_query *q, study_outcome *o) {
    (void)user;
    double x[2] = {1.0, 0.0}, J = 0;
    o->steps = H;
    for (int t = 0; t < H; ++t) {
        double u = -(q->K[0] * x[0] + q->K[1] * x[1]);
        J += Q2[0] * x[0] * x[0] + Q2[3] * x[1] * x[1] + R2[0] * u * u;
        if (fabs(x[0]) > 100 || !isfinite(J)) { o->steps = t; break; }
        double x0 = A2[0] * x[0] + A2[1] * x[1] + B2[0] * u, x1 = A2[2] * x[0] + A2[3] * x[1] + B2[1] * u;
        x[0] = x0, x[1] = x1;
    }
    o->J = J;
    return 0;
}

/* Durations that differ by evaluation, so completions come out of ask order. */
static double duration(void *user, const gt_tuner_query *q, const study_outcome *o) {
    Log *l = user;
    double d = o->steps * 0.01 + 0.7 * ((q->index * 7) % 5);
    l->busy_seconds += d;
    return d;
}

static int observe(void *user, const gt_tuner *t, const gt_tuner_query *q, const study_outcome *o, double told) {
    (void)t;
    (void)o;
    Log *l = user;
    l->index[l->n] = q->index;
    l->z0[l->n] = q->z[0];
    l->told[l->n] = told;
    l->clock[l->n] = l->clk;
    l->n++;
    return 0;
}

static gt_tuner_settings settings(void) {
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    s.model_samples = 200;
    s.seed = 5;
    return s;
}

static void test_one_rig_is_the_sequential_pipeline_ask_for_ask(void **state) {
    (void)state;
    gt_sysid_post post;
    make_post(&post);
    gt_tuner_settings s = settings();
    static Log a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    char err[256];
    assert_int_equal(study_tune(&s, &post, Q2, R2, ITERS, H, episode, observe, &a, err, sizeof err), 0);
    assert_int_equal(study_tune_async(&s, &post, NULL, NULL, Q2, R2, ITERS, H, 1, episode, duration, observe, &b, &b.clk, err, sizeof err), 0);
    assert_int_equal(a.n, ITERS);
    assert_int_equal(b.n, ITERS);
    assert_memory_equal(a.index, b.index, sizeof(int) * ITERS);
    assert_memory_equal(a.z0, b.z0, sizeof(double) * ITERS);
    assert_memory_equal(a.told, b.told, sizeof(double) * ITERS);
    assert_true(fabs(b.clk - b.busy_seconds) < 1e-9); /* one rig: the clock is the sum */
}

static void test_three_rigs_tell_every_evaluation_once_in_completion_order(void **state) {
    (void)state;
    gt_sysid_post post;
    make_post(&post);
    gt_tuner_settings s = settings();
    static Log a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    char err[256];
    assert_int_equal(study_tune_async(&s, &post, NULL, NULL, Q2, R2, ITERS, H, 3, episode, duration, observe, &a, &a.clk, err, sizeof err), 0);
    assert_int_equal(study_tune_async(&s, &post, NULL, NULL, Q2, R2, ITERS, H, 3, episode, duration, observe, &b, &b.clk, err, sizeof err), 0);
    assert_int_equal(a.n, ITERS);
    int seen[ITERS] = {0}, out_of_order = 0;
    for (int i = 0; i < ITERS; ++i) {
        assert_true(a.index[i] >= 0 && a.index[i] < ITERS);
        seen[a.index[i]]++;
        out_of_order |= a.index[i] != i;
        if (i) assert_true(a.clock[i] >= a.clock[i - 1]);
    }
    for (int i = 0; i < ITERS; ++i) assert_int_equal(seen[i], 1);
    assert_true(out_of_order);
    assert_true(a.clk < 0.6 * a.busy_seconds); /* in parallel */
    assert_memory_equal(a.index, b.index, sizeof(int) * ITERS);
    assert_memory_equal(a.z0, b.z0, sizeof(double) * ITERS);
    assert_memory_equal(a.told, b.told, sizeof(double) * ITERS);
}

static void test_rig_count_out_of_range_is_refused(void **state) {
    (void)state;
    gt_sysid_post post;
    make_post(&post);
    gt_tuner_settings s = settings();
    static Log a;
    char err[256] = "";
    assert_int_equal(study_tune_async(&s, &post, NULL, NULL, Q2, R2, ITERS, H, GT_MAX_PENDING + 1, episode, duration, observe, &a, &a.clk, err, sizeof err), -1);
    assert_non_null(strstr(err, "rigs"));
    assert_int_equal(study_tune_async(&s, &post, NULL, NULL, Q2, R2, ITERS, H, 0, episode, duration, observe, &a, &a.clk, err, sizeof err), -1);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_one_rig_is_the_sequential_pipeline_ask_for_ask),
        cmocka_unit_test(test_three_rigs_tell_every_evaluation_once_in_completion_order),
        cmocka_unit_test(test_rig_count_out_of_range_is_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
