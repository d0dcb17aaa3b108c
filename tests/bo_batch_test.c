/* gt_bo batch suggestions: distinct points, the first point equals the single suggestion, no
 * state change, the same completion order gives the same session, resume from completions
 * plus the pending list, and bad input. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <math.h>
#include <cmocka.h>
#include "gaintune/gt_bo.h"
#include "bo_plain.h"

static double cost(const double *z, int d) {
    double s = 1.0;
    for (int i = 0; i < d; ++i) s += (z[i] - 0.3 - 0.1 * i) * (z[i] - 0.3 - 0.1 * i) + 0.05 * sin(6 * z[i]);
    return s;
}

static gt_bo *make(int d, gt_acq_kind acq) {
    gt_bo_settings s;
    bo_plain_settings(&s, d);
    s.acq = acq;
    s.seed = 5;
    gt_status st;
    gt_bo *bo = gt_bo_create(&s, &st);
    assert_int_equal(st, GT_OK);
    return bo;
}

static void feed(gt_bo *bo, int n) {
    const int d = gt_bo_dim(bo);
    double z[GT_MAX_DIM];
    for (int t = 0; t < n; ++t) {
        assert_int_equal(gt_bo_suggest(bo, z), GT_OK);
        assert_int_equal(gt_bo_observe(bo, z, cost(z, d)), GT_OK);
    }
}

static double dist(const double *a, const double *b, int d) {
    double s = 0;
    for (int k = 0; k < d; ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
    return sqrt(s);
}

static void assert_distinct(const double *z, int q, int d, double tol) {
    for (int i = 0; i < q; ++i)
        for (int j = 0; j < i; ++j) {
            if (!(dist(z + i * d, z + j * d, d) > tol)) print_message("points %d and %d are %g apart\n", j, i, dist(z + i * d, z + j * d, d));
            assert_true(dist(z + i * d, z + j * d, d) > tol);
        }
}

static void test_batch_points_are_distinct_and_in_the_box(void **state) {
    (void)state;
    const gt_acq_kind acqs[3] = {GT_ACQ_UCB, GT_ACQ_EI, GT_ACQ_PI};
    for (int a = 0; a < 3; ++a)
        for (int n = 0; n <= 12; n += 12) { /* before any data, and after 12 observations */
            const int d = 3, q = GT_MAX_PENDING;
            gt_bo *bo = make(d, acqs[a]);
            feed(bo, n);
            double z[GT_MAX_PENDING * 3], lo[3], hi[3];
            assert_int_equal(gt_bo_suggest_batch(bo, NULL, 0, q, z), GT_OK);
            assert_distinct(z, q, d, 1e-3);
            gt_bo_box(bo, lo, hi);
            for (int i = 0; i < q * d; ++i) assert_true(z[i] >= lo[i % d] && z[i] <= hi[i % d]);
            if (n == 0) /* the empty batch starts at the box centre, as gt_bo_suggest */
                for (int k = 0; k < d; ++k) assert_true(z[k] == 0.5);
            gt_bo_destroy(bo);
        }
}

static void test_first_batch_point_is_the_single_suggestion_bit_for_bit(void **state) {
    (void)state;
    gt_bo *bo = make(4, GT_ACQ_UCB);
    feed(bo, 10);
    double one[4], batch[4 * 4], pend[4];
    assert_int_equal(gt_bo_suggest(bo, one), GT_OK);
    assert_int_equal(gt_bo_suggest_batch(bo, NULL, 0, 4, batch), GT_OK);
    assert_memory_equal(one, batch, sizeof one);
    assert_int_equal(gt_bo_suggest_pending(bo, NULL, 0, pend), GT_OK);
    assert_memory_equal(one, pend, sizeof one);
    /* with pending points, the first point of a batch is the pending suggestion */
    assert_int_equal(gt_bo_suggest_pending(bo, batch, 2, pend), GT_OK);
    double rest[2 * 4];
    assert_int_equal(gt_bo_suggest_batch(bo, batch, 2, 2, rest), GT_OK);
    assert_memory_equal(pend, rest, sizeof pend);
    gt_bo_destroy(bo);
}

