/* daemon with several rigs, in process: three rigs (daemon_rig.h, one thread each) on one LCM
 * loopback URL and gaintuned with rig_ids = 1,2,3. The rigs' reports pass a gate
 * that fixes the completion order: a report goes out only when every evaluation in flight has
 * finished its episode, and then the one with the highest number first — so completions come
 * out of ask order, and the order depends on the set of evaluations in flight only, not on
 * which rig ran what or on timing. That makes sessions comparable: every evaluation exactly
 * once, its journaled sequence one its rig received, and a session crashed (at each crash
 * point, with evaluations in flight on the other rigs) then resumed gives the uninterrupted
 * session's evaluations, z and cost, in the same completion order. Without the gate: a rig
 * silent mid-episode is journaled out, its evaluation re-queued and run elsewhere, and it
 * rejoins. */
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

#define HORIZON 60
#define NRIGS 3
#define EVALS 10

static char dir[128], cfg_path[256], log_path[256], journal_path[256], url[64];

/* ---- the completion gate ------------------------------------------------------------------- */

static struct {
    pthread_mutex_t mu;
    int held[NRIGS];               /* evaluation whose report the rig holds (0 = none) */
    int64_t cur_seq[NRIGS];        /* the rig's gains sequence of this daemon run (-1: none) */
    int cur_eval[NRIGS];
    unsigned char released[EVALS + 1];
    int n_released;
    int open;                      /* 1: every report goes out at once (no gate) */
} G = {PTHREAD_MUTEX_INITIALIZER, {0}, {0}, {0}, {0}, 0, 0};

/* A new daemon run: what was held is history; evaluations already journaled stay released. */
static void gate_reset(const journal *j) {
    pthread_mutex_lock(&G.mu);
    memset(G.held, 0, sizeof G.held);
    memset(G.released, 0, sizeof G.released);
    for (int i = 0; i < NRIGS; ++i) G.cur_seq[i] = -1;
    G.n_released = 0;
    for (int i = 0; j && i < j->n_evals; ++i) {
        G.released[j->evals[i].eval] = 1;
        G.n_released++;
    }
    pthread_mutex_unlock(&G.mu);
}

static void gate_gains(int rig, const gtmsg_gains_t *g) {
    pthread_mutex_lock(&G.mu);
    if (g->seq != G.cur_seq[rig]) {
        G.cur_seq[rig] = g->seq;
        G.cur_eval[rig] = (int)g->episode_id;
        G.held[rig] = 0;
    }
    pthread_mutex_unlock(&G.mu);
}

/* 1: send this report now. Evaluation 1 runs alone, then NRIGS at a time until the end. */
static int gate_report(int rig, const gtmsg_report_t *r) {
    pthread_mutex_lock(&G.mu);
    int go = G.open;
    if (!go && r->seq == G.cur_seq[rig]) {
        int e = G.cur_eval[rig];
        if (G.released[e]) {
            go = 1; /* a repeat of a released report */
        } else {
            G.held[rig] = e;
            int left = EVALS - G.n_released, want = G.n_released == 0 ? 1 : left < NRIGS ? left : NRIGS;
            int n = 0, top = 0;
            for (int i = 0; i < NRIGS; ++i)
                if (G.held[i] && !G.released[G.held[i]]) { n++; if (G.held[i] > top) top = G.held[i]; }
            if (n == want && top == e) {
                G.released[e] = 1;
                G.n_released++;
                go = 1;
            }
        }
    }
    pthread_mutex_unlock(&G.mu);
    return go;
}

/* ---- the rigs ------------------------------------------------------------------------------ */

static rig R[NRIGS];

/* The gate sees every rig's gains (which evaluation it runs) and holds its reports. */
static int gated(rig *r, const gtmsg_report_t *rep) { return gate_report(r->o.rig_id - 1, rep); }
static void gains_seen(rig *r, const gtmsg_gains_t *g) { gate_gains(r->o.rig_id - 1, g); }

/* The rigs (daemon_rig.h) with ids 1..NRIGS, their reports through the gate, 0.5 ms per running
 * tick; a long watchdog (a resume identifies the model for a while). */
static void rigs_start(void) {
    for (int k = 0; k < NRIGS; ++k) {
        rig_opts o;
        rig_opts_default(&o);
        o.rig_id = k + 1;
        o.heartbeat_timeout_us = 2000000;
        o.run_ns = 500000;
        rig_start_on(&R[k], url, &o);
        R[k].report_gate = gated;
        R[k].on_gains = gains_seen;
    }
}

static void rigs_stop(void) {
    for (int k = 0; k < NRIGS; ++k) rig_stop(&R[k]);
}

