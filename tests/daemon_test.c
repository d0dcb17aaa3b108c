/* daemon: whole sessions against an in-process rig (firmware_iface's fwi_ctrl + a linear plant)
 * over LCM loopback: completion, crash at every point of an episode then resume (same result as
 * an uninterrupted run), retries and clear stops, pre-check and validation never reaching the
 * rig, foreign journals refused, SIGTERM-style stop with the rig in SAFE, and the journal of a
 * session replayed through the studies' pipeline entry by entry. */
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
#include <sys/socket.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "daemon/config.h"
#include "daemon/daemon.h"
#include "fwi_ctrl.h"
#include "gaintune/gt_rng.h"
#include "bench/study_pipeline.h"
#include "io/journal.h"
#include "link/link.h"

/* The plant: x+ = A x + B u (noise-free so a repeated K gives the same J). dt 0.01 s.
 * An unstable, lightly coupled second-order system: open loop diverges, the LQR holds it. */
#define NX 2
#define NU 1
static const double PA[NX * NX] = {1.02, 0.01, 0.05, 0.99};
static const double PB[NX * NU] = {0.0, 0.01};
static const double TQ[NX * NX] = {1, 0, 0, 0.1};
static const double TR[NU * NU] = {0.1};
#define HORIZON 150

static char dir[128], cfg_path[256], log_path[256], journal_path[256];
static char url[64];

/* ---- the rig ------------------------------------------------------------------------------- */

typedef struct rig {
    pthread_t th;
    volatile int quit;
    volatile int drop_reports;          /* never send reports */
    volatile int drop_acks;             /* never send acks */
    volatile int stop_after_reports;    /* set *stop_flag after this many reports (0 = never) */
    volatile sig_atomic_t *stop_flag;
    link_t *lk;
    fwi_ctrl ctrl;
    double x[NX];
    int n_gains_msgs;                   /* gains messages received */
    int64_t seqs[1024];                 /* their seq numbers */
    int n_reports;
    volatile int final_mode;
    link_msg m;                         /* receive buffer (one per rig thread) */
    uint8_t buf[LINK_PAYLOAD_MAX + 1];
} rig;

static void sleep_us(long us) {
    struct timespec ts = {us / 1000000, (us % 1000000) * 1000};
    nanosleep(&ts, NULL);
}