static void test_a_pending_point_pushes_the_next_suggestion_away(void **state) {
    (void)state;
    const int d = 2;
    gt_bo *bo = make(d, GT_ACQ_UCB);
    feed(bo, 8);
    double z0[2], z1[2];
    assert_int_equal(gt_bo_suggest(bo, z0), GT_OK);
    assert_int_equal(gt_bo_suggest_pending(bo, z0, 1, z1), GT_OK);
    assert_true(dist(z0, z1, d) > 1e-3);
    gt_bo_destroy(bo);
}

static void test_batch_suggestions_change_no_state(void **state) {
    (void)state;
    const int d = 3;
    gt_bo *bo = make(d, GT_ACQ_EI);
    feed(bo, 9);
    double before[3], after[3], lo0[3], hi0[3], lo1[3], hi1[3], z[6 * 3];
    gt_bo_box(bo, lo0, hi0);
    assert_int_equal(gt_bo_suggest(bo, before), GT_OK);
    gt_bo_event ev;
    while (gt_bo_next_event(bo, &ev)) {}
    assert_int_equal(gt_bo_suggest_batch(bo, NULL, 0, 3, z), GT_OK);
    assert_int_equal(gt_bo_suggest_batch(bo, z, 3, 3, z + 9), GT_OK);
    assert_int_equal(gt_gp_fantasy_count(gt_bo_gp(bo)), 0);
    assert_int_equal(gt_bo_count(bo), 9);
    assert_int_equal(gt_bo_next_event(bo, &ev), 0); /* the box moves on completions only */
    gt_bo_box(bo, lo1, hi1);
    assert_memory_equal(lo0, lo1, sizeof lo0);
    assert_memory_equal(hi0, hi1, sizeof hi0);
    assert_int_equal(gt_bo_suggest(bo, after), GT_OK);
    assert_memory_equal(before, after, sizeof before);
    gt_bo_destroy(bo);
}

/* An asynchronous session on `rigs` workers: each completion is observed, then the idle rig is
 * given the next point with the others pending (in the order they were asked). Durations are
 * a fixed function of the evaluation index, so the completion order is fixed. Writes every
 * asked z (evals × d) and the completion order. */
enum { EVALS = 18, D = 3 };
static void async_session(int rigs, double *asked, int *order) {
    gt_bo *bo = make(D, GT_ACQ_UCB);
    double pend[GT_MAX_PENDING * D], finish[GT_MAX_PENDING];
    int idx[GT_MAX_PENDING], asks = 0, done = 0;
    double clock = 0;
    for (int r = 0; r < rigs; ++r) { /* start: one batch for every idle rig */
        idx[r] = asks++;
        finish[r] = 1.0 + 0.37 * ((idx[r] * 5) % 7);
    }
    assert_int_equal(gt_bo_suggest_batch(bo, NULL, 0, rigs, asked), GT_OK);
    while (done < EVALS) {
        int w = 0;
        for (int r = 1; r < rigs; ++r)
            if (finish[r] < finish[w]) w = r;
        clock = finish[w];
        const double *z = asked + idx[w] * D;
        assert_int_equal(gt_bo_observe(bo, z, cost(z, D)), GT_OK);
        order[done++] = idx[w];
        if (asks < EVALS) {
            int np = 0;
            for (int i = 0; i < asks; ++i) /* pending in ask order */
                for (int r = 0; r < rigs; ++r)
                    if (r != w && idx[r] == i) memcpy(pend + D * np++, asked + i * D, sizeof(double) * D);
            assert_int_equal(gt_bo_suggest_pending(bo, pend, np, asked + asks * D), GT_OK);
            idx[w] = asks++;
            finish[w] = clock + 1.0 + 0.37 * ((idx[w] * 5) % 7);
        } else {
            idx[w] = -1;
            finish[w] = INFINITY;
        }
    }
    gt_bo_destroy(bo);
}

