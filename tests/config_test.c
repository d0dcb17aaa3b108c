/* config: INI parsing, whole-file validation, errors that name file and line. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include "daemon/config.h"
#include "daemon/daemon.h"

static const char *const good =
    "[rig]\n"                                        /* 1 */
    "link = lcm://udpm://239.255.76.67:7667?ttl=0\n" /* 2 */
    "nx = 4\n"                                       /* 3 */
    "nu = 1\n"                                       /* 4 */
    "x0 = [0.785, 0, 0, 0]\n"                        /* 5 */
    "[task]\n"                                       /* 6 */
    "Q = [1, 0, 0, 0] [0, 1, 0, 0]\n"                /* 7 */
    "    [0 0 0.1 0] [0 0 0 0.1]\n"                  /* 8 */
    "R = [[0.5]]\n"                                  /* 9 */
    "[sysid]\n"                                      /* 10 */
    "log = rig.lcm ; comment\n"                      /* 11 */
    "[tuner]\n"                                      /* 12 */
    "beta = 0.75\n";                                 /* 13 */

static void expect_error(const char *text, const char *want) {
    config c;
    char err[CONFIG_ERR_MAX];
    memset(&c, 0x5a, sizeof c);
    assert_int_equal(config_load_string(&c, text, "t.ini", err, sizeof err), -1);
    if (!strstr(err, want)) fail_msg("error '%s' does not contain '%s'", err, want);
    /* untouched on failure, never half-filled */
    config d;
    memset(&d, 0x5a, sizeof d);
    assert_memory_equal(&c, &d, sizeof c);
}

static void replace(char *dst, size_t cap, const char *src, const char *from, const char *to) {
    const char *p = strstr(src, from);
    assert_non_null(p);
    snprintf(dst, cap, "%.*s%s%s", (int)(p - src), src, to, p + strlen(from));
}

static void test_good_config_reads_matrices_over_continuation_lines(void **s) {
    (void)s;
    config c;
    char err[CONFIG_ERR_MAX] = "";
    assert_int_equal(config_load_string(&c, good, "t.ini", err, sizeof err), 0);
    assert_int_equal(c.nx, 4);
    assert_int_equal(c.nu, 1);
    assert_true(c.Q[0] == 1 && c.Q[10] == 0.1 && c.Q[15] == 0.1 && c.Q[1] == 0);
    assert_true(c.R[0] == 0.5);
    assert_true(c.x0[0] == 0.785);
    assert_string_equal(c.sysid_log, "rig.lcm");
    assert_true(c.tuner.beta == 0.75);
    assert_int_equal(c.tuner.method, GT_TUNER_K_PCA_DDA); /* the default */
    assert_true(c.tuner.penalty == 0);                    /* default: the initial policy's cost */
    assert_int_equal(c.tuner.precheck, 1);
    assert_true(isinf(c.state_window[0]) && isinf(c.state_window[3])); /* default: no window */
    char t[2048];
    replace(t, sizeof t, good, "log = rig.lcm ; comment", "log = rig.lcm\nstate_window = [10, 0.26, 100, 100]");
    assert_int_equal(config_load_string(&c, t, "t.ini", err, sizeof err), 0);
    assert_true(c.state_window[1] == 0.26);
}

/* One set of defaults: the tuner's settings start from gt_tuner_settings_default. */
static void test_tuning_keys_default_to_the_tuners_settings(void **s) {
    (void)s;
    config c;
    config_default(&c);
    gt_tuner_settings d;
    gt_tuner_settings_default(&d);
    assert_memory_equal(&c.tuner, &d, sizeof d);
}

/* c fixed or calibrated: read, never negative, and outside the fingerprint (the journal's C
 * record binds c). */