static uint64_t mono_us(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

static int rig_send(void *user, uint8_t type, const uint8_t *p, size_t n) {
    rig *r = user;
    if (type == FWI_MSG_REPORT) {
        r->n_reports++;
        if (r->stop_after_reports && r->n_reports == r->stop_after_reports && r->stop_flag)
            *r->stop_flag = 1;
        if (r->drop_reports) return 0;
    }
    if (type == FWI_MSG_ACK && r->drop_acks) return 0;
    return link_send(r->lk, type, p, n) == GT_OK ? 0 : 1;
}

static int rig_reset(void *user, const double *x0, int n) {
    rig *r = user;
    memcpy(r->x, x0, sizeof(double) * (size_t)n);
    return 0;
}

static void *rig_main(void *arg) {
    rig *r = arg;
    link_msg *m = &r->m;
    uint8_t *buf = r->buf;
    while (!r->quit) {
        int got;
        while ((got = link_recv(r->lk, m, 0)) == 1) {
            int type = m->type;
            if (type == FWI_MSG_GAINS && r->n_gains_msgs < 1024) {
                gtmsg_gains_t g;
                if (fwi_msg_decode(type, m->payload, m->len, &g) == FWI_OK)
                    r->seqs[r->n_gains_msgs++] = g.seq;
            }
            buf[0] = (uint8_t)type;
            memcpy(buf + 1, m->payload, m->len);
            (void)fwi_ctrl_on_message(&r->ctrl, buf, m->len + 1, mono_us());
        }
        if (got < 0) break;
        double u[NU];
        int mode = fwi_ctrl_step(&r->ctrl, r->x, mono_us(), u);
        double xn[NX];
        for (int i = 0; i < NX; ++i) {
            xn[i] = 0;
            for (int k = 0; k < NX; ++k) xn[i] += PA[i * NX + k] * r->x[k];
            for (int k = 0; k < NU; ++k) xn[i] += PB[i * NU + k] * u[k];
        }
        if (mode == FWI_MODE_RUNNING) memcpy(r->x, xn, sizeof xn);
        else sleep_us(200); /* idle: do not spin */
        r->final_mode = mode;
    }
    return NULL;
}

static void rig_start(rig *r) {
    memset(r, 0, sizeof *r);
    link_error le;
    r->lk = link_open(url, LINK_ROLE_RIG, &le);
    if (!r->lk) fail_msg("rig link: %s", le.text);
    fwi_ctrl_config c;
    fwi_ctrl_config_default(&c);
    c.rig_id = 1;
    c.n_x = NX;
    c.n_u = NU;
    memcpy(c.Q, TQ, sizeof TQ);
    memcpy(c.R, TR, sizeof TR);
    c.u_min[0] = -50;
    c.u_max[0] = 50;
    for (int i = 0; i < NX; ++i) { c.x_min[i] = -20; c.x_max[i] = 20; }
    c.heartbeat_timeout_us = 300000;
    c.state_decimation = 0;
    c.status_period_us = 20000;
    fwi_ctrl_io io = {rig_send, rig_reset, r};
    assert_int_equal(fwi_ctrl_init(&r->ctrl, &c, &io, mono_us()), FWI_OK);
    assert_int_equal(pthread_create(&r->th, NULL, rig_main, r), 0);
}

static void rig_stop(rig *r) {
    r->quit = 1;
    pthread_join(r->th, NULL);
    link_close(r->lk);
}

/* ---- fixtures ------------------------------------------------------------------------------ */

static void write_sysid_log(void) {
    lcm_eventlog_t *log = lcm_eventlog_create(log_path, "w");
    assert_non_null(log);
    gt_rng rng;
    gt_rng_seed(&rng, 7);
    int64_t tick = 0;
    for (int ep = 0; ep < 4; ++ep) {
        double x[NX] = {0.1 * ep, 0};
        for (int t = 0; t < 120; ++t, ++tick) {
            gtmsg_rig_state_t m;
            memset(&m, 0, sizeof m);
            m.rig_id = 1;
            m.tick = tick;
            m.n_x = NX;
            m.n_u = NU;
            double u = 3.0 * gt_rng_normal(&rng);
            memcpy(m.x, x, sizeof x);
            m.u[0] = u;
            uint8_t b[512];
            int n = fwi_msg_encode(FWI_MSG_RIG_STATE, &m, b, sizeof b);
            assert_true(n > 0);
            lcm_eventlog_event_t ev = {0, 1, (int32_t)strlen("GT_RIG_STATE"), n,
                                       (char *)"GT_RIG_STATE", b};
            assert_int_equal(lcm_eventlog_write_event(log, &ev), 0);
            double xn[NX];
            for (int i = 0; i < NX; ++i) {
                xn[i] = PB[i] * u + 1e-4 * gt_rng_normal(&rng);
                for (int k = 0; k < NX; ++k) xn[i] += PA[i * NX + k] * x[k];
            }
            memcpy(x, xn, sizeof x);
        }
        tick += 5; /* a gap: the next episode */
    }
    lcm_eventlog_destroy(log);
}

/* tuner: the [tuner] section's body (NULL = the default); extra: further sections. */
static void write_config2(const char *tuner, const char *extra) {
    FILE *f = fopen(cfg_path, "w");
    assert_non_null(f);
    fprintf(f,
            "[rig]\nlink = %s\nrig_id = 1\nnx = 2\nnu = 1\nx0 = [1.0, 0]\nhorizon = %d\n"
            "[task]\nQ = [1, 0] [0, 0.1]\nR = [[0.1]]\n"
            "[sysid]\nlog = %s\nmodel_samples = 200\n"
            "[tuner]\n%s\n"
            "[safety]\nack_timeout_ms = 300\nreport_timeout_ms = 1500\nretries = 2\n"
            "[journal]\npath = %s\n"
            "[output]\nbest_k = %s/best.csv\n%s\n",
            url, HORIZON, log_path, tuner ? tuner : "evaluations = 8\nseed = 3\nbeta = 0.5",
            journal_path, dir, extra ? extra : "");
    fclose(f);
}

static void write_config(const char *extra) { write_config2(NULL, extra); }

static int count_lines(const char *path, const char *prefix) {
    FILE *f = fopen(path, "r");
    assert_non_null(f);
    static char line[20000];
    int n = 0;
    while (fgets(line, sizeof line, f)) n += !strncmp(line, prefix, strlen(prefix));
    fclose(f);
    return n;
}

static int setup(void **s) {
    (void)s;
    snprintf(dir, sizeof dir, "/tmp/gt_daemon_test_%d", (int)getpid());
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf %s && mkdir -p %s", dir, dir);
    assert_int_equal(system(cmd), 0);
    snprintf(cfg_path, sizeof cfg_path, "%s/t.ini", dir);
    snprintf(log_path, sizeof log_path, "%s/sysid.lcm", dir);
    snprintf(journal_path, sizeof journal_path, "%s/t.journal", dir);
    /* real LCM on loopback, a port of our own so concurrent test runs never hear each other */
    snprintf(url, sizeof url, "lcm://udpm://239.255.76.67:%d?ttl=0",
             20000 + (int)(getpid() % 20000));
    write_sysid_log();
    write_config(NULL);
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

static daemon_result run(daemon_crash_point cp, int crash_eval, char *err) {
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
    o.crash_point = cp;
    o.crash_eval = crash_eval;
    stop_flag = 0;
    return daemon_run(&o, err, DAEMON_ERR_MAX);
}

static journal jr;

static void read_journal(void) {
    char e[JOURNAL_ERR_MAX];
    if (journal_read(&jr, journal_path, e, sizeof e)) fail_msg("%s", e);
}

/* Every evaluation exactly once, in order; sent ones with unique, increasing sequences. */
static void check_journal_sane(int n) {
    read_journal();
    assert_int_equal(jr.n_evals, n);
    uint32_t last = 0;
    for (int i = 0; i < n; ++i) {
        assert_int_equal(jr.evals[i].eval, (uint32_t)i + 1);
        if (jr.evals[i].seq) {
            assert_true(jr.evals[i].seq > last);
            last = jr.evals[i].seq;
        }
    }
}

/* ---- tests --------------------------------------------------------------------------------- */

static void test_session_completes_and_starts_from_the_map_lqr(void **s) {
    (void)s;
    static rig r;
    rig_start(&r);
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("result %d: %s", res, err);
    check_journal_sane(8);
    assert_int_equal(jr.ended, 1);
    assert_int_equal(jr.evals[0].status, JOURNAL_OK);
    /* the rig ran what the journal says: one gains message per sent evaluation */
    int sent = 0;
    for (int i = 0; i < 8; ++i) sent += jr.evals[i].seq != 0;
    assert_int_equal(r.n_gains_msgs, sent);
    FILE *f = fopen(cfg.best_k, "r");
    assert_non_null(f);
    double k1, k2;
    assert_int_equal(fscanf(f, "%lf,%lf", &k1, &k2), 2);
    fclose(f);
    int b = journal_best(&jr);
    assert_true(k1 == jr.evals[b].K[0] && k2 == jr.evals[b].K[1]);
    /* a completed session run again does not touch the rig: it only prints the summary */
    static rig r2;
    rig_start(&r2);
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_DONE);
    rig_stop(&r2);
    assert_int_equal(r2.n_gains_msgs, 0);
}

static void test_crash_at_every_point_then_resume_matches_the_uninterrupted_session(void **s) {
    (void)s;
    static rig r;
    char err[DAEMON_ERR_MAX] = "";
    rig_start(&r);
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_DONE);
    rig_stop(&r);
    read_journal();
    static journal ref;
    ref = jr;
    const daemon_crash_point points[] = {DAEMON_CRASH_AFTER_INTENT, DAEMON_CRASH_AFTER_SEND,
                                         DAEMON_CRASH_AFTER_REPORT, DAEMON_CRASH_AFTER_EVAL};
    for (int p = 0; p < 4; ++p) {
        unlink(journal_path);
        rig_start(&r);
        /* two crashes in one session, at evaluations 1 and 4 */
        assert_int_equal(run(points[p], 1, err), DAEMON_STOPPED);
        assert_int_equal(run(points[p], 4, err), DAEMON_STOPPED);
        daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
        rig_stop(&r);
        if (res != DAEMON_DONE) fail_msg("crash point %d: %s", points[p], err);
        check_journal_sane(8);
        for (int i = 0; i < 8; ++i) {
            /* resumed exactly: same points, same costs as the session that never crashed */
            assert_memory_equal(jr.evals[i].z, ref.evals[i].z, sizeof(double) * (size_t)jr.h.dim);
            assert_true(jr.evals[i].cost == ref.evals[i].cost);
        }
        /* an episode in flight at a crash was re-requested with a new sequence: one intent more
         * per crash than sent evaluations (none for a crash after the evaluation record) */
        int sent = 0;
        for (int i = 0; i < 8; ++i) sent += jr.evals[i].seq != 0;
        int extra = count_lines(journal_path, "GTJ1 I ") - sent;
        if (points[p] == DAEMON_CRASH_AFTER_EVAL) assert_int_equal(extra, 0);
        else assert_true(extra >= 2);
    }
}

