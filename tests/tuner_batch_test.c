/* gt_tuner with evaluations in flight: ask_more while others are pending, tell in completion
 * order, determinism of the session for one completion order, and the rules (initial policy
 * first, capacity, tell of an unknown query). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "gaintune/gt_rng.h"
#include "gaintune/gt_sysid.h"
#include "gaintune/gt_tuner.h"

static const double A2[] = {1.0, 0.05, 0.0, 0.98};
static const double B2[] = {0.00125, 0.05};
static const double Q2[] = {1.0, 0.0, 0.0, 0.1};
static const double R2[] = {0.01};

static void make_post(gt_sysid_post *post) {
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
    assert_int_equal(gt_sysid_posterior(&id, post), GT_OK);
}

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

static gt_tuner *make(const gt_sysid_post *post) {
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    s.model_samples = 200;
    s.seed = 11;
    gt_status st;
    char err[300];
    gt_tuner *t = gt_tuner_create(&s, post, Q2, R2, &st, err, sizeof err);
    if (!t) print_error("gt_tuner_create: %s\n", err);
    assert_non_null(t);
    return t;
}

static void tell(gt_tuner *t, const gt_tuner_query *q) {
    int steps = 200;
    double J = q->verdict == GT_TUNER_RUN ? lq_cost(q->K, &steps) : 0;
    assert_int_equal(gt_tuner_tell(t, q, J, steps, 200, NULL, NULL), GT_OK);
}

enum { RIGS = 3, EVALS = 16 };

/* Three rigs; rig r's episode i takes 1 + ((i·5 + r) mod 4) ticks; rejected queries are told
 * at once. Writes the z of every query (by index) and the order of the tells. */
static void session(const gt_sysid_post *post, double *zs, int *order) {
    gt_tuner *t = make(post);
    gt_tuner_query q[RIGS];
    int busy[RIGS] = {0}, fin[RIGS] = {0}, asks = 0, told = 0, now = 0;
    gt_tuner_query q0;
    assert_int_equal(gt_tuner_ask(t, &q0), GT_OK);
    memcpy(zs, q0.z, sizeof(double) * q0.d);
    asks = 1;
    tell(t, &q0);
    order[told++] = 0;
    while (told < EVALS) {
        for (int r = 0; r < RIGS; ++r)
            while (!busy[r] && asks < EVALS) {
                gt_tuner_query n;
                assert_int_equal(gt_tuner_ask_more(t, &n), GT_OK);
                assert_int_equal(n.index, asks);
                memcpy(zs + (size_t)asks * n.d, n.z, sizeof(double) * n.d);
                ++asks;
                if (n.verdict != GT_TUNER_RUN) {
                    tell(t, &n);
                    order[told++] = n.index;
                    continue;
                }
                q[r] = n;
                busy[r] = 1;
                fin[r] = now + 1 + (n.index * 5 + r) % 4;
            }
        int w = -1;
        for (int r = 0; r < RIGS; ++r)
            if (busy[r] && (w < 0 || fin[r] < fin[w])) w = r;
        if (w < 0) break;
        now = fin[w];
        tell(t, &q[w]);
        order[told++] = q[w].index;
        busy[w] = 0;
    }
    gt_tuner_info inf;
    gt_tuner_get_info(t, &inf);
    assert_int_equal(inf.evaluations, EVALS);
    assert_int_equal(inf.pending, 0);
    gt_tuner_destroy(t);
}

static void test_a_three_rig_session_is_the_same_for_the_same_completion_order(void **state) {
    (void)state;
    gt_sysid_post post;
    make_post(&post);
    double a[EVALS * GT_MAX_DIM], b[EVALS * GT_MAX_DIM];
    int oa[EVALS], ob[EVALS];
    memset(a, 0, sizeof a);
    memset(b, 0, sizeof b);
    session(&post, a, oa);
    session(&post, b, ob);
    assert_memory_equal(oa, ob, sizeof oa);
    assert_memory_equal(a, b, sizeof a);
    int out_of_order = 0;
    for (int i = 0; i < EVALS; ++i) out_of_order |= oa[i] != i;
    assert_true(out_of_order);
}

static void test_pending_queries_get_distinct_points_and_tell_in_any_order(void **state) {
    (void)state;
    gt_sysid_post post;
    make_post(&post);
    gt_tuner *t = make(&post);
    gt_tuner_query q[4], again;
    assert_int_equal(gt_tuner_ask(t, &q[0]), GT_OK);
    assert_int_equal(gt_tuner_ask_more(t, &q[1]), GT_E_STATE); /* the initial policy runs alone */
    assert_non_null(strstr(gt_tuner_message(t), "initial policy"));
    tell(t, &q[0]);
    for (int i = 1; i < 4; ++i) {
        assert_int_equal(gt_tuner_ask_more(t, &q[i]), GT_OK);
        assert_int_equal(q[i].index, i);
    }
    assert_int_equal(gt_tuner_pending(t, NULL, 0), 3);
    assert_int_equal(gt_tuner_ask(t, &again), GT_OK); /* ask returns the oldest pending */
    assert_int_equal(again.index, 1);
    for (int i = 1; i < 4; ++i)
        for (int j = 1; j < i; ++j) assert_memory_not_equal(q[i].z, q[j].z, sizeof(double) * q[i].d);
    gt_tuner_query stale = q[2];
    stale.z[0] += 1e-3;
    assert_int_equal(gt_tuner_tell(t, &stale, 1.0, 200, 200, NULL, NULL), GT_E_STATE);
    tell(t, &q[3]); /* completion order 3, 1, 2 */
    tell(t, &q[1]);
    gt_tuner_query left[GT_MAX_PENDING];
    assert_int_equal(gt_tuner_pending(t, left, GT_MAX_PENDING), 1);
    assert_int_equal(left[0].index, 2);
    tell(t, &q[2]);
    assert_int_equal(gt_tuner_tell(t, &q[2], 1.0, 200, 200, NULL, NULL), GT_E_STATE); /* told twice */
    gt_tuner_info inf;
    gt_tuner_get_info(t, &inf);
    assert_int_equal(inf.evaluations, 4);
    assert_int_equal(inf.pending, 0);
    gt_tuner_destroy(t);
}

static void test_ask_more_stops_at_the_pending_capacity(void **state) {
    (void)state;
    gt_sysid_post post;
    make_post(&post);
    gt_tuner *t = make(&post);
    gt_tuner_query q;
    assert_int_equal(gt_tuner_ask(t, &q), GT_OK);
    tell(t, &q);
    for (int i = 0; i < GT_MAX_PENDING; ++i) assert_int_equal(gt_tuner_ask_more(t, &q), GT_OK);
    assert_int_equal(gt_tuner_ask_more(t, &q), GT_E_CAPACITY);
    assert_non_null(strstr(gt_tuner_message(t), "GT_MAX_PENDING"));
    gt_tuner_destroy(t);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_a_three_rig_session_is_the_same_for_the_same_completion_order),
        cmocka_unit_test(test_pending_queries_get_distinct_points_and_tell_in_any_order),
        cmocka_unit_test(test_ask_more_stops_at_the_pending_capacity),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
