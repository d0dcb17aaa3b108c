/* gt_tuner's settings: defaults, the table of names (gt_tuner_settings_set / _get / _name) and
 * validation. Every named setting has a case here: a value it refuses, naming it, and one it
 * takes and reads back. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "gaintune/gt_tuner.h"

typedef struct setting_case {
    const char *name, *bad, *good, *good_back; /* good_back: get's text of good (NULL: = good) */
} setting_case;

static const setting_case CASES[] = {
    {"method", "k-nope", "rembo7", "rembo"},
    {"beta", "0", "1.5", NULL},
    {"scale", "sqrt", "eigenvalue", NULL},
    {"model_samples", "1", "300", NULL},
    {"base_domain", "pcaa", "indep", NULL},
    {"rembo_dim", "0", "5", NULL},
    {"ab_beta", "nan", "-1", NULL},
    {"qr_decades", "inf", "2", NULL},
    {"vanilla_rel", "-0.5", "0.25", NULL},
    {"k_abs_max", "0", "inf", NULL},
    {"precheck", "2", "false", "0"},
    {"precheck_threshold", "1.5", "0.8", NULL},
    {"precheck_hard", "2", "false", "0"},
    {"precheck_samples", "0", "50", NULL},
    {"precheck_filter_hz", "-1", "20", NULL},
    {"precheck_dt", "-0.01", "0.002", NULL},
    {"penalty", "-3", "12", NULL},
    {"abort_cost", "until-completed", "extrapolate", NULL},
    {"penalty_floor", "-1", "12.5", NULL},
    {"cost_budget", "inf", "0", NULL},
    {"posterior_scale", "-1", "2.5", NULL},
    {"calib_folds", "1", "4", NULL},
    {"calib_horizon", "0", "8", NULL},
    {"calib_coverage", "1", "0.8", NULL},
    {"calib_marginal", "yes please", "1", NULL},
    {"shrink_penalty", "-1", "0", NULL},
    {"risk_max", "1", "0.2", NULL},
    {"ucb_schedule", "linear", "srinivas", NULL},
    {"ucb_beta", "0", "2", NULL},
    {"refit_every", "-1", "3", NULL},
    {"refit_full_every", "1.5", "0", NULL},
    {"dda_gamma", "0", "4", NULL},
    {"dda_cap", "-1", "0.5", NULL},
    {"vd_period", "-2", "6", NULL},
    {"flat_rel", "-0.1", "0.01", NULL},
    {"flat_window", "1", "5", NULL},
    {"flat_frac", "0", "0.5", NULL},
    {"flat_accel", "0.5", "2", NULL},
    {"flat_dim_norm", "3", "0", NULL},
    {"flat_gp", "on-ish", "off", "0"},
    {"flat_gp_kappa", "-1", "1", NULL},
    {"flat_gp_frac", "0", "0.25", NULL},
    {"shrink_fails", "-1", "3", NULL},
    {"shrink_rel", "nan", "0.2", NULL},
    {"shrink_frac", "1", "0.25", NULL},
    {"shrink_min", "0", "1", NULL},
    {"gp_ls_sqrt_dim", "2", "0", NULL},
    {"seed", "-1", "18446744073709551615", NULL},
};
#define NCASES (int)(sizeof CASES / sizeof CASES[0])

static const setting_case *case_of(const char *name) {
    for (int i = 0; i < NCASES; ++i)
        if (!strcmp(CASES[i].name, name)) return &CASES[i];
    return NULL;
}

/* Text of the same value: equal strings, or numbers that parse to the same double. */
static int same_value(const char *a, const char *b) {
    char *ea, *eb;
    double x = strtod(a, &ea), y = strtod(b, &eb);
    return !strcmp(a, b) || (ea != a && eb != b && !*ea && !*eb && x == y);
}

