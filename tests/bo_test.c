/* gt_bo: the ask/tell loop, domains and their events, determinism, and bad input. */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <math.h>
#include <cmocka.h>
#include "gaintune/gt_bo.h"
#include "bo_plain.h"
#include "gaintune/gt_rng.h"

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

static void run(gt_bo *bo, int iters, const double *m) {
    int d = gt_bo_dim(bo);
    double z[GT_MAX_DIM];
    for (int t = 0; t < iters; ++t) {
        assert_int_equal(gt_bo_suggest(bo, z), GT_OK);
        assert_int_equal(gt_bo_observe(bo, z, cost(z, d, m)), GT_OK);
    }
}

static void test_first_suggestion_is_the_initial_box_centre_and_observe_needs_no_suggest(void **state) {
    (void)state;
    gt_bo_settings s;
    bo_plain_settings(&s, 2);
    s.lo[0] = -1; s.hi[0] = 3; s.lo[1] = 2; s.hi[1] = 2.5;
    gt_bo *bo = make(&s);
    double z[2], J;
    assert_int_equal(gt_bo_best(bo, z, &J), GT_E_STATE);
    assert_int_equal(gt_bo_optimum(bo, z), GT_E_STATE);
    assert_int_equal(gt_bo_suggest(bo, z), GT_OK);
    assert_true(z[0] == 1 && z[1] == 2.25);
    double z0[2] = {0.1, 2.1}; /* the caller's initial policy, observed without a suggestion */
    assert_int_equal(gt_bo_observe(bo, z0, 5.0), GT_OK);
    assert_int_equal(gt_bo_count(bo), 1);
    assert_int_equal(gt_bo_best(bo, z, &J), GT_OK);
    assert_true(z[0] == 0.1 && z[1] == 2.1 && J == 5.0);
    assert_int_equal(gt_bo_suggest(bo, z), GT_OK);
    double lo[2], hi[2];
    gt_bo_box(bo, lo, hi);
    for (int k = 0; k < 2; ++k) assert_true(z[k] >= lo[k] && z[k] <= hi[k]);
    gt_bo_destroy(bo);
}

static void test_converges_on_a_quadratic_inside_the_box(void **state) {
    (void)state;
    const double m[3] = {0.3, 0.7, 0.55};
    gt_acq_kind kinds[3] = {GT_ACQ_UCB, GT_ACQ_EI, GT_ACQ_PI};
    for (int k = 0; k < 3; ++k) {
        gt_bo_settings s;
        bo_plain_settings(&s, 3);
        s.domain = GT_BO_VANILLA;
        s.acq = kinds[k];
        s.kernel = k == 1 ? GT_GP_SE_ARD : GT_GP_MATERN52_ARD;
        s.adapt.ucb_schedule = k == 0 ? GT_BO_UCB_SRINIVAS : GT_BO_UCB_CONSTANT;
        gt_bo *bo = make(&s);
        run(bo, 30, m);
        double z[3], J, opt[3];
        assert_int_equal(gt_bo_best(bo, z, &J), GT_OK);
        print_message("acq %d: best J - 1 = %g\n", k, J - 1);
        assert_true(J - 1 < 0.02);
        assert_int_equal(gt_bo_optimum(bo, opt), GT_OK);
        for (int i = 0; i < 3; ++i) assert_true(fabs(opt[i] - m[i]) < 0.1);
        gt_bo_destroy(bo);
    }
}