static void test_posterior_scale_is_read_and_must_not_be_negative(void **s) {
    (void)s;
    config a, c;
    char t[2048], err[CONFIG_ERR_MAX] = "";
    assert_int_equal(config_load_string(&a, good, "t.ini", err, sizeof err), 0);
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\nposterior_scale = 2.5");
    assert_int_equal(config_load_string(&c, t, "t.ini", err, sizeof err), 0);
    assert_true(c.tuner.posterior_scale == 2.5);
    gt_tuner_settings ts;
    daemon_tuner_settings(&c, &ts);
    assert_true(ts.posterior_scale == 2.5);
    assert_true(config_fingerprint(&a, NULL, 0) == config_fingerprint(&c, NULL, 0));
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\nposterior_scale = -1");
    assert_int_equal(config_load_string(&c, t, "t.ini", err, sizeof err), -1);
    assert_non_null(strstr(err, "[tuner] posterior_scale must be >= 0"));
}

static void test_penalty_floor_is_read_and_must_not_be_negative(void **s) {
    (void)s;
    config c;
    char t[2048], err[CONFIG_ERR_MAX] = "";
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\npenalty_floor = 12.5");
    assert_int_equal(config_load_string(&c, t, "t.ini", err, sizeof err), 0);
    assert_true(c.tuner.penalty_floor == 12.5);
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\npenalty_floor = -1");
    assert_int_equal(config_load_string(&c, t, "t.ini", err, sizeof err), -1);
    assert_non_null(strstr(err, "[tuner] penalty_floor must be >= 0"));
}

static void test_method_spellings_are_the_tuners_parser(void **s) {
    (void)s;
    config c;
    char t[2048], err[CONFIG_ERR_MAX] = "";
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\nmethod = k-ind-dda");
    assert_int_equal(config_load_string(&c, t, "t.ini", err, sizeof err), 0);
    assert_int_equal(c.tuner.method, GT_TUNER_K_INDEP_DDA);
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\nmethod = K-Indep");
    assert_int_equal(config_load_string(&c, t, "t.ini", err, sizeof err), 0);
    assert_int_equal(c.tuner.method, GT_TUNER_K_INDEP);
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\nmethod = rembo7");
    assert_int_equal(config_load_string(&c, t, "t.ini", err, sizeof err), 0);
    assert_int_equal(c.tuner.method, GT_TUNER_REMBO);
    assert_int_equal(c.tuner.rembo_dim, 7);
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\nmethod = rembo7\nrembo_dim = 5");
    assert_int_equal(config_load_string(&c, t, "t.ini", err, sizeof err), -1);
    assert_non_null(strstr(err, "contradicts method = rembo7"));
}

/* The confirmation's keys: defaults 2 and 3, read from [tuner] (not passed to the tuner's
 * settings), 0 allowed (off), out of range refused with the line. */
static void test_confirmation_keys_have_defaults_and_ranges(void **s) {
    (void)s;
    config c;
    char err[CONFIG_ERR_MAX] = "", t[2048];
    assert_int_equal(config_load_string(&c, good, "t.ini", err, sizeof err), 0);
    assert_int_equal(c.confirm_top, 2);
    assert_int_equal(c.confirm_episodes, 3);
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\nconfirm_top = 0\nconfirm_episodes = 5");
    assert_int_equal(config_load_string(&c, t, "t.ini", err, sizeof err), 0);
    assert_int_equal(c.confirm_top, 0);
    assert_int_equal(c.confirm_episodes, 5);
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\nconfirm_top = 9");
    expect_error(t, "t.ini:14: [tuner] confirm_top must be in 0..8 (0 = no confirmation)");
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\nconfirm_episodes = -1");
    expect_error(t, "t.ini:14: [tuner] confirm_episodes must be in 0..16 (0 = no confirmation)");
}

static void test_unknown_key_names_file_and_line(void **s) {
    (void)s;
    char t[2048];
    replace(t, sizeof t, good, "beta = 0.75", "betta = 0.75");
    expect_error(t, "t.ini:13: unknown key [tuner] betta");
}

