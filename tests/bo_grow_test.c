/* gt_bo's box rules beyond DDA (bo_grow.cpp): shrink on failures, accelerated and
 * dimension-normalised growth when flat, the GP flatness test, and no allocation after create. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <math.h>
#include <cmocka.h>
#include "gaintune/gt_bo.h"
#include "bo_plain.h"
#include "alloc_count.h"

/* Smooth test cost > 0 with its minimum at m (per dimension). */
static double cost(const double *z, int d, const double *m) {
    double s = 1.0;
    for (int i = 0; i < d; ++i) s += (z[i] - m[i]) * (z[i] - m[i]) * (1.0 + 0.3 * i);
    return s;
}

static gt_bo *make(const gt_bo_settings *s) {
    gt_status st;
    gt_bo *bo = gt_bo_create(s, &st);
    assert_int_equal(st, GT_OK);
    assert_non_null(bo);
    return bo;
}

/* Pops every queued event; returns how many were of kind k, the last of them in *last. */
static int drain(gt_bo *bo, gt_bo_event_kind k, gt_bo_event *last) {
    gt_bo_event ev;
    int n = 0;
    while (gt_bo_next_event(bo, &ev))
        if (ev.kind == k) *last = ev, ++n;
    return n;
}

/* Shrink on failures: a 2-D box [0, 4]^2, the incumbent at (1, 1) (first observation); the
 * shrink fires after shrink_fails consecutive observations costing more than best + rel·best
 * (or told as failed), contracts every side by shrink_frac about the incumbent, never below
 * shrink_min of the initial width; an improvement or a cost within rel resets the count. */
static void test_shrink_fires_on_consecutive_worse_costs_and_not_on_improvements(void **state) {
    (void)state;
    gt_bo_settings s;
    bo_plain_settings(&s, 2);
    for (int k = 0; k < 2; ++k) s.lo[k] = 0, s.hi[k] = 4;
    s.domain = GT_BO_VANILLA; /* no DDA step between the observations */
    s.adapt.shrink_fails = 2;
    s.adapt.shrink_rel = 0.1;
    s.adapt.shrink_frac = 0.5;
    s.adapt.shrink_min = 0.3;
    gt_bo *bo = make(&s);
    const double zb[2] = {1, 1}, z2[2] = {3, 3.5}, z3[2] = {0.5, 2.5};
    double lo[2], hi[2];
    gt_bo_event ev;
    assert_int_equal(gt_bo_observe(bo, zb, 10.0), GT_OK);
    /* alternating: a cost within 10 % of the best, then an improvement, then one worse cost
     * followed by an improvement: never two failures in a row */
    double J = 10.0;
    for (int t = 0; t < 4; ++t) {
        assert_int_equal(gt_bo_observe(bo, z2, (t % 2 ? 3.0 : 1.05) * J), GT_OK);
        J *= 0.9;
        assert_int_equal(gt_bo_observe(bo, zb, J), GT_OK);
    }
    assert_int_equal(drain(bo, GT_BO_EVENT_SHRINK, &ev), 0);
    gt_bo_box(bo, lo, hi);
    assert_true(lo[0] == 0 && hi[0] == 4 && lo[1] == 0 && hi[1] == 4);
    /* two consecutive worse costs: one shrink about the incumbent (1, 1) */
    assert_int_equal(gt_bo_observe(bo, z2, 3 * J), GT_OK);
    assert_int_equal(drain(bo, GT_BO_EVENT_SHRINK, &ev), 0);
    assert_int_equal(gt_bo_observe(bo, z3, 2 * J), GT_OK);
    assert_int_equal(drain(bo, GT_BO_EVENT_SHRINK, &ev), 1);
    assert_int_equal(ev.iteration, gt_bo_count(bo));
    gt_bo_box(bo, lo, hi);
    for (int k = 0; k < 2; ++k) {
        assert_true(fabs(lo[k] - 0.5) < 1e-12 && fabs(hi[k] - 2.5) < 1e-12); /* 1 − 0.5·1, 1 + 0.5·3 */
        assert_true(ev.lo_old[k] == 0 && ev.hi_old[k] == 4 && ev.lo_new[k] == lo[k] && ev.hi_new[k] == hi[k]);
    }
    /* failed evaluations count whatever their cost (here the best's own); the box shrinks
     * every second one and never goes below 0.3 × 4 */
    int shrinks = 0;
    for (int t = 0; t < 12; ++t) {
        assert_int_equal(gt_bo_observe_failed(bo, z3, J), GT_OK);
        shrinks += drain(bo, GT_BO_EVENT_SHRINK, &ev);
        gt_bo_box(bo, lo, hi);
        for (int k = 0; k < 2; ++k) assert_true(hi[k] - lo[k] >= 0.3 * 4 - 1e-12 && lo[k] <= 1 && hi[k] >= 1);
    }
    assert_int_equal(shrinks, 1); /* width 2 → 1.2 (the minimum), then no further move */
    for (int k = 0; k < 2; ++k) assert_true(fabs(hi[k] - lo[k] - 1.2) < 1e-12);
    gt_bo_destroy(bo);
}