static void test_same_seed_gives_the_same_run_and_another_seed_another(void **state) {
    (void)state;
    const double m[2] = {0.2, 0.9};
    gt_bo_settings s;
    bo_plain_settings(&s, 2);
    s.seed = 42;
    gt_bo *a = make(&s), *b = make(&s);
    s.seed = 43;
    gt_bo *c = make(&s);
    double za[2], zb[2], zc[2];
    int differ = 0;
    for (int t = 0; t < 15; ++t) {
        assert_int_equal(gt_bo_suggest(a, za), GT_OK);
        assert_int_equal(gt_bo_suggest(b, zb), GT_OK);
        assert_int_equal(gt_bo_suggest(c, zc), GT_OK);
        assert_memory_equal(za, zb, sizeof za);
        differ += memcmp(za, zc, sizeof za) != 0;
        assert_int_equal(gt_bo_observe(a, za, cost(za, 2, m)), GT_OK);
        assert_int_equal(gt_bo_observe(b, zb, cost(zb, 2, m)), GT_OK);
        assert_int_equal(gt_bo_observe(c, zc, cost(zc, 2, m)), GT_OK);
    }
    assert_true(differ > 0);
    gt_bo_destroy(a);
    gt_bo_destroy(b);
    gt_bo_destroy(c);
}

/* Crash resume: a fresh object re-observing the journal ends in the same state, whatever the
 * number of suggest calls the first object made. */
static void test_replaying_the_journal_resumes_bit_for_bit(void **state) {
    (void)state;
    const double m[2] = {2.5, -0.4}; /* outside the box: DDA grows it */
    gt_bo_settings s;
    bo_plain_settings(&s, 2);
    s.seed = 9;
    gt_bo *a = make(&s);
    double Z[20][2], J[20], z[2];
    for (int t = 0; t < 20; ++t) {
        for (int extra = 0; extra < t % 3; ++extra) assert_int_equal(gt_bo_suggest(a, z), GT_OK);
        assert_int_equal(gt_bo_suggest(a, Z[t]), GT_OK);
        J[t] = cost(Z[t], 2, m);
        assert_int_equal(gt_bo_observe(a, Z[t], J[t]), GT_OK);
    }
    gt_bo *b = make(&s);
    for (int t = 0; t < 20; ++t) assert_int_equal(gt_bo_observe(b, Z[t], J[t]), GT_OK);
    double la[2], ha[2], lb[2], hb[2], za[2], zb[2];
    gt_bo_box(a, la, ha);
    gt_bo_box(b, lb, hb);
    assert_memory_equal(la, lb, sizeof la);
    assert_memory_equal(ha, hb, sizeof ha);
    assert_true(ha[0] > 1.0); /* the replay covered real DDA growth */
    assert_int_equal(gt_bo_suggest(a, za), GT_OK);
    assert_int_equal(gt_bo_suggest(b, zb), GT_OK);
    assert_memory_equal(za, zb, sizeof za);
    gt_bo_event ea, eb;
    int na = 0;
    while (gt_bo_next_event(a, &ea)) {
        assert_int_equal(gt_bo_next_event(b, &eb), 1);
        assert_memory_equal(&ea, &eb, sizeof ea);
        ++na;
    }
    assert_true(na > 0);
    assert_int_equal(gt_bo_next_event(b, &eb), 0);
    gt_bo_destroy(a);
    gt_bo_destroy(b);
}

/* incremental = 0 refactorises after each observation: the same factor, so the same run. */
static void test_incremental_and_full_factorisation_give_the_same_run(void **state) {
    (void)state;
    const double m[2] = {1.7, 0.2};
    gt_bo_settings s;
    bo_plain_settings(&s, 2);
    gt_bo *a = make(&s);
    s.incremental = 0;
    gt_bo *b = make(&s);
    double za[2], zb[2];
    for (int t = 0; t < 15; ++t) {
        assert_int_equal(gt_bo_suggest(a, za), GT_OK);
        assert_int_equal(gt_bo_suggest(b, zb), GT_OK);
        assert_true(fabs(za[0] - zb[0]) < 1e-9 && fabs(za[1] - zb[1]) < 1e-9);
        assert_int_equal(gt_bo_observe(a, za, cost(za, 2, m)), GT_OK);
        assert_int_equal(gt_bo_observe(b, za, cost(za, 2, m)), GT_OK);
    }
    gt_bo_destroy(a);
    gt_bo_destroy(b);
}

