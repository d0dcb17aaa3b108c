/* The in-process rig and the fixtures of the daemon tests (daemon_test.c, daemon_calib_test.c):
 * a linear plant behind firmware_iface's fwi_ctrl on a link of the test's own (real LCM on a
 * loopback port of its own, or a CAN socketpair), a synthetic system-ID log, the config, and a
 * session run in-process. Included once per test executable. */
#ifndef GT_TEST_DAEMON_FIXTURE_H
#define GT_TEST_DAEMON_FIXTURE_H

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

/* The plant (daemon_plant.h) runs noise-free on the rig, so a repeated K gives the same J. */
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
} rig;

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
    while (!r->quit) {
        int got;
        while ((got = link_recv(r->lk, m, 0)) == 1) {
            int type = m->type;
            if (type == FWI_MSG_GAINS && r->n_gains_msgs < 1024) {
                gtmsg_gains_t g;
                if (fwi_msg_decode(type, m->payload, m->len, &g) == FWI_OK)
                    r->seqs[r->n_gains_msgs++] = g.seq;
            }
            (void)fwi_ctrl_on_message(&r->ctrl, (uint8_t)type, m->payload, m->len, mono_us());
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

/* The system-ID log: 4 episodes of the plant under white input. bias > 0 adds bias * x0^2 to
 * the second state's step, a nonlinearity the linear model class cannot fit (the calibration's
 * c then exceeds 1). */
static void write_sysid_log(double bias) { write_plant_log(log_path, bias); }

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
    write_sysid_log(0);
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

static FILE *run_out; /* the session's output; NULL = /dev/null (stdout with GT_TEST_VERBOSE) */

static daemon_result run(daemon_crash_point cp, int crash_eval, char *err) {
    char e[CONFIG_ERR_MAX];
    if (config_load(&cfg, cfg_path, e, sizeof e)) fail_msg("%s", e);
    daemon_opts o;
    memset(&o, 0, sizeof o);
    o.cfg = &cfg;
    o.stop = &stop_flag;
    static FILE *devnull;
    if (!devnull) devnull = fopen("/dev/null", "w");
    o.out = run_out ? run_out : getenv("GT_TEST_VERBOSE") ? stdout : devnull;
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

#endif