static void test_rig_silent_stops_with_a_clear_reason(void **s) {
    (void)s;
    char err[DAEMON_ERR_MAX] = "";
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_FAILED);
    assert_non_null(strstr(err, "silent"));
}

static void test_lost_reports_resend_the_same_sequence_then_stop(void **s) {
    (void)s;
    static rig r;
    rig_start(&r);
    r.drop_reports = 1;
    char err[DAEMON_ERR_MAX] = "";
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_FAILED);
    rig_stop(&r);
    assert_non_null(strstr(err, "no episode report for gains seq"));
    /* 1 send + retries (2) re-sends, all the same sequence; the rig ran one episode */
    assert_int_equal(r.n_gains_msgs, 3);
    assert_true(r.seqs[0] == r.seqs[1] && r.seqs[1] == r.seqs[2]);
    assert_int_equal(fwi_ctrl_get_stats(&r.ctrl)->n_accepted, 1);
    read_journal();
    assert_int_equal(jr.n_evals, 0); /* nothing counted */
}

static void test_lost_acks_resend_the_same_sequence_then_stop(void **s) {
    (void)s;
    static rig r;
    rig_start(&r);
    r.drop_acks = 1;
    r.drop_reports = 1;
    char err[DAEMON_ERR_MAX] = "";
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_FAILED);
    rig_stop(&r);
    assert_non_null(strstr(err, "did not acknowledge gains seq"));
    assert_int_equal(r.n_gains_msgs, 3);
}