static void test_dda_grows_the_face_toward_the_optimum_and_reports_it(void **state) {
    (void)state;
    const double m[2] = {3.0, 0.5}; /* beyond the upper face of dim 0, inside in dim 1 */
    gt_bo_settings s;
    bo_plain_settings(&s, 2);
    s.clamp_hi[0] = 10;
    gt_bo *bo = make(&s);
    double z[2], lo[2], hi[2];
    int events = 0, grew0 = 0;
    for (int t = 0; t < 25; ++t) {
        double lo0[2], hi0[2];
        gt_bo_box(bo, lo0, hi0);
        assert_int_equal(gt_bo_suggest(bo, z), GT_OK);
        assert_int_equal(gt_bo_observe(bo, z, cost(z, 2, m)), GT_OK);
        gt_bo_event ev;
        while (gt_bo_next_event(bo, &ev)) {
            ++events;
            assert_int_equal(ev.kind, GT_BO_EVENT_DDA);
            assert_int_equal(ev.iteration, t + 1);
            assert_int_equal(ev.dim, 2);
            assert_memory_equal(ev.lo_old, lo0, sizeof lo0);
            assert_memory_equal(ev.hi_old, hi0, sizeof hi0);
            gt_bo_box(bo, lo, hi);
            assert_memory_equal(ev.lo_new, lo, sizeof lo);
            assert_memory_equal(ev.hi_new, hi, sizeof hi);
            for (int k = 0; k < 2; ++k) { /* the reported faces are exactly the ones that moved */
                assert_int_equal((ev.moved_lo >> k) & 1u, ev.lo_new[k] < ev.lo_old[k]);
                assert_int_equal((ev.moved_hi >> k) & 1u, ev.hi_new[k] > ev.hi_old[k]);
                double w = hi0[k] - lo0[k];
                assert_true(ev.lo_old[k] - ev.lo_new[k] <= s.adapt.dda_cap * w + 1e-12);
                assert_true(ev.hi_new[k] - ev.hi_old[k] <= s.adapt.dda_cap * w + 1e-12);
            }
            grew0 += (ev.moved_hi & 1u) != 0;
        }
    }
    gt_bo_box(bo, lo, hi);
    print_message("DDA: %d events, %d on the upper face of dim 0; box [%g, %g] x [%g, %g]\n", events, grew0, lo[0], hi[0], lo[1], hi[1]);
    assert_true(grew0 > 0);
    assert_true(lo[0] == 0.0);   /* the lower face of dim 0 never moved */
    assert_true(hi[0] > 2.5);    /* grew to cover the optimum */
    assert_true(hi[0] <= 10.0);
    double J;
    assert_int_equal(gt_bo_best(bo, z, &J), GT_OK);
    assert_true(fabs(z[0] - 3.0) < 0.3);
    gt_bo_destroy(bo);
}

/* Cost nearly constant (within 0.2 %) inside and around the box: growth when flat triples the
 * box every flat_window observations; a cost that varies by more than flat_rel never grows it. */
static void test_growth_when_flat_widens_every_face_and_only_when_flat(void **state) {
    (void)state;
    for (int flat = 0; flat < 2; ++flat) {
        gt_bo_settings s;
        bo_plain_settings(&s, 2);
        s.adapt.flat_rel = 0.01;
        s.adapt.flat_window = 3;
        s.adapt.flat_frac = 1.0;
        gt_bo *bo = make(&s);
        const double m[2] = {0.5, 0.5};
        double z[2], lo[2], hi[2];
        int grows = 0;
        for (int t = 0; t < 9; ++t) {
            assert_int_equal(gt_bo_suggest(bo, z), GT_OK);
            const double J = flat ? 1.0 + 0.001 * ((t * 7) % 3) : cost(z, 2, m) + 0.5 * t;
            assert_int_equal(gt_bo_observe(bo, z, J), GT_OK);
            gt_bo_event ev;
            while (gt_bo_next_event(bo, &ev)) {
                if (ev.kind != GT_BO_EVENT_GROW) continue;
                ++grows;
                assert_int_equal(ev.iteration % 3, 0); /* every flat_window observations */
                for (int k = 0; k < 2; ++k) {          /* each face out by one old width */
                    const double w = ev.hi_old[k] - ev.lo_old[k];
                    assert_true(fabs(ev.lo_new[k] - (ev.lo_old[k] - w)) < 1e-12);
                    assert_true(fabs(ev.hi_new[k] - (ev.hi_old[k] + w)) < 1e-12);
                }
            }
        }
        gt_bo_box(bo, lo, hi);
        if (flat) {
            assert_int_equal(grows, 3);
            assert_true(fabs(hi[0] - lo[0] - 27.0) < 1e-9); /* width × 3 three times */
        } else {
            assert_int_equal(grows, 0);
        }
        gt_bo_destroy(bo);
    }
}

