/* gt_tuner with the calibrated posterior: the K box scales with the calibration factor. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "gaintune/gt_calib.h"
#include "gaintune/gt_rng.h"
#include "gaintune/gt_sysid.h"
#include "gaintune/gt_tuner.h"

static const double Q2[] = {1.0, 0.0, 0.0, 0.1};
static const double R2[] = {0.01};

/* A damped oscillator (position, velocity), dt = 0.01; filter_a > 0 logs a low-passed velocity
 * (a hidden state: the 2-state model is biased). Same transitions into the identifier and the
 * calibration store. */
static void experiment(gt_calib *c, gt_sysid_post *post, double filter_a, uint64_t seed) {
    gt_sysid sid;
    assert_int_equal(gt_sysid_init(&sid, 2, 1, NULL), GT_OK);
    gt_rng r;
    gt_rng_seed(&r, seed);
    for (int e = 0; e < 5; ++e) {
        double p = gt_rng_normal(&r), v = gt_rng_normal(&r), vo = v;
        for (int t = 0; t < 400; ++t) {
            double x[2] = {p, filter_a > 0 ? vo : v}, u[1] = {2 * gt_rng_normal(&r)};
            double pn = p + 0.01 * v;
            double vn = v + 0.01 * (-40 * p - 2 * v + 5 * u[0]) + 0.02 * gt_rng_normal(&r);
            p = pn, v = vn;
            vo += filter_a * (v - vo);
            double xn[2] = {p, filter_a > 0 ? vo : v};
            assert_int_equal(gt_calib_add_transition(c, x, u, xn), GT_OK);
            assert_int_equal(gt_sysid_add_transition(&sid, x, u, xn), GT_OK);
        }
        gt_calib_end_episode(c);
        gt_sysid_end_episode(&sid);
    }
    assert_int_equal(gt_sysid_posterior(&sid, post), GT_OK);
}

static gt_tuner *make(const gt_tuner_settings *s, const gt_sysid_post *post, gt_calib *c) {
    gt_status st;
    char err[300];
    gt_tuner *t = gt_tuner_create_calibrated(s, post, c, Q2, R2, &st, err, sizeof err);
    if (!t) print_error("create: %s\n", err);
    assert_non_null(t);
    return t;
}

static void test_biased_data_widen_the_box_by_the_calibration_factor(void **state) {
    (void)state;
    gt_calib *c = gt_calib_create(2, 1, 5000, NULL, NULL);
    static gt_sysid_post post;
    experiment(c, &post, 0.3, 1);
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    gt_tuner *cal = make(&s, &post, c);
    s.posterior_scale = 1;
    gt_tuner *raw = make(&s, &post, c);
    gt_tuner_info ic, ir;
    gt_tuner_get_info(cal, &ic);
    gt_tuner_get_info(raw, &ir);
    print_message("calibration factor %g (coverage %.3f -> %.3f)\n", ic.posterior_scale, ic.calib.coverage_raw,
                  ic.calib.coverage);
    assert_int_equal(ic.calibrated, 1);
    assert_true(ic.posterior_scale > 2.0);
    assert_true(ic.posterior_scale == ic.calib.factor);
    assert_int_equal(ir.calibrated, 0);
    assert_true(ir.posterior_scale == 1.0);
    double lc[GT_MAX_DIM], hc[GT_MAX_DIM], lr[GT_MAX_DIM], hr[GT_MAX_DIM];
    gt_tuner_box(cal, lc, hc);
    gt_tuner_box(raw, lr, hr);
    assert_int_equal(ic.d, ir.d);
    for (int i = 0; i < ic.d; ++i) /* the same K samples, half-widths × c */
        assert_true(fabs(hc[i] / hr[i] - ic.posterior_scale) < 1e-9 * ic.posterior_scale);
    gt_tuner_destroy(cal);
    gt_tuner_destroy(raw);
    gt_calib_destroy(c);
}

static void test_no_data_or_the_paper_rule_keep_the_posterior_as_identified(void **state) {
    (void)state;
    gt_calib *c = gt_calib_create(2, 1, 5000, NULL, NULL);
    static gt_sysid_post post;
    experiment(c, &post, 0.3, 2);
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    gt_tuner *none = make(&s, &post, NULL);
    gt_tuner_settings_paper(&s);
    assert_true(s.beta == GT_TUNER_PAPER_BETA && s.posterior_scale == 1 && s.adapt.gp_ls_sqrt_dim == 0);
    gt_tuner *paper = make(&s, &post, c);
    gt_tuner_info a, b;
    gt_tuner_get_info(none, &a);
    gt_tuner_get_info(paper, &b);
    assert_true(a.posterior_scale == 1.0 && a.calibrated == 0);
    assert_true(b.posterior_scale == 1.0 && b.calibrated == 0);
    gt_tuner_destroy(none);
    gt_tuner_destroy(paper);
    gt_calib_destroy(c);
}

static void test_calibration_data_of_another_plant_are_refused(void **state) {
    (void)state;
    gt_calib *c3 = gt_calib_create(3, 1, 100, NULL, NULL);
    gt_calib *c2 = gt_calib_create(2, 1, 5000, NULL, NULL);
    static gt_sysid_post post;
    experiment(c2, &post, 0.0, 3);
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    gt_status st = GT_OK;
    char err[300] = "";
    assert_null(gt_tuner_create_calibrated(&s, &post, c3, Q2, R2, &st, err, sizeof err));
    assert_int_equal(st, GT_E_DIMENSION);
    assert_non_null(strstr(err, "calibration"));
    gt_calib_reset(c2); /* no transitions: the calibration fails and says so */
    assert_null(gt_tuner_create_calibrated(&s, &post, c2, Q2, R2, &st, err, sizeof err));
    assert_int_equal(st, GT_E_DATA);
    assert_non_null(strstr(err, "calibration"));
    gt_calib_destroy(c3);
    gt_calib_destroy(c2);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_biased_data_widen_the_box_by_the_calibration_factor),
        cmocka_unit_test(test_no_data_or_the_paper_rule_keep_the_posterior_as_identified),
        cmocka_unit_test(test_calibration_data_of_another_plant_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