/* every rig's running tick (ns) */
static void rigs_step_ns(long ns) {
    for (int k = 0; k < NRIGS; ++k) R[k].run_ns = ns;
}

/* ---- fixtures ------------------------------------------------------------------------------ */

static void write_sysid_log(void) { write_plant_log(log_path, 0.0); }

/* The pre-check never rejects (threshold 1): every evaluation takes a rig. Report timeout long:
 * the gate holds reports while the other rigs finish. */
static void write_config(int evaluations) {
    FILE *f = fopen(cfg_path, "w");
    assert_non_null(f);
    fprintf(f,
            "[rig]\nlink = %s\nrig_ids = 1, 2, 3\nnx = 2\nnu = 1\nx0 = [1.0, 0]\nhorizon = %d\n"
            "[task]\nQ = [1, 0] [0, 0.1]\nR = [[0.1]]\n"
            "[sysid]\nlog = %s\nmodel_samples = 200\n"
            "[tuner]\nevaluations = %d\nseed = 3\nbeta = 0.5\n"
            "[precheck]\nthreshold = 1\n"
            "[safety]\nack_timeout_ms = 300\nreport_timeout_ms = 20000\nretries = 2\n"
            "[journal]\npath = %s\n"
            "[output]\nbest_k = %s/best.csv\n",
            url, HORIZON, log_path, evaluations, journal_path, dir);
    fclose(f);
}

static int setup(void **s) {
    (void)s;
    snprintf(dir, sizeof dir, "/tmp/gt_daemon_multi_test_%d", (int)getpid());
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf %s && mkdir -p %s", dir, dir);
    assert_int_equal(system(cmd), 0);
    snprintf(cfg_path, sizeof cfg_path, "%s/t.ini", dir);
    snprintf(log_path, sizeof log_path, "%s/sysid.lcm", dir);
    snprintf(journal_path, sizeof journal_path, "%s/t.journal", dir);
    snprintf(url, sizeof url, "lcm://udpm://239.255.76.67:%d?ttl=0", 20000 + (int)((getpid() + 7) % 20000));
    write_sysid_log();
    write_config(EVALS);
    return 0;
}

static int teardown(void **s) {
    (void)s;
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    return system(cmd) == 0 ? 0 : -1;
}

static config cfg;
static volatile sig_atomic_t stop_flag;
static journal jr;

static void read_journal(void) {
    char e[JOURNAL_ERR_MAX];
    if (journal_read(&jr, journal_path, e, sizeof e)) fail_msg("%s", e);
}

static daemon_result run(daemon_crash_point cp, int crash_eval, char *err) {
    char e[CONFIG_ERR_MAX];
    if (config_load(&cfg, cfg_path, e, sizeof e)) fail_msg("%s", e);
    if (access(journal_path, F_OK) == 0) { read_journal(); gate_reset(&jr); }
    else gate_reset(NULL);
    daemon_opts o;
    memset(&o, 0, sizeof o);
    o.cfg = &cfg;
    o.stop = &stop_flag;
    static FILE *devnull;
    if (!devnull) devnull = fopen("/dev/null", "w");
    o.out = getenv("GT_TEST_VERBOSE") ? stdout : devnull;
    o.diag = o.out;
    o.crash_point = cp;
    o.crash_eval = crash_eval;
    stop_flag = 0;
    return daemon_run(&o, err, DAEMON_ERR_MAX);
}

/* ---- tests --------------------------------------------------------------------------------- */