static void test_dda_never_grows_past_the_clamp(void **state) {
    (void)state;
    const double m[1] = {5.0};
    gt_bo_settings s;
    bo_plain_settings(&s, 1);
    s.clamp_hi[0] = 1.6;
    gt_bo *bo = make(&s);
    run(bo, 20, m);
    double lo, hi;
    gt_bo_box(bo, &lo, &hi);
    assert_true(hi == 1.6 && lo == 0.0);
    gt_bo_destroy(bo);
}

static void test_vd_doubles_the_volume_every_k_observations(void **state) {
    (void)state;
    const double m[2] = {0.5, 0.5};
    gt_bo_settings s;
    bo_plain_settings(&s, 2);
    s.domain = GT_BO_VD; /* k = 3d = 6 */
    gt_bo *bo = make(&s);
    double lo[2], hi[2];
    for (int t = 1; t <= 13; ++t) {
        run(bo, 1, m);
        gt_bo_box(bo, lo, hi);
        double v = (hi[0] - lo[0]) * (hi[1] - lo[1]);
        double want = t < 6 ? 1 : (t < 12 ? 2 : 4);
        assert_true(fabs(v - want) < 1e-12);
        assert_true(fabs(lo[0] + hi[0] - 1) < 1e-12); /* about the centre */
        gt_bo_event ev;
        int got = gt_bo_next_event(bo, &ev);
        assert_int_equal(got, t == 6 || t == 12);
        if (got) assert_true(ev.kind == GT_BO_EVENT_VD && ev.iteration == t && ev.moved_lo == 3 && ev.moved_hi == 3);
    }
    gt_bo_destroy(bo);
}

static void test_vanilla_box_is_fixed_and_ubq_uses_its_safety_box(void **state) {
    (void)state;
    const double m[2] = {3.0, 3.0};
    gt_bo_settings s;
    bo_plain_settings(&s, 2);
    s.domain = GT_BO_VANILLA;
    gt_bo *bo = make(&s);
    run(bo, 12, m);
    double lo[2], hi[2], z[2];
    gt_bo_box(bo, lo, hi);
    assert_true(lo[0] == 0 && hi[0] == 1 && lo[1] == 0 && hi[1] == 1);
    gt_bo_event ev;
    assert_int_equal(gt_bo_next_event(bo, &ev), 0);
    gt_bo_destroy(bo);
    s.domain = GT_BO_UBQ;
    s.clamp_lo[1] = -2;
    bo = make(&s);
    gt_bo_box(bo, lo, hi);
    assert_true(lo[0] == 0.5 - 5 && hi[0] == 0.5 + 5 && lo[1] == -2 && hi[1] == 5.5);
    assert_int_equal(gt_bo_suggest(bo, z), GT_OK);
    assert_true(z[0] == 0.5 && z[1] == 0.5); /* the initial box centre, not the safety box's */
    run(bo, 15, m);
    double J;
    assert_int_equal(gt_bo_best(bo, z, &J), GT_OK);
    assert_true(z[0] > 1.0 && z[1] > 1.0); /* it left the initial box toward the optimum */
    gt_bo_destroy(bo);
}