static void test_every_named_setting_has_a_case_here(void **state) {
    (void)state;
    int n = 0;
    for (; gt_tuner_settings_name(n); ++n)
        if (!case_of(gt_tuner_settings_name(n))) fail_msg("setting '%s' has no case", gt_tuner_settings_name(n));
    assert_int_equal(n, NCASES); /* and no case names a setting that is gone */
    assert_null(gt_tuner_settings_name(-1));
}

static void test_each_setting_refuses_a_bad_value_by_name_and_leaves_the_rest(void **state) {
    (void)state;
    for (int i = 0; i < NCASES; ++i) {
        gt_tuner_settings s, before;
        gt_tuner_settings_default(&s);
        before = s;
        const char *why = NULL;
        assert_int_equal(gt_tuner_settings_set(&s, CASES[i].name, CASES[i].bad, &why), GT_E_INVALID_ARG);
        assert_non_null(why);
        if (!strstr(why, CASES[i].name))
            fail_msg("'%s = %s' refused with '%s', which does not name it", CASES[i].name, CASES[i].bad, why);
        assert_memory_equal(&s, &before, sizeof s);
    }
}

static void test_each_setting_takes_a_good_value_and_reads_it_back(void **state) {
    (void)state;
    for (int i = 0; i < NCASES; ++i) {
        gt_tuner_settings s, def;
        gt_tuner_settings_default(&s);
        def = s;
        assert_int_equal(gt_tuner_settings_set(&s, CASES[i].name, CASES[i].good, NULL), GT_OK);
        char got[64], was[64];
        assert_true(gt_tuner_settings_get(&s, CASES[i].name, got, sizeof got) > 0);
        const char *want = CASES[i].good_back ? CASES[i].good_back : CASES[i].good;
        if (!same_value(got, want)) fail_msg("%s: set '%s', read back '%s'", CASES[i].name, want, got);
        /* every good value differs from the default: the setting reaches its field */
        assert_true(gt_tuner_settings_get(&def, CASES[i].name, was, sizeof was) > 0);
        if (!strcmp(got, was)) fail_msg("'%s = %s' is the default", CASES[i].name, CASES[i].good);
        /* and what get wrote, set reads back to the same settings */
        gt_tuner_settings t = def;
        assert_int_equal(gt_tuner_settings_set(&t, CASES[i].name, got, NULL), GT_OK);
        if (strcmp(CASES[i].name, "method")) assert_memory_equal(&s, &t, sizeof s);
        else assert_int_equal(s.method, t.method);
        const char *why = NULL;
        if (strcmp(CASES[i].name, "precheck_filter_hz")) { /* needs precheck_dt, below */
            if (gt_tuner_settings_validate(&s, &why) != GT_OK) fail_msg("%s = %s: %s", CASES[i].name, CASES[i].good, why);
        }
    }
}

static void test_names_values_and_unknown_keys(void **state) {
    (void)state;
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    const char *why = NULL;
    assert_int_equal(gt_tuner_settings_set(&s, "gamma", "1", &why), GT_E_INVALID_ARG);
    assert_string_equal(why, "unknown setting");
    assert_int_equal(gt_tuner_settings_set(&s, "beta", "2x", &why), GT_E_INVALID_ARG); /* malformed */
    assert_int_equal(gt_tuner_settings_set(&s, "model_samples", "3.5", &why), GT_E_INVALID_ARG);
    assert_int_equal(gt_tuner_settings_set(&s, "method", "K-IND-DDA", NULL), GT_OK);
    assert_int_equal(s.method, GT_TUNER_K_INDEP_DDA);
    assert_int_equal(gt_tuner_settings_set(&s, "method", "rembo12", NULL), GT_OK);
    assert_int_equal(s.method, GT_TUNER_REMBO);
    assert_int_equal(s.rembo_dim, 12);
    assert_int_equal(gt_tuner_settings_set(&s, "dda_gamma", "2.5", NULL), GT_OK);
    assert_true(s.adapt.dda_gamma == 2.5);
    assert_int_equal(gt_tuner_settings_set(&s, "calib_horizon", "4", NULL), GT_OK);
    assert_int_equal(s.calib.horizon, 4);
    assert_int_equal(gt_tuner_settings_set(&s, "penalty", "7", NULL), GT_OK);
    assert_int_equal(gt_tuner_settings_set(&s, "penalty", "initial", NULL), GT_OK); /* 0 */
    assert_true(s.penalty == 0);
    char buf[8];
    assert_int_equal(gt_tuner_settings_get(&s, "nope", buf, sizeof buf), -1);
}

