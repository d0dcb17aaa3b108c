/* daemon_excite: gaintuned's excitation experiment ([sysid] record = true) against the
 * in-process rig (daemon_rig.h, with process noise) over LCM loopback, serial
 * on a pty pair and CAN frames on a socketpair: every tick recorded into the LCM log, the
 * journal's S record, a resume that does not excite again, a re-recorded log caught, the state
 * limit stop (u = 0, data kept), the watchdog stop, a stop request mid-experiment, the rig's
 * refusal and bad experiment keys refused with their line. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <lcm/eventlog.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "daemon/config.h"
#include "daemon/daemon.h"
#include "fwi_ctrl.h"
#include "gaintune/gt_rng.h"
#include "io/journal.h"
#include "link/link.h"
#include "daemon_plant.h"
#include "daemon_rig.h"

static char dir[128], cfg_path[256], log_path[256], journal_path[256], gain_path[256];
static char rig_url[200], host_url[200];

/* ---- the rig ------------------------------------------------------------------------------- */

/* The rig (daemon_rig.h) with process noise (std 1e-4) at 1 kHz while an episode or an
 * experiment runs (so a link streams every tick), idle ticks every 0.5 ms; K = [60, 10] holds
 * the plant. */
static void rig_start(rig *r) {
    rig_opts o;
    rig_opts_default(&o);
    o.dt = 0.01;
    o.noise = 1e-4;
    o.noise_seed = 11;
    o.run_ns = 1000000;
    o.idle_ns = 500000;
    rig_start_on(r, rig_url, &o);
}

/* ---- the session --------------------------------------------------------------------------- */

/* sysid: the [sysid] keys after log/record/dt (NULL = 3 closed-loop experiments of 200 ticks). */
static void write_config(const char *sysid) {
    FILE *f = fopen(cfg_path, "w");
    assert_non_null(f);
    fprintf(f,
            "[rig]\nlink = %s\nrig_id = 1\nnx = 2\nnu = 1\nx0 = [0.5, 0]\nhorizon = 100\n"
            "[task]\nQ = [1, 0] [0, 0.1]\nR = [[0.1]]\n"
            "[sysid]\nlog = %s\nrecord = true\ndt = 0.01\nmodel_samples = 100\n%s\n"
            "[tuner]\nevaluations = 3\nseed = 3\nbeta = 0.5\n"
            "[safety]\nack_timeout_ms = 300\nreport_timeout_ms = 3000\nretries = 2\n"
            "[journal]\npath = %s\n",
            host_url, log_path,
            sysid ? sysid : "amplitude = 3\nexperiments = 3\nticks = 200\ngain = GAIN",
            journal_path);
    fclose(f);
    /* the gain file's path is only known here */
    char cmd[600];
    snprintf(cmd, sizeof cmd, "sed -i 's#= GAIN#= %s#' %s", gain_path, cfg_path);
    assert_int_equal(system(cmd), 0);
}

static config cfg;
static volatile sig_atomic_t stop_flag;

static daemon_result run(char *err) {
    char e[CONFIG_ERR_MAX];
    if (config_load(&cfg, cfg_path, e, sizeof e)) fail_msg("%s", e);
    daemon_opts o;
    memset(&o, 0, sizeof o);
    o.cfg = &cfg;
    o.stop = &stop_flag;
    static FILE *devnull;
    if (!devnull) devnull = fopen("/dev/null", "w");
    o.out = getenv("GT_TEST_VERBOSE") ? stdout : devnull;
    o.diag = o.out;
    stop_flag = 0;
    return daemon_run(&o, err, DAEMON_ERR_MAX);
}

static int setup(void **s) {
    (void)s;
    snprintf(dir, sizeof dir, "/tmp/gt_daemon_excite_test_%d", (int)getpid());
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf %s && mkdir -p %s", dir, dir);
    assert_int_equal(system(cmd), 0);
    snprintf(cfg_path, sizeof cfg_path, "%s/t.ini", dir);
    snprintf(log_path, sizeof log_path, "%s/sysid.lcm", dir);
    snprintf(journal_path, sizeof journal_path, "%s/t.journal", dir);
    snprintf(gain_path, sizeof gain_path, "%s/K.csv", dir);
    FILE *f = fopen(gain_path, "w");
    assert_non_null(f);
    fprintf(f, "60,10\n");
    fclose(f);
    /* real LCM on loopback, a port of our own so concurrent test runs never hear each other */
    snprintf(rig_url, sizeof rig_url, "lcm://udpm://239.255.76.67:%d?ttl=0",
             20000 + (int)((getpid() + 101) % 20000));
    snprintf(host_url, sizeof host_url, "%s", rig_url);
    write_config(NULL);
    return 0;
}