static void test_the_same_completion_order_gives_the_same_session(void **state) {
    (void)state;
    double a[EVALS * D], b[EVALS * D];
    int oa[EVALS], ob[EVALS];
    async_session(4, a, oa);
    async_session(4, b, ob);
    assert_memory_equal(oa, ob, sizeof oa);
    assert_memory_equal(a, b, sizeof a);
    int reordered = 0;
    for (int i = 0; i < EVALS; ++i) reordered |= oa[i] != i;
    assert_true(reordered); /* evaluations did complete out of ask order */
    assert_distinct(a, EVALS, D, 1e-4);
}

/* Resume: a fresh BO that re-observes the completions in order and is handed the pending
 * points asks exactly what the live one asked. */
static void test_a_replay_of_completions_and_pending_points_resumes_exactly(void **state) {
    (void)state;
    gt_bo *live = make(D, GT_ACQ_UCB);
    double z[4 * D], next_live[D], next_replay[D];
    feed(live, 5);
    assert_int_equal(gt_bo_suggest_batch(live, NULL, 0, 4, z), GT_OK);
    assert_int_equal(gt_bo_observe(live, z + 2 * D, cost(z + 2 * D, D)), GT_OK); /* the third completes first */
    double pend[3 * D];
    memcpy(pend, z, sizeof(double) * 2 * D);
    memcpy(pend + 2 * D, z + 3 * D, sizeof(double) * D);
    assert_int_equal(gt_bo_suggest_pending(live, pend, 3, next_live), GT_OK);
    gt_bo *replay = make(D, GT_ACQ_UCB);
    feed(replay, 5);
    assert_int_equal(gt_bo_observe(replay, z + 2 * D, cost(z + 2 * D, D)), GT_OK);
    assert_int_equal(gt_bo_suggest_pending(replay, pend, 3, next_replay), GT_OK);
    assert_memory_equal(next_live, next_replay, sizeof next_live);
    gt_bo_destroy(live);
    gt_bo_destroy(replay);
}

static void test_bad_batch_input_is_rejected_with_a_message(void **state) {
    (void)state;
    gt_bo *bo = make(2, GT_ACQ_UCB);
    feed(bo, 3);
    double z[GT_MAX_PENDING * 2 + 2], pend[4] = {0.1, 0.2, NAN, 0.3};
    assert_int_equal(gt_bo_suggest_batch(bo, NULL, 0, GT_MAX_PENDING + 1, z), GT_E_CAPACITY);
    assert_non_null(strstr(gt_bo_message(bo), "GT_MAX_PENDING"));
    assert_int_equal(gt_bo_suggest_batch(bo, pend, GT_MAX_PENDING, 1, z), GT_E_CAPACITY);
    assert_int_equal(gt_bo_suggest_batch(bo, NULL, 0, 0, z), GT_E_INVALID_ARG);
    assert_int_equal(gt_bo_suggest_batch(bo, NULL, 2, 1, z), GT_E_INVALID_ARG);
    assert_int_equal(gt_bo_suggest_batch(bo, NULL, 0, 1, NULL), GT_E_INVALID_ARG);
    assert_int_equal(gt_bo_suggest_pending(bo, pend, 2, z), GT_E_NOT_FINITE);
    assert_non_null(strstr(gt_bo_message(bo), "pending_z[2] (point 1)"));
    assert_int_equal(gt_bo_suggest_pending(bo, pend, 1, z), GT_OK);
    assert_string_equal(gt_bo_message(bo), "");
    /* a pending point equal to an observation is accepted (the fantasy may be skipped) */
    double best[2], J;
    assert_int_equal(gt_bo_best(bo, best, &J), GT_OK);
    assert_int_equal(gt_bo_suggest_pending(bo, best, 1, z), GT_OK);
    gt_bo_destroy(bo);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_batch_points_are_distinct_and_in_the_box),
        cmocka_unit_test(test_first_batch_point_is_the_single_suggestion_bit_for_bit),
        cmocka_unit_test(test_a_pending_point_pushes_the_next_suggestion_away),
        cmocka_unit_test(test_batch_suggestions_change_no_state),
        cmocka_unit_test(test_the_same_completion_order_gives_the_same_session),
        cmocka_unit_test(test_a_replay_of_completions_and_pending_points_resumes_exactly),
        cmocka_unit_test(test_bad_batch_input_is_rejected_with_a_message),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