static void test_missing_value_names_file_and_line(void **s) {
    (void)s;
    char t[2048];
    replace(t, sizeof t, good, "nu = 1", "nu =");
    expect_error(t, "t.ini:4: missing value for [rig] nu");
}

static void test_wrong_dimensions_name_the_matrix_line(void **s) {
    (void)s;
    char t[2048];
    replace(t, sizeof t, good, "    [0 0 0.1 0] [0 0 0 0.1]\n", "    [0 0 0.1 0]\n");
    expect_error(t, "t.ini:7: [task] Q is 3 x 4, expected 4 x 4");
    replace(t, sizeof t, good, "R = [[0.5]]", "R = [0.5, 0] [0, 1]");
    expect_error(t, "t.ini:9: [task] R is 2 x 2, expected 1 x 1");
    replace(t, sizeof t, good, "x0 = [0.785, 0, 0, 0]", "x0 = 0.785, 0, 0");
    expect_error(t, "t.ini:5: [rig] x0 is 1 x 3");
    replace(t, sizeof t, good, "[0, 1, 0, 0]", "[0, 1, 0]");
    expect_error(t, "t.ini:7: [task] Q has rows of different lengths");
}

/* [task] x_limit and u_limit, the rig's episode limits for the pre-check: read with their shape
 * and range checked on their line; absent, they are +inf. */
static void test_task_limits_are_read_and_checked(void **s) {
    (void)s;
    config c;
    char t[2048], err[CONFIG_ERR_MAX] = "";
    assert_int_equal(config_load_string(&c, good, "t.ini", err, sizeof err), 0);
    assert_true(isinf(c.task_x_limit[0]) && isinf(c.task_x_limit[3]) && isinf(c.task_u_limit[0]));
    replace(t, sizeof t, good, "R = [[0.5]]", "R = [[0.5]]\nx_limit = [2.6, 0.7, 60, 80]\nu_limit = [10]");
    assert_int_equal(config_load_string(&c, t, "t.ini", err, sizeof err), 0);
    assert_true(c.task_x_limit[0] == 2.6 && c.task_x_limit[3] == 80 && c.task_u_limit[0] == 10);
    replace(t, sizeof t, good, "R = [[0.5]]", "R = [[0.5]]\nx_limit = [2.6, 0.7, 60]");
    expect_error(t, "t.ini:10: [task] x_limit is 1 x 3, expected 1 x 4");
    replace(t, sizeof t, good, "R = [[0.5]]", "R = [[0.5]]\nx_limit = [0.5, 0.7, 60, 80]");
    expect_error(t, "t.ini:10: [task] x_limit entries must be > 0 and hold [rig] x0 (state 1: limit 0.5, x0 0.785)");
    replace(t, sizeof t, good, "R = [[0.5]]", "R = [[0.5]]\nu_limit = [0]");
    expect_error(t, "t.ini:10: [task] u_limit entries must be > 0 (input 1: 0)");
}

static void test_missing_required_key_is_named(void **s) {
    (void)s;
    char t[2048];
    replace(t, sizeof t, good, "log = rig.lcm ; comment\n", "");
    expect_error(t, "t.ini: missing key [sysid] log");
    replace(t, sizeof t, good, "nx = 4\n", "");
    expect_error(t, "t.ini: missing key [rig] nx");
}