/* Every evaluation once; each E's sequence is one its rig received; completions out of order. */
static void check_session(void) {
    read_journal();
    assert_int_equal(jr.n_evals, EVALS);
    assert_int_equal(jr.ended, 1);
    unsigned char seen[EVALS + 1] = {0};
    int out_of_order = 0, rigs_used = 0, used[NRIGS + 1] = {0};
    for (int i = 0; i < EVALS; ++i) {
        const journal_eval *e = &jr.evals[i];
        assert_true(e->eval >= 1 && e->eval <= EVALS && !seen[e->eval]);
        seen[e->eval] = 1;
        out_of_order += i > 0 && e->eval < jr.evals[i - 1].eval;
        assert_true(e->rig >= 1 && e->rig <= NRIGS);
        const rig *r = &R[e->rig - 1];
        if (!rig_saw_seq(r, (int64_t)e->seq)) fail_msg("evaluation %u: seq %u was never received by rig %u", e->eval, e->seq, e->rig);
        if (!used[e->rig]++) rigs_used++;
    }
    assert_true(out_of_order > 0);
    assert_int_equal(rigs_used, NRIGS);
    assert_int_equal(jr.evals[0].eval, 1);
    /* the rigs' one tuner calibrated its posterior scale on the log, journaled once */
    assert_true(jr.scale.present && jr.scale.c >= 1);
    assert_int_equal(jr.scale.source, JOURNAL_SCALE_CALIBRATED);
    /* then the confirmation (the defaults: evaluation 1 and the 2 cheapest others, 3 episodes
     * each), spread over the rigs: each V record's sequence one its rig received (V records
     * come in completion order) */
    assert_int_equal(jr.n_confirm, 9);
    int vused[NRIGS + 1] = {0}, vrigs = 0;
    uint32_t cand[3];
    int ncand = 0, per[3] = {0};
    for (int i = 0; i < jr.n_confirm; ++i) {
        const journal_confirm *v = &jr.confirm[i];
        assert_int_equal(v->status, JOURNAL_OK);
        assert_true(v->rig >= 1 && v->rig <= NRIGS);
        if (!rig_saw_seq(&R[v->rig - 1], (int64_t)v->seq)) fail_msg("confirmation seq %u was never received by rig %u", v->seq, v->rig);
        if (!vused[v->rig]++) vrigs++;
        int k = 0;
        while (k < ncand && cand[k] != v->eval) ++k;
        if (k == ncand) { assert_true(ncand < 3); cand[ncand++] = v->eval; }
        per[k]++;
        /* noise-free rigs: a confirmation costs what its candidate's evaluation did */
        int at = journal_find_eval(&jr, v->eval);
        assert_true(at >= 0 && jr.evals[at].J == v->J);
    }
    assert_int_equal(ncand, 3);
    assert_true(cand[0] == 1 || cand[1] == 1 || cand[2] == 1); /* the nominal candidate */
    for (int k = 0; k < 3; ++k) assert_int_equal(per[k], 3);
    assert_true(vrigs >= 2);
}

static journal ref;

static void test_three_rigs_every_evaluation_once_completions_out_of_order(void **s) {
    (void)s;
    char err[DAEMON_ERR_MAX] = "";
    rigs_start();
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    if (res != DAEMON_DONE) { rigs_stop(); fail_msg("result %d: %s", res, err); }
    check_session();
    rigs_stop();
    /* the gate releases the newest evaluation in flight: 1, 4, 5, ..., 10, 3, 2 */
    assert_int_equal(jr.evals[1].eval, 4);
    assert_int_equal(jr.evals[2].eval, 5);
    assert_int_equal(jr.evals[EVALS - 1].eval, 2);
    ref = jr;
}

/* Crashed at each point with evaluations in flight on the other rigs, then resumed: the same
 * evaluations in the same completion order with the same z and cost as the uninterrupted run. */
static void test_crash_with_evaluations_in_flight_then_resume_equals_the_uninterrupted(void **s) {
    (void)s;
    char err[DAEMON_ERR_MAX] = "";
    if (ref.n_evals != EVALS) {
        rigs_start();
        assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_DONE);
        rigs_stop();
        read_journal();
        ref = jr;
    }
    const struct { daemon_crash_point p; int eval; } crashes[] = {
        {DAEMON_CRASH_AFTER_INTENT, 3}, {DAEMON_CRASH_AFTER_REPORT, 4},
        {DAEMON_CRASH_AFTER_SEND, 6}, {DAEMON_CRASH_AFTER_EVAL, 7}, {DAEMON_CRASH_AFTER_JOURNAL, 8},
        {DAEMON_CRASH_CONFIRM_AFTER_SEND, 2}, {DAEMON_CRASH_CONFIRM_AFTER_RECORD, 5},
    };
    unlink(journal_path);
    rigs_start();
    for (size_t c = 0; c < sizeof crashes / sizeof crashes[0]; ++c) {
        daemon_result res = run(crashes[c].p, crashes[c].eval, err);
        if (res != DAEMON_STOPPED) { rigs_stop(); fail_msg("crash %zu: result %d: %s", c, res, err); }
        read_journal();
        if (crashes[c].p >= DAEMON_CRASH_CONFIRM_AFTER_SEND) {
            /* the 2nd confirmation episode sent (it runs beside the 1st: at most that one is
             * journaled); the 5th started has its V record on disk, completion order */
            if (crashes[c].p == DAEMON_CRASH_CONFIRM_AFTER_SEND ? jr.n_confirm > 1
                                                               : jr.n_confirm < 1 || jr.ended) {
                rigs_stop();
                fail_msg("crash %zu: %d confirmation episodes journaled", c, jr.n_confirm);
            }
            continue;
        }
        if (crashes[c].p != DAEMON_CRASH_AFTER_EVAL && crashes[c].p != DAEMON_CRASH_AFTER_JOURNAL &&
            jr.n_open < 2) {
            rigs_stop();
            fail_msg("crash %zu: only %d evaluations in flight", c, jr.n_open);
        }
    }
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    if (res != DAEMON_DONE) { rigs_stop(); fail_msg("resume: result %d: %s", res, err); }
    check_session();
    rigs_stop();
    for (int i = 0; i < EVALS; ++i) {
        const journal_eval *a = &ref.evals[i], *b = &jr.evals[i];
        if (a->eval != b->eval) fail_msg("completion %d: evaluation %u, uninterrupted %u", i + 1, b->eval, a->eval);
        assert_memory_equal(a->z, b->z, sizeof(double) * (size_t)a->dim);
        assert_true(a->cost == b->cost && a->status == b->status);
    }
    assert_true(jr.scale.c == ref.scale.c); /* the resumes recomputed the same c */
    /* the same candidates confirmed as often as in the uninterrupted session */
    for (int i = 0; i < ref.n_confirm; ++i) {
        int a = 0, b = 0;
        for (int k = 0; k < ref.n_confirm; ++k) a += ref.confirm[k].eval == ref.confirm[i].eval;
        for (int k = 0; k < jr.n_confirm; ++k) b += jr.confirm[k].eval == ref.confirm[i].eval;
        assert_int_equal(a, b);
    }
}