static void test_gains_outside_the_absolute_bound_never_reach_the_rig(void **s) {
    (void)s;
    write_config2("evaluations = 4\nseed = 3\npenalty = 1000\nk_abs_max = 0.001", NULL);
    static rig r;
    rig_start(&r);
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("%s", err);
    read_journal();
    assert_int_equal(r.n_gains_msgs, 0);
    for (int i = 0; i < jr.n_evals; ++i) {
        assert_int_equal(jr.evals[i].status, JOURNAL_REJECTED_INVALID);
        assert_true(jr.evals[i].cost == 1000);
    }
}

static void test_precheck_rejections_are_never_sent_and_get_the_penalty(void **s) {
    (void)s;
    /* a huge box makes the optimiser propose gains the model predicts unstable */
    write_config2("evaluations = 8\nseed = 3\nbeta = 60\nmethod = k-ind",
                  "[precheck]\nthreshold = 0.2\n");
    static rig r;
    rig_start(&r);
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("%s", err);
    read_journal();
    int rejected = 0, sent = 0;
    for (int i = 0; i < jr.n_evals; ++i) {
        const journal_eval *e = &jr.evals[i];
        if (e->status == JOURNAL_REJECTED_PRECHECK) {
            ++rejected;
            assert_true(e->p_unstable > 0.2);
            assert_int_equal(e->seq, 0);
            assert_true(e->cost == jr.evals[0].J); /* default penalty: the initial cost */
            assert_string_equal(e->reason, "predicted-unstable");
        } else {
            assert_true(e->p_unstable <= 0.2);
            ++sent;
        }
    }
    assert_true(rejected > 0);
    assert_int_equal(r.n_gains_msgs, sent);
}