static int teardown(void **s) {
    (void)s;
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    return system(cmd) == 0 ? 0 : -1;
}

/* ---- reading the recorded log -------------------------------------------------------------- */

#define MAX_EXP 8
typedef struct experiment {
    long samples;                /* rig_state_t of it */
    int64_t seq, first_tick, last_tick;
    int gaps;                    /* ticks missing between consecutive samples */
    int n_excite, n_ack, n_report;
    gtmsg_rig_state_t last;
    gtmsg_report_t report;
} experiment;

/* Per experiment id (1-based) what the log holds; returns the number of rig_state_t. */
static long read_log(experiment *ex) {
    memset(ex, 0, sizeof(experiment) * MAX_EXP);
    lcm_eventlog_t *log = lcm_eventlog_create(log_path, "r");
    assert_non_null(log);
    long n = 0;
    lcm_eventlog_event_t *ev;
    while ((ev = lcm_eventlog_read_next_event(log)) != NULL) {
        for (int t = FWI_MSG_TYPE_MIN; t <= FWI_MSG_TYPE_MAX; ++t) {
            if (strcmp(ev->channel, fwi_channel(t))) continue;
            if (t == FWI_MSG_RIG_STATE) {
                gtmsg_rig_state_t st;
                assert_int_equal(fwi_msg_decode(t, ev->data, (size_t)ev->datalen, &st), FWI_OK);
                assert_true(st.experiment_id >= 1 && st.experiment_id < MAX_EXP);
                experiment *e = &ex[st.experiment_id];
                if (e->samples) e->gaps += (int)(st.tick - e->last_tick - 1);
                else e->first_tick = st.tick, e->seq = st.active_seq;
                assert_true(st.active_seq == e->seq);
                e->last_tick = st.tick;
                e->last = st;
                e->samples++;
                n++;
            } else if (t == FWI_MSG_REPORT) {
                gtmsg_report_t rep;
                assert_int_equal(fwi_msg_decode(t, ev->data, (size_t)ev->datalen, &rep), FWI_OK);
                ex[rep.episode_id].report = rep;
                ex[rep.episode_id].n_report++;
            } else if (t == FWI_MSG_ACK) {
                gtmsg_ack_t a;
                assert_int_equal(fwi_msg_decode(t, ev->data, (size_t)ev->datalen, &a), FWI_OK);
                ex[a.episode_id].n_ack++;
            } else if (t == FWI_MSG_EXCITE) {
                static gtmsg_excite_t x;
                assert_int_equal(fwi_msg_decode(t, ev->data, (size_t)ev->datalen, &x), FWI_OK);
                ex[x.experiment_id].n_excite++;
            }
        }
        lcm_eventlog_free_event(ev);
    }
    lcm_eventlog_destroy(log);
    return n;
}

static journal jr;

/* A completed recording of n experiments of `ticks` each: every tick and the ending one in the
 * log, the journal's S record, gains sequences above the experiments'. */
static void check_recording(int n, int ticks, const rig *r) {
    static experiment ex[MAX_EXP];
    long total = read_log(ex);
    assert_int_equal(total, (long)n * (ticks + 1));
    for (int k = 1; k <= n; ++k) {
        assert_int_equal(ex[k].samples, ticks + 1);
        assert_int_equal(ex[k].gaps, 0);
        assert_int_equal(ex[k].n_report, 1);
        assert_true(ex[k].n_excite >= 1 && ex[k].n_ack >= 1);
        assert_int_equal(ex[k].report.abort_reason, FWI_REASON_NONE);
        assert_int_equal(ex[k].report.steps, ticks);
        assert_true(ex[k].last_tick == ex[k].report.tick_end);
        assert_true(ex[k].last.u[0] == 0.0); /* the ending tick outputs zero */
        if (k > 1) assert_true(ex[k].seq > ex[k - 1].seq);
    }
    char e[JOURNAL_ERR_MAX];
    if (journal_read(&jr, journal_path, e, sizeof e)) fail_msg("%s", e);
    assert_true(jr.sysid.present && jr.sysid.recorded);
    assert_int_equal(jr.sysid.experiments, n);
    assert_int_equal(jr.sysid.samples, total);
    assert_true(jr.sysid.seq_first == (uint32_t)ex[1].seq && jr.sysid.seq_last == (uint32_t)ex[n].seq);
    assert_true(jr.n_evals >= 1 && jr.evals[0].seq > jr.sysid.seq_last);
    /* no [task] lqr_cost: the [sysid] gain ran once on the rig before evaluation 1, eta's
     * reference */
    assert_true(jr.nominal.present && jr.nominal.status == JOURNAL_OK && jr.nominal.J > 0);
    assert_true(jr.nominal.seq > jr.sysid.seq_last && jr.nominal.seq < jr.evals[0].seq);
    assert_true(jr.nominal.K[0] == 60 && jr.nominal.K[1] == 10);
    /* the rig ran each experiment once: accepted = experiments + the nominal gain + gains
     * episodes + confirmation episodes */
    int sent = 0;
    for (int i = 0; i < jr.n_evals; ++i) sent += jr.evals[i].seq != 0;
    assert_int_equal(fwi_ctrl_get_stats(&r->ctrl)->n_accepted, n + 1 + sent + jr.n_confirm);
}