/* Rig 2 goes silent mid-episode for 1.5 s: it is taken out (R out), its evaluation re-queued
 * (Q, before the evaluation's next intent) and run on another rig; heard again it rejoins (R in)
 * and runs later evaluations. Every evaluation once. */
/* Rig 2's homings fail twice: its evaluation is journaled re-queued (homing-failed) and runs on
 * a rig that is back, told once; the session completes. Then a device fault on a rig stops it. */
static void test_homing_failures_requeue_never_tell_and_a_device_fault_stops(void **s) {
    (void)s;
    char err[DAEMON_ERR_MAX] = "";
    rigs_start();
    enum { N = 8 };
    write_config(N);
    G.open = 1;
    R[1].fail_homings = 2;
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    if (res != DAEMON_DONE) { G.open = 0; rigs_stop(); fail_msg("result %d: %s", res, err); }
    read_journal();
    assert_int_equal(jr.n_evals, N);
    unsigned char seen[N + 1] = {0};
    for (int i = 0; i < N; ++i) {
        assert_false(seen[jr.evals[i].eval]);
        seen[jr.evals[i].eval] = 1;
        assert_null(strstr(jr.evals[i].reason, "homing"));
    }
    int q = 0;
    for (int i = 0; i < jr.n_rig_events; ++i) {
        const journal_rig_event *ev = &jr.rig_events[i];
        if (ev->kind == JOURNAL_REQUEUE && ev->rig == 2 && !strcmp(ev->reason, "homing-failed")) q++;
        assert_true(ev->kind == JOURNAL_REQUEUE); /* no rig was taken out */
    }
    assert_int_equal(R[1].n_homing_failures, 2);
    assert_int_equal(q, 2);
    /* a device fault on rig 3 stops the session naming it; the journal keeps what was told */
    enum { N2 = 12 };
    write_config(N2);
    R[2].fault_status = FWI_STATUS_AMP_FAULT;
    res = run(DAEMON_CRASH_NONE, 0, err);
    G.open = 0;
    rigs_stop();
    assert_int_equal(res, DAEMON_FAILED);
    if (!strstr(err, "rig 3: device fault: amplifier fault")) fail_msg("%s", err);
    read_journal();
    assert_true(jr.n_evals >= N && jr.n_evals < N2);
    for (int i = 0; i < jr.n_evals; ++i) assert_null(strstr(jr.evals[i].reason, "amplifier"));
}