static void test_journal_of_another_config_is_refused(void **s) {
    (void)s;
    static rig r;
    rig_start(&r);
    char err[DAEMON_ERR_MAX] = "";
    assert_int_equal(run(DAEMON_CRASH_AFTER_EVAL, 2, err), DAEMON_STOPPED);
    long before;
    FILE *f = fopen(journal_path, "r");
    fseek(f, 0, SEEK_END);
    before = ftell(f);
    fclose(f);
    write_config2("evaluations = 8\nseed = 4\nbeta = 0.5", NULL); /* the seed changes the meaning */
    assert_int_equal(run(DAEMON_CRASH_NONE, 0, err), DAEMON_FAILED);
    rig_stop(&r);
    assert_non_null(strstr(err, "different config"));
    f = fopen(journal_path, "r");
    fseek(f, 0, SEEK_END);
    assert_int_equal(ftell(f), before);
    fclose(f);
}

static void test_stop_request_puts_the_rig_in_safe_and_the_session_resumes(void **s) {
    (void)s;
    static rig r;
    rig_start(&r);
    r.stop_flag = &stop_flag;
    r.stop_after_reports = 3;
    char err[DAEMON_ERR_MAX] = "";
    /* run() clears stop_flag first; the rig sets it after its third report */
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    assert_int_equal(res, DAEMON_STOPPED);
    sleep_us(100000);
    assert_int_equal(r.final_mode, FWI_MODE_SAFE);
    r.stop_after_reports = 0;
    res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("%s", err);
    check_journal_sane(8);
}

static void test_two_rigs_with_one_id_stop_the_session(void **s) {
    (void)s;
    static rig a, b;
    rig_start(&a);
    sleep_us(50000); /* the second rig's counters trail the first one's */
    rig_start(&b);
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&a);
    rig_stop(&b);
    assert_int_equal(res, DAEMON_FAILED);
    if (!strstr(err, "two rigs answer as rig 1")) fail_msg("%s", err);
    read_journal();
    assert_true(jr.n_evals < 8); /* stopped before the session could finish */
}

static void test_session_over_a_can_socketpair(void **s) {
    (void)s;
    /* struct can_frame records over socketpair(AF_UNIX, SOCK_SEQPACKET): ISO-TP both ways */
    int sv[2];
    assert_int_equal(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, sv), 0);
    char daemon_url[64];
    snprintf(url, sizeof url, "can+fd://%d", sv[0]);
    snprintf(daemon_url, sizeof daemon_url, "can+fd://%d", sv[1]);
    static rig r;
    rig_start(&r);
    snprintf(url, sizeof url, "%s", daemon_url);
    write_config2("evaluations = 4\nseed = 3\nbeta = 0.5", NULL);
    char err[DAEMON_ERR_MAX] = "";
    daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
    rig_stop(&r);
    if (res != DAEMON_DONE) fail_msg("%s", err);
    check_journal_sane(4);
    assert_int_equal(r.n_gains_msgs, 4);
    assert_int_equal(fwi_ctrl_get_stats(&r.ctrl)->n_completed, 4);
}