static void test_bad_values_are_refused_with_their_line(void **s) {
    (void)s;
    char t[2048];
    replace(t, sizeof t, good, "beta = 0.75", "beta = fast");
    expect_error(t, "t.ini:13: [tuner] beta must be > 0 and finite (got 'fast')");
    replace(t, sizeof t, good, "beta = 0.75", "method = bogus");
    expect_error(t, "t.ini:13: [tuner] method = 'bogus'");
    replace(t, sizeof t, good, "R = [[0.5]]", "R = [[nan]]");
    expect_error(t, "t.ini:9: [task] R: nan is not finite");
    replace(t, sizeof t, good, "R = [[0.5]]", "R = [[-1]]");
    expect_error(t, "t.ini:9: [task] R needs a positive diagonal");
    replace(t, sizeof t, good, "nx = 4", "nx = 40");
    expect_error(t, "t.ini:3: [rig] nx = 40 outside 1..");
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\nbeta = 1");
    expect_error(t, "t.ini:14: [tuner] beta given twice");
    replace(t, sizeof t, good, "beta = 0.75", "this is not ini");
    expect_error(t, "t.ini:13: not a key = value line");
    replace(t, sizeof t, good, "Q = [1, 0, 0, 0]", "Q = [1, 0, 0, 0");
    expect_error(t, "t.ini:7: [task] Q: unexpected '['");
    replace(t, sizeof t, good, "log = rig.lcm ; comment", "log = rig.lcm\nstate_window = [1, 2, 3]");
    expect_error(t, "t.ini:12: [sysid] state_window is 1 x 3, expected 1 x 4");
    replace(t, sizeof t, good, "log = rig.lcm ; comment", "log = rig.lcm\nstate_window = [1, 0, 3, 4]");
    expect_error(t, "t.ini:12: [sysid] state_window entries must be > 0");
    replace(t, sizeof t, good, "link = lcm://udpm://239.255.76.67:7667?ttl=0", "link = ttyACM0");
    expect_error(t, "t.ini:2: [rig] link 'ttyACM0' is not a URL");
}

static void test_overlong_line_is_an_error_not_a_silent_truncation(void **s) {
    (void)s;
    char t[4096], longv[600];
    int n = snprintf(longv, sizeof longv, "x0 = [");
    for (int i = 0; i < 4; ++i) n += snprintf(longv + n, sizeof longv - n, "%s0.%0100d", i ? ", " : "", 1);
    snprintf(longv + n, sizeof longv - n, "]");
    replace(t, sizeof t, good, "x0 = [0.785, 0, 0, 0]", longv);
    expect_error(t, "t.ini:5: line longer than");
}

static void test_fingerprint_covers_meaning_not_paths_or_timeouts(void **s) {
    (void)s;
    config a, b;
    char err[CONFIG_ERR_MAX], t[2048];
    assert_int_equal(config_load_string(&a, good, "t.ini", err, sizeof err), 0);
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\n[safety]\nack_timeout_ms = 9\n[output]\nplot = x.png\n[tuner]\nevaluations = 30");
    assert_int_equal(config_load_string(&b, t, "t.ini", err, sizeof err), 0);
    assert_true(config_fingerprint(&a, NULL, 0) == config_fingerprint(&b, NULL, 0));
    replace(t, sizeof t, good, "[0 0 0 0.1]", "[0 0 0 0.2]");
    assert_int_equal(config_load_string(&b, t, "t.ini", err, sizeof err), 0);
    assert_true(config_fingerprint(&a, NULL, 0) != config_fingerprint(&b, NULL, 0));
    char canon[1024];
    config_fingerprint(&a, canon, sizeof canon);
    assert_non_null(strstr(canon, "method=k-pca-dda"));
}

/* [tuner] takes every gt_tuner setting by its own name (gt_tuner_settings_set), checked on its
 * line, and the earlier names the configs use; a setting given under two names is given twice. */