/* Growth when flat with flat_accel 2: the k-th growth in a row moves every face by 2^(k−1)
 * widths (width × 3, × 5, × 9), and a clear new best restarts the sequence (× 3). */
static void test_growth_when_flat_accelerates_while_it_stays_flat(void **state) {
    (void)state;
    gt_bo_settings s;
    bo_plain_settings(&s, 1);
    s.adapt.flat_rel = 0.01;
    s.adapt.flat_window = 2;
    s.adapt.flat_frac = 1.0;
    s.adapt.flat_accel = 2.0;
    gt_bo *bo = make(&s);
    double z;
    gt_bo_event ev;
    const double ratio[4] = {3, 5, 9, 3};
    int grows = 0;
    for (int t = 0; t < 8; ++t) {
        assert_int_equal(gt_bo_suggest(bo, &z), GT_OK);
        double J = 1.0 + 0.001 * (t % 2 ? 1 : 2) + 1e-5 * t;
        if (t >= 6) J = t == 6 ? 0.5 : 0.501; /* a clear new best, then flat again */
        assert_int_equal(gt_bo_observe(bo, &z, J), GT_OK);
        if (drain(bo, GT_BO_EVENT_GROW, &ev)) {
            assert_true(grows < 4);
            const double r = (ev.hi_new[0] - ev.lo_new[0]) / (ev.hi_old[0] - ev.lo_old[0]);
            assert_true(fabs(r - ratio[grows]) < 1e-9);
            ++grows;
        }
    }
    assert_int_equal(grows, 4);
    gt_bo_destroy(bo);
}

/* flat_dim_norm: in 4-D a growth when flat with flat_frac 1 multiplies the volume by 9 (each side
 * by 3^(1/2)), as one with flat_frac 1 does in 2-D; without it by 3^4. */
static void test_dimension_normalised_growth_when_flat_keeps_the_volume_step(void **state) {
    (void)state;
    for (int norm = 0; norm < 2; ++norm) {
        gt_bo_settings s;
        bo_plain_settings(&s, 4);
        s.adapt.flat_rel = 0.01;
        s.adapt.flat_window = 2;
        s.adapt.flat_frac = 1.0;
        s.adapt.flat_dim_norm = norm;
        s.adapt.dda_gamma = 1e-9; /* DDA's step ~0: only the growth moves the box */
        gt_bo *bo = make(&s);
        double z[4];
        gt_bo_event ev;
        for (int t = 0; t < 2; ++t) {
            assert_int_equal(gt_bo_suggest(bo, z), GT_OK);
            assert_int_equal(gt_bo_observe(bo, z, 1.0 + 0.001 * t), GT_OK);
        }
        assert_int_equal(drain(bo, GT_BO_EVENT_GROW, &ev), 1);
        double v = 1;
        for (int k = 0; k < 4; ++k) v *= (ev.hi_new[k] - ev.lo_new[k]) / (ev.hi_old[k] - ev.lo_old[k]);
        assert_true(fabs(v - (norm ? 9.0 : 81.0)) < 1e-9);
        gt_bo_destroy(bo);
    }
}