/* ---- the daemon and the studies run one pipeline -------------------------------------------- */

typedef struct replay_ctx {
    const journal *j;
    int horizon;
    int n, mismatches;            /* entries seen; entries that differ from the journal */
    int verdicts[4];              /* gt_tuner_verdict counts */
} replay_ctx;

/* The outcome of an episode as gaintuned told it: the journaled J when it completed, else an
 * abort after 0 steps (the rig's refusals too). */
static int journaled_episode(void *user, const gt_tuner_query *q, study_outcome *o) {
    replay_ctx *c = user;
    if (q->index >= c->j->n_evals) return 1;
    const journal_eval *e = &c->j->evals[q->index];
    o->J = e->status == JOURNAL_OK ? e->J : 0.0;
    o->steps = e->status == JOURNAL_OK ? c->horizon : 0;
    o->has_x_final = 0;
    return 0;
}

static int verdict_fits(const gt_tuner_query *q, const journal_eval *e) {
    const char *name = gt_tuner_reason_name(q->reason);
    switch (q->verdict) {
    case GT_TUNER_RUN:
        return e->status == JOURNAL_OK || e->status == JOURNAL_ABORTED ||
               e->status == JOURNAL_REJECTED_RIG;
    case GT_TUNER_REJECT_PRECHECK:
        return e->status == JOURNAL_REJECTED_PRECHECK && !strcmp(e->reason, name);
    case GT_TUNER_REJECT_INFEASIBLE:
        return e->status == JOURNAL_REJECTED_INVALID && !strncmp(e->reason, "dlqr-", 5);
    case GT_TUNER_REJECT_INVALID:
        return e->status == JOURNAL_REJECTED_INVALID && !strcmp(e->reason, name);
    }
    return 0;
}

/* Same gains, verdict, GP observation (z, told cost) and pre-check fraction as the journal. */
static int same_as_journal(void *user, const gt_tuner *t, const gt_tuner_query *q,
                           const study_outcome *o, double told) {
    (void)t;
    (void)o;
    replay_ctx *c = user;
    const journal_eval *e = &c->j->evals[q->index];
    int same = e->eval == (uint32_t)q->index + 1 && e->dim == q->d &&
               !memcmp(e->z, q->z, sizeof(double) * (size_t)q->d) &&
               !memcmp(e->K, q->K, sizeof(double) * NX * NU) && told == e->cost &&
               verdict_fits(q, e) &&
               (isnan(e->p_unstable) ? isnan(q->unstable_fraction)
                                     : e->p_unstable == q->unstable_fraction);
    if (!same && getenv("GT_TEST_VERBOSE"))
        print_message("entry %d differs: verdict %s, told %.17g, journal %s cost %.17g\n",
                      q->index + 1, gt_tuner_verdict_name(q->verdict), told,
                      journal_status_name(e->status), e->cost);
    c->n++;
    c->mismatches += !same;
    c->verdicts[q->verdict]++;
    return 0;
}

/* The studies' path: the session's log read as the studies read theirs, its settings, and the
 * journaled outcomes through study_tune. */