static void test_tuner_keys_are_the_settings_names(void **s) {
    (void)s;
    config c;
    char t[2048], err[CONFIG_ERR_MAX] = "";
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\ndda_gamma = 2\nflat_rel = 0.01\nshrink_fails = 0");
    assert_int_equal(config_load_string(&c, t, "t.ini", err, sizeof err), 0);
    assert_true(c.tuner.adapt.dda_gamma == 2 && c.tuner.adapt.flat_rel == 0.01 && c.tuner.adapt.shrink_fails == 0);
    char canon[1024];
    config_fingerprint(&c, canon, sizeof canon);
    assert_non_null(strstr(canon, ";gamma=2;"));
    assert_non_null(strstr(canon, "flat_rel=0.01;shrink_fails=0;")); /* not at their defaults */
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\ngamma = 3\n[precheck]\nthreshold = 0.5\nenabled = false");
    assert_int_equal(config_load_string(&c, t, "t.ini", err, sizeof err), 0);
    assert_true(c.tuner.adapt.dda_gamma == 3 && c.tuner.precheck_threshold == 0.5 && c.tuner.precheck == 0);
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\ngamma = 3\ndda_gamma = 3");
    expect_error(t, "t.ini:15: [tuner] dda_gamma given twice (first on line 14)");
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\nshrink_min = 2");
    expect_error(t, "t.ini:14: [tuner] shrink_min must lie in (0, 1] (got '2')");
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\n[precheck]\nthreshold = 2");
    expect_error(t, "t.ini:15: [precheck] threshold: precheck_threshold must be in [0, 1] (got '2')");
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\nabort_cost = extrapolate");
    assert_int_equal(config_load_string(&c, t, "t.ini", err, sizeof err), 0);
    assert_true(c.tuner.abort_cost == GT_TUNER_ABORT_EXTRAPOLATE);
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\nabort_cost = until-completed");
    expect_error(t, "t.ini:14: [tuner] abort_cost must be penalty or extrapolate (got 'until-completed')");
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\nprecheck_filter_hz = 20");
    expect_error(t, "t.ini: [tuner] precheck_dt must be > 0 when precheck_filter_hz > 0");
    replace(t, sizeof t, good, "beta = 0.75", "beta = 0.75\nlearn = 1");
    expect_error(t, "t.ini:14: unknown key [tuner] learn");
}

/* A config that sets only the keys the fingerprint always had keeps its canonical text: the
 * named settings follow only when they leave their defaults. */
static void test_fingerprint_text_of_a_plain_config_ends_with_the_precheck(void **s) {
    (void)s;
    config c;
    char err[CONFIG_ERR_MAX] = "", canon[1024];
    assert_int_equal(config_load_string(&c, good, "t.ini", err, sizeof err), 0);
    config_fingerprint(&c, canon, sizeof canon);
    const char *tail = strstr(canon, "precheck=1;threshold=0.5;psamples=100;");
    assert_non_null(tail);
    assert_string_equal(tail, "precheck=1;threshold=0.5;psamples=100;");
    assert_non_null(strstr(canon, "method=k-pca-dda;beta=0.75;gamma=1;seed=1;penalty=initial;"));
}

static void test_shipped_example_configs_parse(void **s) {
    (void)s;
    const char *files[] = {"configs/furuta_lcm.ini", "configs/furuta_serial.ini",
                           "configs/furuta_can.ini", "configs/furuta_loop.ini"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; ++i) {
        config c;
        char err[CONFIG_ERR_MAX];
        if (config_load(&c, files[i], err, sizeof err)) fail_msg("%s", err);
        assert_int_equal(c.nx, 4);
    }
    config c;
    char err[CONFIG_ERR_MAX];
    assert_int_equal(config_load(&c, "configs/does_not_exist.ini", err, sizeof err), -1);
    assert_non_null(strstr(err, "configs/does_not_exist.ini: cannot open"));
}

static void test_rig_ids_list_the_rigs_of_one_link(void **s) {
    (void)s;
    config c;
    char err[CONFIG_ERR_MAX] = "", t[2048];
    assert_int_equal(config_load_string(&c, good, "t.ini", err, sizeof err), 0);
    assert_int_equal(c.n_rigs, 1); /* rig_id alone */
    assert_int_equal(c.rig_ids[0], c.rig_id);
    replace(t, sizeof t, good, "[task]", "rig_ids = 4, 2,7\n[task]");
    assert_int_equal(config_load_string(&c, t, "t.ini", err, sizeof err), 0);
    assert_int_equal(c.n_rigs, 3);
    assert_true(c.rig_ids[0] == 4 && c.rig_ids[1] == 2 && c.rig_ids[2] == 7);
    assert_int_equal(c.rig_id, 4); /* the first is the rig whose log is read */
    replace(t, sizeof t, good, "[task]", "rig_ids = 1, 2, 1\n[task]");
    expect_error(t, "rig_ids needs 1..8 distinct ids");
    replace(t, sizeof t, good, "[task]", "rig_ids = 1,2,3,4,5,6,7,8,9\n[task]");
    expect_error(t, "rig_ids needs 1..8 distinct ids");
    replace(t, sizeof t, good, "[task]", "rig_ids = 1, x\n[task]");
    expect_error(t, "t.ini:");
}