static void test_rembo_suggests_in_its_box_and_maps_into_the_parameter_box(void **state) {
    (void)state;
    enum { D = 10, DE = 2 };
    gt_bo_settings s;
    bo_plain_settings(&s, DE);
    s.domain = GT_BO_REMBO;
    s.param_dim = D;
    for (int i = 0; i < D; ++i) { s.map_c[i] = i; s.rembo_half[i] = 0.5; }
    gt_bo *bo = make(&s);
    assert_int_equal(gt_bo_param_dim(bo), D);
    double lo[DE], hi[DE], y[DE], th[D], m[D];
    gt_bo_box(bo, lo, hi);
    for (int j = 0; j < DE; ++j) assert_true(fabs(hi[j] - sqrt(2.0)) < 1e-15 && lo[j] == -hi[j]);
    for (int i = 0; i < D; ++i) m[i] = i + 0.2;
    for (int t = 0; t < 12; ++t) {
        assert_int_equal(gt_bo_suggest(bo, y), GT_OK);
        for (int j = 0; j < DE; ++j) assert_true(y[j] >= lo[j] && y[j] <= hi[j]);
        assert_int_equal(gt_bo_to_param(bo, y, th), GT_OK);
        for (int i = 0; i < D; ++i) assert_true(th[i] >= i - 0.5 && th[i] <= i + 0.5);
        if (t == 0) for (int i = 0; i < D; ++i) assert_true(th[i] == i);
        assert_int_equal(gt_bo_observe(bo, y, cost(th, D, m)), GT_OK);
    }
    gt_bo_destroy(bo);
}

static void test_affine_map_gives_c_plus_T_z(void **state) {
    (void)state;
    gt_bo_settings s;
    bo_plain_settings(&s, 2);
    s.map = GT_BO_MAP_AFFINE;
    s.param_dim = 3;
    double c[3] = {1, -1, 0.5}, T[6] = {1, 0, 0, 2, 0.5, -0.5};
    memcpy(s.map_c, c, sizeof c);
    memcpy(s.map_T, T, sizeof T);
    gt_bo *bo = make(&s);
    double z[2] = {0.4, -2}, th[3];
    assert_int_equal(gt_bo_to_param(bo, z, th), GT_OK);
    assert_true(th[0] == 1.4 && th[1] == -5 && th[2] == 0.5 + 0.2 + 1);
    z[1] = NAN;
    assert_int_equal(gt_bo_to_param(bo, z, th), GT_E_NOT_FINITE);
    gt_bo_destroy(bo);
}

static void test_bad_observations_get_their_error_and_change_nothing(void **state) {
    (void)state;
    const double m[2] = {0.3, 0.3};
    gt_bo_settings s;
    bo_plain_settings(&s, 2);
    gt_bo *bo = make(&s);
    run(bo, 6, m);
    double z0[2], z1[2], lo0[2], hi0[2], lo1[2], hi1[2];
    assert_int_equal(gt_bo_suggest(bo, z0), GT_OK);
    gt_bo_box(bo, lo0, hi0);
    double nz[2] = {0.1, NAN}, ok[2] = {0.1, 0.2};
    assert_int_equal(gt_bo_observe(bo, nz, 2.0), GT_E_NOT_FINITE);
    assert_true(strstr(gt_bo_message(bo), "z[1]") != NULL);
    assert_int_equal(gt_bo_observe(bo, ok, NAN), GT_E_NOT_FINITE);
    assert_int_equal(gt_bo_observe(bo, ok, INFINITY), GT_E_NOT_FINITE);
    assert_int_equal(gt_bo_observe(bo, ok, 0.0), GT_E_NOT_POSITIVE);
    assert_int_equal(gt_bo_observe(bo, ok, -1.0), GT_E_NOT_POSITIVE);
    assert_true(strstr(gt_bo_message(bo), "> 0") != NULL);
    assert_int_equal(gt_bo_observe(bo, NULL, 1.0), GT_E_INVALID_ARG);
    assert_int_equal(gt_bo_observe_n(bo, ok, 3, 1.0), GT_E_DIMENSION);
    assert_true(strstr(gt_bo_message(bo), "3 entries") != NULL);
    assert_int_equal(gt_bo_count(bo), 6);
    gt_bo_box(bo, lo1, hi1);
    assert_memory_equal(lo0, lo1, sizeof lo0);
    assert_memory_equal(hi0, hi1, sizeof hi0);
    assert_int_equal(gt_bo_suggest(bo, z1), GT_OK);
    assert_memory_equal(z0, z1, sizeof z0);
    assert_string_equal(gt_bo_message(bo), "");
    gt_bo_destroy(bo);
}