/* ---- tests --------------------------------------------------------------------------------- */

static void session_over_the_link(void) {
    static rig r;
    rig_start(&r);
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("result %d: %s", res, err);
    check_recording(3, 200, &r);
}

static void test_excitation_over_lcm_records_every_tick_then_tunes_and_resumes(void **s) {
    (void)s;
    session_over_the_link();
    /* a resume identifies from the journaled log: the rig is not excited again */
    static rig r;
    rig_start(&r);
    write_config("amplitude = 3\nexperiments = 3\nticks = 200\ngain = GAIN");
    char cmd[1200], err[DAEMON_ERR_MAX] = "";
    /* ... and its convergence plot draws the nominal LQR's cost ([task] lqr_cost) */
    snprintf(cmd, sizeof cmd, "sed -i -e 's/^evaluations = 3/evaluations = 4/' -e "
             "'s/^R = .*/&\\nlqr_cost = 12.5/' %s && printf '[output]\\nplot = %s/c.png\\n' >> %s",
             cfg_path, dir, cfg_path);
    assert_int_equal(system(cmd), 0);
    snprintf(cmd, sizeof cmd, "cat > %s/plot.gp && printf png > %s/c.png", dir, dir);
    setenv("GAINTUNE_GNUPLOT", cmd, 1);
    daemon_result res = run(err);
    unsetenv("GAINTUNE_GNUPLOT");
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("resume: %s", err);
    assert_int_equal(r.n_excite_msgs, 0);
    snprintf(cmd, sizeof cmd, "grep -q \"12.5 with lines .* title 'nominal LQR (J = 12.5)'\" "
             "%s/plot.gp", dir);
    assert_int_equal(system(cmd), 0);
    /* a re-recorded (here: changed) log is caught before anything else */
    FILE *f = fopen(log_path, "a");
    fputc('x', f);
    fclose(f);
    assert_int_equal(run(err), DAEMON_FAILED);
    assert_non_null(strstr(err, "not the log the journal"));
    unlink(log_path);
    assert_int_equal(run(err), DAEMON_FAILED);
    assert_non_null(strstr(err, "missing, but the journal"));
}

static void test_excitation_over_serial_on_a_pty_pair(void **s) {
    (void)s;
    snprintf(rig_url, sizeof rig_url, "pty://%s/rig.pty", dir);
    snprintf(host_url, sizeof host_url, "serial://%s/rig.pty?baud=115200", dir);
    write_config(NULL);
    session_over_the_link();
}

static void test_excitation_over_can_frames_on_a_socketpair(void **s) {
    (void)s;
    int sv[2];
    assert_int_equal(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv), 0);
    snprintf(rig_url, sizeof rig_url, "can+fd://%d", sv[0]);
    snprintf(host_url, sizeof host_url, "can+fd://%d", sv[1]);
    write_config(NULL);
    session_over_the_link();
}