static void test_silent_rig_is_journaled_out_requeued_and_rejoins(void **s) {
    (void)s;
    char err[DAEMON_ERR_MAX] = "";
    rigs_start();
    enum { N = 16 };
    write_config(N);
    G.open = 1;
    rigs_step_ns(8000000); /* ~0.5 s episodes: the session outlasts the silence */
    R[1].freeze_on_gains = 1;
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    G.open = 0;
    rigs_step_ns(500000);
    rigs_stop();
    if (res != DAEMON_DONE) fail_msg("result %d: %s", res, err);
    read_journal();
    assert_int_equal(jr.n_evals, N);
    unsigned char seen[N + 1] = {0};
    for (int i = 0; i < N; ++i) {
        assert_false(seen[jr.evals[i].eval]);
        seen[jr.evals[i].eval] = 1;
    }
    int out = -1, q = -1, in = -1;
    for (int i = 0; i < jr.n_rig_events; ++i) {
        const journal_rig_event *ev = &jr.rig_events[i];
        if (ev->kind == JOURNAL_RIG_OUT && ev->rig == 2 && out < 0) out = i;
        if (ev->kind == JOURNAL_REQUEUE && ev->rig == 2 && q < 0) q = i;
        if (ev->kind == JOURNAL_RIG_IN && ev->rig == 2 && in < 0) in = i;
    }
    if (out < 0 || q < 0 || in < 0) fail_msg("rig records: out %d, re-queue %d, in %d", out, q, in);
    assert_true(out < q && q < in);
    assert_string_equal(jr.rig_events[out].reason, "silent");
    uint32_t k = jr.rig_events[q].eval;
    int later_on_2 = 0;
    for (int i = 0; i < N; ++i) {
        if (jr.evals[i].eval == k) assert_int_not_equal(jr.evals[i].rig, 2);
        later_on_2 |= jr.evals[i].rig == 2 && jr.evals[i].eval > k;
    }
    assert_true(later_on_2);
    assert_false(journal_rig_is_out(&jr, 2));
}

/* Sets the stop flag once the journal holds a Q record (a watcher thread). */
static volatile int watch_quit;
static void *stop_on_requeue(void *arg) {
    (void)arg;
    static char buf[1 << 16];
    while (!watch_quit) {
        FILE *f = fopen(journal_path, "r");
        size_t n = f ? fread(buf, 1, sizeof buf - 1, f) : 0;
        if (f) fclose(f);
        buf[n] = 0;
        if (strstr(buf, "\nGTJ1 Q ")) { stop_flag = 1; break; }
        struct timespec ts = {0, 20000000};
        nanosleep(&ts, NULL);
    }
    return NULL;
}

/* Stopped while rig 2 is out: the resumed session keeps it out (no heartbeats) until it is
 * heard, then journals it back (R in) and gives it work; every evaluation once. */
static void test_resume_keeps_a_rig_out_until_it_is_heard(void **s) {
    (void)s;
    enum { N = 14 };
    char err[DAEMON_ERR_MAX] = "";
    write_config(N);
    rigs_start();
    G.open = 1;
    rigs_step_ns(8000000);
    R[1].freeze_us = 60000000; /* silent until the test lets it go */
    R[1].freeze_on_gains = 1;
    pthread_t w;
    watch_quit = 0;
    assert_int_equal(pthread_create(&w, NULL, stop_on_requeue, NULL), 0);
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    watch_quit = 1;
    pthread_join(w, NULL);
    read_journal();
    int stopped_out = res == DAEMON_STOPPED && journal_rig_is_out(&jr, 2) && jr.n_evals < N;
    int in_before = 0;
    for (int i = 0; i < jr.n_rig_events; ++i) in_before += jr.rig_events[i].kind == JOURNAL_RIG_IN;
    R[1].frozen_until_us = 0; /* rig 2 answers again (its watchdog has it in SAFE) */
    res = run(DAEMON_CRASH_NONE, 0, err);
    G.open = 0;
    rigs_step_ns(500000);
    rigs_stop();
    if (!stopped_out) fail_msg("the first run did not stop with rig 2 out");
    if (res != DAEMON_DONE) fail_msg("resume: result %d: %s", res, err);
    read_journal();
    assert_int_equal(jr.n_evals, N);
    int in_after = 0, last_in = -1;
    for (int i = 0; i < jr.n_rig_events; ++i)
        if (jr.rig_events[i].kind == JOURNAL_RIG_IN && jr.rig_events[i].rig == 2) { in_after++; last_in = i; }
    assert_int_equal(in_before, 0);
    assert_int_equal(in_after, 1);
    assert_false(journal_rig_is_out(&jr, 2));
    int on_2 = 0;
    for (int i = jr.rig_events[last_in].after_evals; i < N; ++i) on_2 |= jr.evals[i].rig == 2;
    assert_true(on_2);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_three_rigs_every_evaluation_once_completions_out_of_order, setup, teardown),
        cmocka_unit_test_setup_teardown(test_crash_with_evaluations_in_flight_then_resume_equals_the_uninterrupted, setup, teardown),
        cmocka_unit_test_setup_teardown(test_homing_failures_requeue_never_tell_and_a_device_fault_stops, setup, teardown),
        cmocka_unit_test_setup_teardown(test_silent_rig_is_journaled_out_requeued_and_rejoins, setup, teardown),
        cmocka_unit_test_setup_teardown(test_resume_keeps_a_rig_out_until_it_is_heard, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