/* The defaults: valid, the adaptation is gt_bo's, and the values the results measured. */
static void test_defaults_are_valid_and_the_adaptation_is_gt_bos(void **state) {
    (void)state;
    gt_tuner_settings s;
    gt_tuner_settings_default(&s);
    assert_int_equal(gt_tuner_settings_validate(&s, NULL), GT_OK);
    gt_bo_adapt a;
    memset(&a, 0, sizeof a);
    gt_bo_adapt_default(&a);
    assert_memory_equal(&s.adapt, &a, sizeof a);
    gt_bo_settings b;
    gt_bo_settings_default(&b, 3);
    assert_memory_equal(&b.adapt, &a, sizeof a);
    assert_true(a.dda_gamma == 1.0 && a.flat_gp == 1 && a.flat_rel == 0.005 && a.shrink_fails == 2 &&
                a.gp_ls_sqrt_dim == 1 && a.refit_full_every == 10);
    assert_true(s.beta == GT_TUNER_DEFAULT_BETA && s.posterior_scale == 0 && s.precheck == 1 &&
                s.abort_cost == GT_TUNER_ABORT_PENALTY && s.shrink_penalty == 1 &&
                s.risk_max == GT_TUNER_DEFAULT_RISK_MAX && s.seed == 1 && s.cost_budget == GT_TUNER_DEFAULT_COST_BUDGET);
}

static void test_validate_names_the_field_set_behind_its_back(void **state) {
    (void)state;
    gt_tuner_settings s;
    const char *why = NULL;
    gt_tuner_settings_default(&s);
    s.beta = NAN;
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_E_NOT_FINITE);
    assert_non_null(strstr(why, "beta"));
    gt_tuner_settings_default(&s);
    s.adapt.shrink_min = 1.5;
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_E_INVALID_ARG);
    assert_non_null(strstr(why, "shrink_min"));
    gt_tuner_settings_default(&s);
    s.scale = (gt_kdomain_scale)7;
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_E_INVALID_ARG);
    assert_non_null(strstr(why, "scale"));
    gt_tuner_settings_default(&s);
    s.vanilla_half[3] = -1;
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_E_INVALID_ARG);
    assert_non_null(strstr(why, "vanilla_half"));
    gt_tuner_settings_default(&s);
    s.precheck_filter_hz = 20; /* the filter needs its tick */
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_E_INVALID_ARG);
    assert_non_null(strstr(why, "precheck_dt"));
    s.precheck_dt = 0.002;
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_OK);
    s.calib.draws = 1; /* an unnamed calib field: gt_calib_settings_validate */
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_E_INVALID_ARG);
    assert_non_null(strstr(why, "calib"));
    gt_tuner_settings_default(&s);
    s.abort_cost = (gt_tuner_abort_cost)2;
    assert_int_equal(gt_tuner_settings_validate(&s, &why), GT_E_INVALID_ARG);
    assert_non_null(strstr(why, "abort_cost"));
    assert_int_equal(gt_tuner_settings_validate(NULL, &why), GT_E_INVALID_ARG);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_named_setting_has_a_case_here),
        cmocka_unit_test(test_each_setting_refuses_a_bad_value_by_name_and_leaves_the_rest),
        cmocka_unit_test(test_each_setting_takes_a_good_value_and_reads_it_back),
        cmocka_unit_test(test_names_values_and_unknown_keys),
        cmocka_unit_test(test_defaults_are_valid_and_the_adaptation_is_gt_bos),
        cmocka_unit_test(test_validate_names_the_field_set_behind_its_back),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