/* Aborted episodes are journaled with the initial policy's cost at the same point, again and
 * again: repeated points must not break the factorisation. */
static void test_repeated_points_are_accepted(void **state) {
    (void)state;
    gt_bo_settings s;
    bo_plain_settings(&s, 3);
    gt_bo *bo = make(&s);
    double z0[3] = {0.5, 0.5, 0.5}, z[3];
    for (int t = 0; t < 40; ++t) {
        assert_int_equal(gt_bo_observe(bo, z0, 2.0 + 0.01 * (t % 3)), GT_OK);
        if (t % 4 == 0) {
            assert_int_equal(gt_bo_suggest(bo, z), GT_OK);
            assert_int_equal(gt_bo_observe(bo, z, 1.0 + z[0] * z[0]), GT_OK);
        }
    }
    assert_int_equal(gt_bo_count(bo), 50);
    assert_int_equal(gt_bo_suggest(bo, z), GT_OK);
    for (int k = 0; k < 3; ++k) assert_true(isfinite(z[k]));
    gt_bo_destroy(bo);
}

/* θ* on a fixed box whose interior holds no minimum lies on the face nearest the optimum. */
static void test_optimum_sits_on_the_face_when_the_minimum_is_outside(void **state) {
    (void)state;
    const double m[2] = {1.8, 0.4};
    gt_bo_settings s;
    bo_plain_settings(&s, 2);
    s.domain = GT_BO_VANILLA;
    gt_bo *bo = make(&s);
    run(bo, 20, m);
    double opt[2];
    assert_int_equal(gt_bo_optimum(bo, opt), GT_OK);
    assert_true(opt[0] == 1.0);
    assert_true(fabs(opt[1] - 0.4) < 0.1);
    gt_bo_destroy(bo);
}

static void test_capacity_full_is_an_error(void **state) {
    (void)state;
    gt_bo_settings s;
    bo_plain_settings(&s, 1);
    s.domain = GT_BO_VANILLA;
    s.adapt.refit_every = 0;
    s.adapt.refit_full_every = 0;
    s.acq_candidates = 8;
    gt_bo *bo = make(&s);
    for (int i = 0; i < GT_MAX_OBS; ++i) {
        double z = (i + 0.5) / GT_MAX_OBS;
        assert_int_equal(gt_bo_observe(bo, &z, 1.0 + z * z), GT_OK);
    }
    double z = 0.5;
    assert_int_equal(gt_bo_observe(bo, &z, 1.0), GT_E_CAPACITY);
    assert_int_equal(gt_bo_count(bo), GT_MAX_OBS);
    assert_int_equal(gt_bo_suggest(bo, &z), GT_OK);
    gt_bo_destroy(bo);
}