static void test_an_experiment_at_its_state_limit_stops_with_zero_output_and_keeps_its_data(void **s) {
    (void)s;
    /* open loop from x0 = 0: the unstable plant leaves |x_1| <= 0.3 */
    write_config("amplitude = 4\nexperiments = 3\nticks = 2000\nx0 = [0, 0]\nx_limit = [0.3, 20]");
    static rig r;
    rig_start(&r);
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("result %d: %s", res, err);
    static experiment ex[MAX_EXP];
    read_log(ex);
    for (int k = 1; k <= 3; ++k) {
        assert_int_equal(ex[k].report.abort_reason, FWI_REASON_STATE_LIMIT);
        assert_true(ex[k].report.steps > 10 && ex[k].report.steps < 2000);
        /* every tick up to the stop is kept, and the stop tick: out of the limit, u = 0 */
        assert_int_equal(ex[k].samples, ex[k].report.steps + 1);
        assert_int_equal(ex[k].gaps, 0);
        assert_true(ex[k].last_tick == ex[k].report.tick_end);
        assert_true(fabs(ex[k].last.x[0]) > 0.3);
        assert_true(ex[k].last.u[0] == 0.0);
    }
}

static void test_an_experiment_whose_homing_failed_runs_again_and_is_not_data(void **s) {
    (void)s;
    static rig r;
    rig_start(&r);
    r.fail_homings = 2; /* experiment 1's first two homings */
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("result %d: %s", res, err);
    assert_int_equal(r.n_homing_failures, 2);
    static experiment ex[MAX_EXP];
    long total = read_log(ex);
    /* the log's data is the three experiments that ran, whole, nothing of the failed ones */
    assert_int_equal(total, 3L * 201);
    assert_int_equal(ex[1].samples, 201);
    assert_int_equal(ex[1].gaps, 0);
    assert_int_equal(ex[1].n_report, 3); /* two homing failures, then the run */
    assert_int_equal(ex[1].report.abort_reason, FWI_REASON_NONE);
    assert_int_equal(ex[1].report.steps, 200);
    char e[JOURNAL_ERR_MAX];
    if (journal_read(&jr, journal_path, e, sizeof e)) fail_msg("%s", e);
    assert_int_equal(jr.sysid.experiments, 3);
    assert_int_equal(jr.sysid.samples, total);
    /* then a homing failure every time: the recording stops, naming the rig and the reason */
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -f %s %s", journal_path, log_path);
    assert_int_equal(system(cmd), 0);
    static rig r2;
    rig_start(&r2);
    r2.fail_homings = 1000;
    res = run(err);
    rig_stop(&r2);
    assert_int_equal(res, DAEMON_FAILED);
    if (!strstr(err, "rig 1: homing failed 4 times in a row") || !strstr(err, "experiment 1"))
        fail_msg("%s", err);
    assert_int_equal(r2.n_homing_failures, 4);
}

static void test_a_watchdog_stop_keeps_the_data_and_the_recording_goes_on(void **s) {
    (void)s;
    write_config("amplitude = 3\nexperiments = 3\nticks = 1000\ngain = GAIN");
    static rig r;
    rig_start(&r);
    r.mute_experiment = 2; /* the rig stops hearing heartbeats 50 ticks into experiment 2 */
    r.mute_after_ticks = 50;
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("result %d: %s", res, err);
    static experiment ex[MAX_EXP];
    read_log(ex);
    assert_int_equal(ex[2].report.abort_reason, FWI_REASON_WATCHDOG);
    assert_true(ex[2].report.steps >= 50 && ex[2].report.steps < 1000);
    assert_int_equal(ex[2].samples, ex[2].report.steps + 1);
    assert_true(ex[2].last.u[0] == 0.0);
    for (int k = 1; k <= 3; k += 2) {
        assert_int_equal(ex[k].report.abort_reason, FWI_REASON_NONE);
        assert_int_equal(ex[k].samples, 1001);
    }
    assert_true(ex[3].seq > ex[2].seq);
    char e[JOURNAL_ERR_MAX];
    if (journal_read(&jr, journal_path, e, sizeof e)) fail_msg("%s", e);
    assert_int_equal(jr.sysid.experiments, 3);
}

