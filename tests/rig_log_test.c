/* rig_log: LCM logs of rig_state_t into transitions; foreign, truncated and mistyped logs. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <lcm/eventlog.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fwi_proto.h"
#include "io/rig_log.h"
#include "io/rig_log_calib.h"

static char path[256];

static int setup(void **s) {
    (void)s;
    snprintf(path, sizeof path, "/tmp/gt_rig_log_test_%d.lcm", (int)getpid());
    unlink(path);
    return 0;
}
static int teardown(void **s) { (void)s; unlink(path); return 0; }

static void put(lcm_eventlog_t *log, const char *ch, const void *data, int len) {
    lcm_eventlog_event_t ev;
    memset(&ev, 0, sizeof ev);
    ev.timestamp = 1;
    ev.channellen = (int32_t)strlen(ch);
    ev.datalen = len;
    ev.channel = (char *)ch;
    ev.data = (void *)data;
    assert_int_equal(lcm_eventlog_write_event(log, &ev), 0);
}

static void put_state(lcm_eventlog_t *log, const char *ch, int rig, int64_t tick, int nx) {
    gtmsg_rig_state_t m;
    memset(&m, 0, sizeof m);
    m.rig_id = rig;
    m.tick = tick;
    m.n_x = nx;
    m.n_u = 1;
    for (int i = 0; i < nx; ++i) m.x[i] = (double)tick + 0.1 * i;
    m.u[0] = -(double)tick;
    uint8_t buf[1024];
    int n = fwi_msg_encode(FWI_MSG_RIG_STATE, &m, buf, sizeof buf);
    assert_true(n > 0);
    put(log, ch, buf, n);
}

typedef struct collect { long n, episodes_seen; long last_episode; int ok; } collect;

static int on_transition(void *user, long episode, const double *x, const double *u,
                         const double *xn) {
    collect *c = user;
    c->n++;
    c->last_episode = episode;
    /* the next state is the following tick's, the input the one applied at x */
    if (xn[0] != x[0] + 1 || u[0] != -x[0] || xn[1] != xn[0] + 0.1) c->ok = 0;
    return 0;
}