enum { N_BAD = 14 };
static void bad_edit(gt_bo_settings *s, int i, gt_status *st, const char **word) {
    *st = GT_E_INVALID_ARG;
    switch (i) {
    case 0: s->dim = 0; *st = GT_E_DIMENSION; *word = "dim"; break;
    case 1: s->dim = GT_MAX_DIM + 1; *st = GT_E_DIMENSION; *word = "dim"; break;
    case 2: s->hi[1] = s->lo[1]; *word = "lo[i] < hi[i]"; break;
    case 3: s->lo[0] = NAN; *word = "lo[i] < hi[i]"; break;
    case 4: s->clamp_hi[0] = 0.5; *word = "clamp"; break;
    case 5: s->adapt.ucb_beta = 0; *word = "ucb_beta"; break;
    case 6: s->ucb_delta = 1; *word = "ucb_delta"; break;
    case 7: s->noise_sd = 2; *word = "noise_sd"; break;
    case 8: s->acq_starts = GT_MAX_STARTS + 1; *word = "acq_starts"; break;
    case 9: s->dda_tol = 0.5; *word = "dda_tol"; break;
    case 10: s->domain = (gt_bo_domain)9; *word = "domain"; break;
    case 11: s->map = GT_BO_MAP_AFFINE; *st = GT_E_DIMENSION; *word = "param_dim"; break;
    case 12: s->param_dim = 3; *st = GT_E_DIMENSION; *word = "param_dim"; break;
    default: s->domain = GT_BO_REMBO; s->param_dim = 4; s->rembo_half[2] = 0; *word = "rembo_half"; break;
    }
}

static void test_invalid_settings_are_named(void **state) {
    (void)state;
    for (int i = 0; i < N_BAD; ++i) {
        gt_bo_settings s;
        bo_plain_settings(&s, 2);
        const char *why, *word;
        gt_status want;
        assert_int_equal(gt_bo_settings_validate(&s, &why), GT_OK);
        bad_edit(&s, i, &want, &word);
        assert_int_equal(gt_bo_settings_validate(&s, &why), want);
        assert_true(strstr(why, word) != NULL);
        gt_status st = GT_OK;
        assert_null(gt_bo_create(&s, &st));
        assert_int_equal(st, want);
    }
}

static void test_event_queue_keeps_the_newest_and_counts_the_dropped(void **state) {
    (void)state;
    const double m[1] = {0.5};
    gt_bo_settings s;
    bo_plain_settings(&s, 1);
    s.domain = GT_BO_VD;
    s.adapt.vd_period = 1;
    gt_bo *bo = make(&s);
    run(bo, GT_BO_EVENT_QUEUE + 3, m);
    gt_bo_event ev;
    assert_int_equal(gt_bo_next_event(bo, &ev), 1);
    assert_int_equal(ev.iteration, 4);
    assert_int_equal(ev.dropped, 3);
    int rest = 0;
    while (gt_bo_next_event(bo, &ev)) { assert_int_equal(ev.dropped, 0); ++rest; }
    assert_int_equal(rest, GT_BO_EVENT_QUEUE - 1);
    assert_int_equal(ev.iteration, GT_BO_EVENT_QUEUE + 3);
    gt_bo_destroy(bo);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_first_suggestion_is_the_initial_box_centre_and_observe_needs_no_suggest),
        cmocka_unit_test(test_converges_on_a_quadratic_inside_the_box),
        cmocka_unit_test(test_same_seed_gives_the_same_run_and_another_seed_another),
        cmocka_unit_test(test_replaying_the_journal_resumes_bit_for_bit),
        cmocka_unit_test(test_incremental_and_full_factorisation_give_the_same_run),
        cmocka_unit_test(test_dda_grows_the_face_toward_the_optimum_and_reports_it),
        cmocka_unit_test(test_growth_when_flat_widens_every_face_and_only_when_flat),
        cmocka_unit_test(test_dda_never_grows_past_the_clamp),
        cmocka_unit_test(test_vd_doubles_the_volume_every_k_observations),
        cmocka_unit_test(test_vanilla_box_is_fixed_and_ubq_uses_its_safety_box),
        cmocka_unit_test(test_rembo_suggests_in_its_box_and_maps_into_the_parameter_box),
        cmocka_unit_test(test_affine_map_gives_c_plus_T_z),
        cmocka_unit_test(test_bad_observations_get_their_error_and_change_nothing),
        cmocka_unit_test(test_repeated_points_are_accepted),
        cmocka_unit_test(test_optimum_sits_on_the_face_when_the_minimum_is_outside),
        cmocka_unit_test(test_capacity_full_is_an_error),
        cmocka_unit_test(test_invalid_settings_are_named),
        cmocka_unit_test(test_event_queue_keeps_the_newest_and_counts_the_dropped),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