static void test_a_stop_request_mid_experiment_leaves_the_rig_safe_and_no_log(void **s) {
    (void)s;
    static rig r;
    rig_start(&r);
    r.stop_flag = &stop_flag;
    r.stop_after_ticks = 250; /* in experiment 2 */
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(err);
    assert_int_equal(res, DAEMON_STOPPED);
    assert_int_equal(r.final_mode, FWI_MODE_SAFE);
    assert_int_not_equal(access(log_path, F_OK), 0);
    char part[300];
    snprintf(part, sizeof part, "%s.part", log_path);
    assert_int_equal(access(part, F_OK), 0);
    assert_int_not_equal(access(journal_path, F_OK), 0);
    /* the next run records all of it, with sequences above the stopped experiments' */
    int64_t before = r.ctrl.last_seq;
    r.stop_after_ticks = 0;
    res = run(err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("rerun: %s", err);
    static experiment ex[MAX_EXP];
    read_log(ex);
    assert_true(ex[1].seq > before);
    assert_int_equal(ex[3].samples, 201);
}

static void test_the_rigs_refusal_of_an_experiment_stops_with_the_reason(void **s) {
    (void)s;
    write_config("amplitude = 80\nexperiments = 3\nticks = 200"); /* the rig's |u| <= 50 */
    static rig r;
    rig_start(&r);
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(err);
    rig_stop(&r);
    assert_int_equal(res, DAEMON_FAILED);
    if (!strstr(err, "rig 1 refused experiment 1 (excite seq 1): excitation amplitude") ||
        !strstr(err, "[sysid] amplitude is above the rig's input range"))
        fail_msg("message: %s", err);
    assert_int_not_equal(access(log_path, F_OK), 0);
    assert_int_not_equal(access(journal_path, F_OK), 0);
    assert_int_equal(fwi_ctrl_get_stats(&r.ctrl)->n_accepted, 0);
}

static void test_bad_experiment_keys_are_refused_naming_the_line(void **s) {
    (void)s;
    static const struct { const char *sysid, *want; } cases[] = {
        {"signal = chirp", "t.ini:16: [sysid] signal = 'chirp' is not white, prbs or multisine"},
        {"hold_ticks = 0", "t.ini:16: [sysid] hold_ticks must be >= 1"},
        {"signal = multisine\nsines = 17", "t.ini:17: [sysid] sines must be in 1..16"},
        {"f_min_hz = 5\nf_max_hz = 1", "t.ini:17: [sysid] f_max_hz = 1 is below f_min_hz = 5"},
        {"x_limit = [0.4, 1]", "t.ini:16: [sysid] x0 (default: [rig] x0): state 1 = 0.5 is "
                               "outside x_limit 0.4"},
        {"amplitude = -1", "t.ini:16: [sysid] amplitude of input 1 is -1: must be >= 0"},
        {"experiments = 0", "t.ini:16: [sysid] experiments must be in 1..1000"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        write_config(cases[i].sysid);
        static config c;
        char e[CONFIG_ERR_MAX] = "";
        assert_int_equal(config_load(&c, cfg_path, e, sizeof e), -1);
        if (!strstr(e, cases[i].want)) fail_msg("'%s': got '%s', want '%s'", cases[i].sysid, e, cases[i].want);
    }
    /* the gain file is read when the session records, before the rig is contacted */
    write_config("gain = GAIN\n[tuner]\nk_abs_max = 20");
    char err[DAEMON_ERR_MAX] = "";
    assert_int_equal(run(err), DAEMON_FAILED);
    if (!strstr(err, "t.ini:16: [sysid] gain: ") ||
        !strstr(err, "|K| = 60 at row 1, column 1 exceeds [tuner] k_abs_max = 20"))
        fail_msg("message: %s", err);
    assert_int_not_equal(access(log_path, F_OK), 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_excitation_over_lcm_records_every_tick_then_tunes_and_resumes, setup, teardown),
        cmocka_unit_test_setup_teardown(test_excitation_over_serial_on_a_pty_pair, setup, teardown),
        cmocka_unit_test_setup_teardown(test_excitation_over_can_frames_on_a_socketpair, setup, teardown),
        cmocka_unit_test_setup_teardown(test_an_experiment_at_its_state_limit_stops_with_zero_output_and_keeps_its_data, setup, teardown),
        cmocka_unit_test_setup_teardown(test_an_experiment_whose_homing_failed_runs_again_and_is_not_data, setup, teardown),
        cmocka_unit_test_setup_teardown(test_a_watchdog_stop_keeps_the_data_and_the_recording_goes_on, setup, teardown),
        cmocka_unit_test_setup_teardown(test_a_stop_request_mid_experiment_leaves_the_rig_safe_and_no_log, setup, teardown),
        cmocka_unit_test_setup_teardown(test_the_rigs_refusal_of_an_experiment_stops_with_the_reason, setup, teardown),
        cmocka_unit_test_setup_teardown(test_bad_experiment_keys_are_refused_naming_the_line, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