/* [rig] key_file: read at load; refused (naming the file) if group/world-accessible or malformed. */
static void test_key_file_is_read_and_refused_when_exposed_or_malformed(void **s) {
    (void)s;
    char dir[] = "/tmp/gt_cfg_keyXXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[256], t[2048], want[400];
    snprintf(path, sizeof path, "%s/rig.key", dir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs("00112233445566778899aabbccddeeff\n", f);
    fclose(f);
    assert_int_equal(chmod(path, 0600), 0);
    char line[300];
    snprintf(line, sizeof line, "nx = 4\nkey_file = %s", path);
    replace(t, sizeof t, good, "nx = 4", line);
    config c;
    char err[CONFIG_ERR_MAX] = "";
    assert_int_equal(config_load_string(&c, t, "t.ini", err, sizeof err), 0);
    assert_int_equal((int)c.key_len, 16);
    assert_int_equal(c.key[15], 0xff);
    assert_int_equal(chmod(path, 0644), 0);
    snprintf(want, sizeof want, "t.ini:4: [rig] key_file %s is readable or writable by group or "
             "others (mode 0644)", path);
    expect_error(t, want);
    assert_int_equal(chmod(path, 0600), 0);
    f = fopen(path, "w");
    fputs("not hex\n", f);
    fclose(f);
    snprintf(want, sizeof want, "t.ini:4: [rig] key_file %s is malformed", path);
    expect_error(t, want);
    unlink(path);
    snprintf(want, sizeof want, "t.ini:4: [rig] key_file %s: No such file", path);
    expect_error(t, want);
    rmdir(dir);
    /* no key_file: no key */
    assert_int_equal(config_load_string(&c, good, "t.ini", err, sizeof err), 0);
    assert_int_equal((int)c.key_len, 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_good_config_reads_matrices_over_continuation_lines),
        cmocka_unit_test(test_tuning_keys_default_to_the_tuners_settings),
        cmocka_unit_test(test_penalty_floor_is_read_and_must_not_be_negative),
        cmocka_unit_test(test_posterior_scale_is_read_and_must_not_be_negative),
        cmocka_unit_test(test_method_spellings_are_the_tuners_parser),
        cmocka_unit_test(test_unknown_key_names_file_and_line),
        cmocka_unit_test(test_confirmation_keys_have_defaults_and_ranges),
        cmocka_unit_test(test_missing_value_names_file_and_line),
        cmocka_unit_test(test_wrong_dimensions_name_the_matrix_line),
        cmocka_unit_test(test_missing_required_key_is_named),
        cmocka_unit_test(test_task_limits_are_read_and_checked),
        cmocka_unit_test(test_bad_values_are_refused_with_their_line),
        cmocka_unit_test(test_overlong_line_is_an_error_not_a_silent_truncation),
        cmocka_unit_test(test_fingerprint_covers_meaning_not_paths_or_timeouts),
        cmocka_unit_test(test_tuner_keys_are_the_settings_names),
        cmocka_unit_test(test_fingerprint_text_of_a_plain_config_ends_with_the_precheck),
        cmocka_unit_test(test_shipped_example_configs_parse),
        cmocka_unit_test(test_rig_ids_list_the_rigs_of_one_link),
        cmocka_unit_test(test_key_file_is_read_and_refused_when_exposed_or_malformed),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