static void test_consecutive_ticks_make_episodes_and_other_events_are_skipped(void **s) {
    (void)s;
    lcm_eventlog_t *log = lcm_eventlog_create(path, "w");
    put(log, "LCM_SELF_TEST", "hello", 5);
    for (int t = 0; t < 10; ++t) put_state(log, "GT_RIG_STATE", 1, t, 4);
    put_state(log, "GT_RIG_STATE", 2, 10, 4);               /* another rig */
    uint8_t junk[32] = {1, 2, 3};
    put(log, "GT_RIG_STATE", junk, sizeof junk);            /* fingerprint mismatch */
    for (int t = 20; t < 30; ++t) put_state(log, "SERIAL_GT_RIG_STATE", 1, t, 4);
    put_state(log, "GT_RIG_STATE", 1, 30, 4);
    put_state(log, "GT_RIG_STATE", 1, 30, 4);               /* repeated tick ends an episode */
    put_state(log, "GT_RIG_STATE", 1, 31, 4);
    lcm_eventlog_destroy(log);
    collect c = {0, 0, -1, 1};
    rig_log_stats st;
    char err[RIG_LOG_ERR_MAX] = "";
    if (rig_log_read(path, 1, 4, 1, on_transition, &c, &st, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(c.ok, 1);
    assert_int_equal(st.transitions, 9 + 10 + 1);
    assert_int_equal(c.n, st.transitions);
    assert_int_equal(st.episodes, 3);
    assert_int_equal(c.last_episode, 2);
    assert_int_equal(st.other_channel, 1);
    assert_int_equal(st.bad_fingerprint, 1);
    assert_int_equal(st.other_rig, 1);
}

static void expect_err(int nx, const char *want) {
    collect c = {0, 0, -1, 1};
    char err[RIG_LOG_ERR_MAX] = "";
    assert_int_equal(rig_log_read(path, -1, nx, 1, on_transition, &c, NULL, err, sizeof err), -1);
    if (!strstr(err, want)) fail_msg("'%s' lacks '%s'", err, want);
    assert_non_null(strstr(err, path));
}

static void test_truncated_log_names_the_offset_of_the_cut_event(void **s) {
    (void)s;
    lcm_eventlog_t *log = lcm_eventlog_create(path, "w");
    for (int t = 0; t < 3; ++t) put_state(log, "GT_RIG_STATE", 1, t, 4);
    lcm_eventlog_destroy(log);
    FILE *f = fopen(path, "rb");
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fclose(f);
    long per = n / 3;
    assert_int_equal(truncate(path, n - 10), 0);
    char want[64];
    snprintf(want, sizeof want, "truncated event at byte %ld", 2 * per);
    expect_err(4, want);
    assert_int_equal(truncate(path, 2 * per + 5), 0);       /* cut inside the header */
    expect_err(4, want);
}

static void test_foreign_file_and_log_of_another_type_are_refused(void **s) {
    (void)s;
    FILE *f = fopen(path, "w");
    fputs("[rig]\nnx = 4\nthis is not an LCM log at all\n", f);
    fclose(f);
    expect_err(4, "byte 0: not an LCM log");
    lcm_eventlog_t *log = lcm_eventlog_create(path, "w");
    gtmsg_gains_t g;
    memset(&g, 0, sizeof g);
    uint8_t buf[1024];
    int n = fwi_msg_encode(FWI_MSG_GAINS, &g, buf, sizeof buf);
    for (int i = 0; i < 4; ++i) put(log, "GT_GAINS", buf, n);
    put(log, "GT_RIG_STATE", buf, n);                        /* gains bytes on the state channel */
    lcm_eventlog_destroy(log);
    expect_err(4, "no gtmsg.rig_state_t events (5 events: 4 on other channels, 1 fingerprint mismatches");
    /* garbage between two good events */
    log = lcm_eventlog_create(path, "w");
    put_state(log, "GT_RIG_STATE", 1, 0, 4);
    lcm_eventlog_destroy(log);
    f = fopen(path, "rb");
    fseek(f, 0, SEEK_END);
    long first = ftell(f);
    fclose(f);
    f = fopen(path, "ab");
    fputs("garbage!", f);
    fclose(f);
    log = lcm_eventlog_create(path, "a");
    put_state(log, "GT_RIG_STATE", 1, 1, 4);
    lcm_eventlog_destroy(log);
    char want[64];
    snprintf(want, sizeof want, "byte %ld: not an LCM event", first);
    expect_err(4, want);
}

static void test_wrong_dimensions_name_the_event(void **s) {
    (void)s;
    lcm_eventlog_t *log = lcm_eventlog_create(path, "w");
    put_state(log, "GT_RIG_STATE", 1, 0, 2);
    lcm_eventlog_destroy(log);
    expect_err(4, "byte 0: rig_state_t has n_x = 2, n_u = 1; the config says nx = 4");
    expect_err(4, path);
    unlink(path);
    expect_err(4, "cannot open");
}


/* A 2-state log [angle, rate] at 4 ms ticks: the angle a slow sine, on the encoder grid when
 * `grid`, the rate its derivative; u a white-ish sequence. t_us steps by 4000 us, except at
 * tick `odd_tick` (if ≥ 0), which steps by 6000 us. */
static void write_angle_log(int grid, int64_t odd_tick) {
    lcm_eventlog_t *log = lcm_eventlog_create(path, "w");
    const double step = 2 * 3.141592653589793 / 2048, dt = 0.004;
    int64_t t_us = 0;
    for (int64_t t = 0; t < 400; ++t) {
        gtmsg_rig_state_t m;
        memset(&m, 0, sizeof m);
        m.rig_id = 1;
        m.tick = t;
        t_us += t == 0 ? 0 : (t == odd_tick ? 6000 : 4000);
        m.t_us = t_us;
        m.n_x = 2;
        m.n_u = 1;
        const double q = 0.5 * sin(3.0 * t * dt) + 0.05 * sin(41.0 * t * dt);
        m.x[0] = grid ? nearbyint(q / step) * step : q;
        m.x[1] = 1.5 * cos(3.0 * t * dt) + 2.05 * cos(41.0 * t * dt);
        m.u[0] = sin(0.7 * (double)(t * t));
        uint8_t buf[1024];
        int n = fwi_msg_encode(FWI_MSG_RIG_STATE, &m, buf, sizeof buf);
        assert_true(n > 0);
        put(log, "GT_RIG_STATE", buf, n);
    }
    lcm_eventlog_destroy(log);
}

static void test_feeder_rebuilds_encoder_logs_and_takes_true_states_at_face_value(void **s) {
    (void)s;
    gt_sysid id;
    rig_log_sysid_opts o;
    rig_log_sysid_opts_default(&o, 2);
    char err[RIG_LOG_ERR_MAX] = "";
    double dt = -1, kappa = -1;
    write_angle_log(1, -1);
    assert_int_equal(gt_sysid_init(&id, 2, 1, NULL), GT_OK);
    if (rig_log_identify(path, &o, &id, NULL, &dt, &kappa, err, sizeof err)) fail_msg("%s", err);
    assert_true(fabs(dt - 0.004) < 1e-12); /* rebuilt, the period from the controller clock */
    assert_int_equal(id.recon_on, 1);
    assert_int_equal(id.transitions, 400 - (GT_SYSID_DEFAULT_SMOOTH_LEN + 1));
    write_angle_log(0, -1);
    assert_int_equal(gt_sysid_init(&id, 2, 1, NULL), GT_OK);
    if (rig_log_identify(path, &o, &id, NULL, &dt, NULL, err, sizeof err)) fail_msg("%s", err);
    assert_true(dt == 0); /* off the grid: true states, face value */
    assert_int_equal(id.recon_on, 0);
    assert_int_equal(id.transitions, 399);
}

static void test_feeder_refuses_an_uneven_clock_by_tick(void **s) {
    (void)s;
    gt_sysid id;
    rig_log_sysid_opts o;
    rig_log_sysid_opts_default(&o, 2);
    char err[RIG_LOG_ERR_MAX] = "";
    write_angle_log(1, 123);
    assert_int_equal(gt_sysid_init(&id, 2, 1, NULL), GT_OK);
    assert_int_equal(rig_log_identify(path, &o, &id, NULL, NULL, NULL, err, sizeof err), -1);
    if (!strstr(err, "tick 123: t_us advanced by 6000 us, earlier ticks by 4000 us"))
        fail_msg("'%s'", err);
    o.dt = 0.004; /* a given period needs no clock */
    assert_int_equal(gt_sysid_init(&id, 2, 1, NULL), GT_OK);
    if (rig_log_identify(path, &o, &id, NULL, NULL, NULL, err, sizeof err)) fail_msg("%s", err);
}

/* The state window of the fit holds for the calibration data: transitions with a state outside
 * it are not stored, and each run of transitions inside it is a segment of its own. */
static long expected_in_window(int grid, double w0, long *samples) {
    const double step = 2 * 3.141592653589793 / 2048, dt = 0.004;
    long n = 0, run = 0;
    *samples = 0;
    for (int64_t t = 0; t < 399; ++t) {
        int in = 1;
        for (int64_t k = t; k <= t + 1; ++k) {
            const double q = 0.5 * sin(3.0 * k * dt) + 0.05 * sin(41.0 * k * dt);
            if (fabs(grid ? nearbyint(q / step) * step : q) > w0) in = 0;
        }
        if (in) { ++n; ++run; }
        if ((!in || t == 398) && run) { *samples += run + 1; run = 0; }
    }
    return n;
}

/* rig_log_identify of the log at path into id with o, as the callers of rig_log_calib_fill do. */
static void identify_into(gt_sysid *id, const rig_log_sysid_opts *o) {
    char err[RIG_LOG_ERR_MAX] = "";
    assert_int_equal(gt_sysid_init(id, 2, 1, NULL), GT_OK);
    if (rig_log_identify(path, o, id, NULL, NULL, NULL, err, sizeof err)) fail_msg("%s", err);
}

static void test_calibration_data_keep_the_state_window(void **s) {
    (void)s;
    rig_log_sysid_opts o;
    rig_log_sysid_opts_default(&o, 2);
    char err[RIG_LOG_ERR_MAX] = "";
    gt_status st;
    gt_calib *cal = gt_calib_create(2, 1, 1000, NULL, &st);
    assert_non_null(cal);
    int ok = 0;
    long samples = 0;
    gt_sysid id;
    write_angle_log(0, -1); /* face value: transitions */
    identify_into(&id, &o);
    if (rig_log_calib_fill(path, &o, &id, cal, &ok, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(ok, 1);
    assert_int_equal(gt_calib_transitions(cal), 399);
    o.window[0] = 0.3;
    identify_into(&id, &o);
    if (rig_log_calib_fill(path, &o, &id, cal, &ok, err, sizeof err)) fail_msg("%s", err);
    const long in0 = expected_in_window(0, 0.3, &samples);
    assert_true(in0 > 50 && in0 < 350);
    assert_int_equal(gt_calib_transitions(cal), in0);
    write_angle_log(1, -1); /* encoder log: raw samples, run by run */
    identify_into(&id, &o);
    if (rig_log_calib_fill(path, &o, &id, cal, &ok, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(ok, 1);
    expected_in_window(1, 0.3, &samples);
    assert_int_equal(gt_calib_samples(cal), samples);
    o.window[0] = INFINITY;
    identify_into(&id, &o);
    if (rig_log_calib_fill(path, &o, &id, cal, &ok, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(gt_calib_samples(cal), 400);
    gt_calib_destroy(cal);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_consecutive_ticks_make_episodes_and_other_events_are_skipped, setup, teardown),
        cmocka_unit_test_setup_teardown(test_truncated_log_names_the_offset_of_the_cut_event, setup, teardown),
        cmocka_unit_test_setup_teardown(test_foreign_file_and_log_of_another_type_are_refused, setup, teardown),
        cmocka_unit_test_setup_teardown(test_wrong_dimensions_name_the_event, setup, teardown),
        cmocka_unit_test_setup_teardown(test_feeder_rebuilds_encoder_logs_and_takes_true_states_at_face_value, setup, teardown),
        cmocka_unit_test_setup_teardown(test_feeder_refuses_an_uneven_clock_by_tick, setup, teardown),
        cmocka_unit_test_setup_teardown(test_calibration_data_keep_the_state_window, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