static replay_ctx replay_through_the_study(const gt_tuner_settings *ts) {
    static gt_sysid id;
    static gt_sysid_post post;
    char err[512];
    assert_int_equal(gt_sysid_init(&id, NX, NU, NULL), GT_OK);
    if (study_identify_log(log_path, NX, RIG_LOG_AUTO, &id, err, sizeof err)) fail_msg("%s", err);
    assert_int_equal(gt_sysid_posterior(&id, &post), GT_OK);
    replay_ctx c;
    memset(&c, 0, sizeof c);
    c.j = &jr;
    c.horizon = cfg.horizon;
    if (study_tune(ts, &post, cfg.Q, cfg.R, jr.n_evals, cfg.horizon, journaled_episode,
                   same_as_journal, &c, err, sizeof err))
        fail_msg("study_tune: %s", err);
    return c;
}

static void test_a_daemon_journal_replays_through_the_study_pipeline_entry_by_entry(void **s) {
    (void)s;
    /* plain runs with DDA; pre-check rejections; gains over k_abs_max rejected as invalid */
    const char *tuners[] = {"evaluations = 8\nseed = 3\nbeta = 0.5",
                            "evaluations = 8\nseed = 3\nbeta = 60\nmethod = k-ind",
                            "evaluations = 4\nseed = 3\npenalty = 1000\nk_abs_max = 0.001"};
    const char *extras[] = {NULL, "[precheck]\nthreshold = 0.2\n", NULL};
    int verdicts[4] = {0, 0, 0, 0};
    for (int k = 0; k < 3; ++k) {
        unlink(journal_path);
        write_config2(tuners[k], extras[k]);
        static rig r;
        rig_start(&r);
        char err[DAEMON_ERR_MAX] = "";
        daemon_result res = run(DAEMON_CRASH_NONE, 0, err);
        rig_stop(&r);
        if (res != DAEMON_DONE) fail_msg("session %d: %s", k, err);
        read_journal();
        gt_tuner_settings ts;
        daemon_tuner_settings(&cfg, &ts);
        replay_ctx c = replay_through_the_study(&ts);
        assert_int_equal(c.n, jr.n_evals);
        if (c.mismatches) fail_msg("session %d: %d of %d entries differ", k, c.mismatches, c.n);
        for (int v = 0; v < 4; ++v) verdicts[v] += c.verdicts[v];
        /* the comparison can fail: the same path with another seed differs */
        gt_tuner_settings other = ts;
        other.seed += 1;
        assert_true(replay_through_the_study(&other).mismatches > 0);
    }
    assert_true(verdicts[GT_TUNER_RUN] > 0);
    assert_true(verdicts[GT_TUNER_REJECT_PRECHECK] > 0);
    assert_true(verdicts[GT_TUNER_REJECT_INVALID] > 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_session_completes_and_starts_from_the_map_lqr, setup, teardown),
        cmocka_unit_test_setup_teardown(test_crash_at_every_point_then_resume_matches_the_uninterrupted_session, setup, teardown),
        cmocka_unit_test_setup_teardown(test_rig_silent_stops_with_a_clear_reason, setup, teardown),
        cmocka_unit_test_setup_teardown(test_lost_reports_resend_the_same_sequence_then_stop, setup, teardown),
        cmocka_unit_test_setup_teardown(test_lost_acks_resend_the_same_sequence_then_stop, setup, teardown),
        cmocka_unit_test_setup_teardown(test_gains_outside_the_absolute_bound_never_reach_the_rig, setup, teardown),
        cmocka_unit_test_setup_teardown(test_precheck_rejections_are_never_sent_and_get_the_penalty, setup, teardown),
        cmocka_unit_test_setup_teardown(test_journal_of_another_config_is_refused, setup, teardown),
        cmocka_unit_test_setup_teardown(test_stop_request_puts_the_rig_in_safe_and_the_session_resumes, setup, teardown),
        cmocka_unit_test_setup_teardown(test_two_rigs_with_one_id_stop_the_session, setup, teardown),
        cmocka_unit_test_setup_teardown(test_session_over_a_can_socketpair, setup, teardown),
        cmocka_unit_test_setup_teardown(test_a_daemon_journal_replays_through_the_study_pipeline_entry_by_entry, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