/* flat_gp: in 2-D, with a window the cost test never fills, nearly equal costs (0.01 % apart)
 * make the GP flat over the box and grow it by flat_gp_frac (width × 2) from observation
 * d + 1 = 3 on (fewer points do not fix a slope in every direction); costs of a bowl spanning
 * far more than flat_rel never do; flat_gp 0 never. */
static void test_gp_flatness_grows_on_a_flat_gp_and_not_on_a_sloped_one(void **state) {
    (void)state;
    const double m[2] = {0.9, 0.2};
    for (int c = 0; c < 3; ++c) { /* 0: flat costs, 1: sloped costs, 2: flat costs, flat_gp 0 */
        gt_bo_settings s;
        bo_plain_settings(&s, 2);
        s.adapt.flat_rel = 0.01;
        s.adapt.flat_window = 50;
        s.adapt.flat_gp = c != 2;
        s.adapt.flat_gp_kappa = 1.0;
        s.adapt.flat_gp_frac = 0.5;
        s.adapt.dda_gamma = 1e-9; /* DDA's step ~0: only the growth moves the box */
        gt_bo *bo = make(&s);
        double z[2];
        gt_bo_event ev;
        int grows = 0, first = 0;
        for (int t = 0; t < 6; ++t) {
            assert_int_equal(gt_bo_suggest(bo, z), GT_OK);
            const double J = c == 1 ? 10 * cost(z, 2, m) : 1.0 + 1e-4 * (t % 2);
            assert_int_equal(gt_bo_observe(bo, z, J), GT_OK);
            const int g = drain(bo, GT_BO_EVENT_GROW, &ev);
            if (g && !grows) {
                first = t + 1;
                for (int k = 0; k < 2; ++k)
                    assert_true(fabs((ev.hi_new[k] - ev.lo_new[k]) / (ev.hi_old[k] - ev.lo_old[k]) - 2.0) < 1e-9);
            }
            grows += g;
        }
        if (c == 0) {
            assert_int_equal(first, 3);
            assert_true(grows >= 1);
        } else {
            assert_int_equal(grows, 0);
        }
        gt_bo_destroy(bo);
    }
}

/* The shrink and growth rules run inside observe: after create nothing allocates. */
static void test_shrink_and_growth_allocate_nothing_after_create(void **state) {
    (void)state;
    gt_bo_settings s;
    bo_plain_settings(&s, 3);
    s.adapt.flat_rel = 0.01;
    s.adapt.flat_window = 2;
    s.adapt.flat_accel = 2;
    s.adapt.shrink_fails = 1;
    s.adapt.flat_gp = 1;
    gt_bo *bo = make(&s);
    const double m[3] = {0.5, 0.5, 0.5};
    double z[3];
#if COUNT_ALLOCS
    g_allocs = 0;
    g_counting = 1;
#endif
    int shrinks = 0, grows = 0;
    for (int t = 0; t < 12; ++t) {
        assert_int_equal(gt_bo_suggest(bo, z), GT_OK);
        const double J = t < 4 ? 1.0 + 0.001 * (t % 2) + 1e-5 * t : (t == 4 ? 0.5 : cost(z, 3, m) + 10.0);
        assert_int_equal(t % 3 == 2 ? gt_bo_observe_failed(bo, z, J) : gt_bo_observe(bo, z, J), GT_OK);
        gt_bo_event ev;
        while (gt_bo_next_event(bo, &ev)) shrinks += ev.kind == GT_BO_EVENT_SHRINK, grows += ev.kind == GT_BO_EVENT_GROW;
    }
#if COUNT_ALLOCS
    g_counting = 0;
    assert_int_equal(g_allocs, 0);
#endif
    assert_true(shrinks > 0 && grows > 0); /* both rules ran */
    gt_bo_destroy(bo);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shrink_fires_on_consecutive_worse_costs_and_not_on_improvements),
        cmocka_unit_test(test_growth_when_flat_accelerates_while_it_stays_flat),
        cmocka_unit_test(test_dimension_normalised_growth_when_flat_keeps_the_volume_step),
        cmocka_unit_test(test_gp_flatness_grows_on_a_flat_gp_and_not_on_a_sloped_one),
        cmocka_unit_test(test_shrink_and_growth_allocate_nothing_after_create),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
