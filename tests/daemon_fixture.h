/* The fixtures of the daemon tests (daemon_test.c, daemon_calib_test.c, daemon_confirm_test.c):
 * the in-process rig (daemon_rig.h) on a link of the test's own (real LCM on a loopback port of
 * its own, or a CAN socketpair), a synthetic system-ID log, the config, a session run
 * in-process, and a monitor on the session's status URL. Included once per test executable. */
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
#include "daemon_rig.h"

/* The plant (daemon_plant.h) runs noise-free on the rig, so a repeated K gives the same J. */
#define HORIZON 150

static char dir[128], cfg_path[256], log_path[256], journal_path[256];
static char url[64];

/* The rig (daemon_rig.h) on the test's url, noise-free, running its episodes at full speed. */
static void rig_start(rig *r) { rig_start_on(r, url, NULL); }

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
    rig_stop_all(); /* the rig of a test that failed before its rig_stop */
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

/* run with the session's output into the file at path (overwritten). */
static inline daemon_result run_into(const char *path, daemon_crash_point cp, int crash_eval, char *err) {
    if (!(run_out = fopen(path, "w"))) fail_msg("cannot write %s", path);
    const daemon_result res = run(cp, crash_eval, err);
    fclose(run_out);
    run_out = NULL;
    return res;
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

/* Hard episodes of journal j counted from its records, the reference ref: every episode that ran
 * (E, N and V records but the rejected ones) that aborted or completed above 3 ref. */
static inline int hard_of(const journal *j, double ref) {
    int n = 0;
    for (int i = 0; i < j->n_evals; ++i)
        n += j->evals[i].status == JOURNAL_ABORTED || (j->evals[i].status == JOURNAL_OK && j->evals[i].J > 3 * ref);
    if (j->nominal.present)
        n += j->nominal.status == JOURNAL_ABORTED || (j->nominal.status == JOURNAL_OK && j->nominal.J > 3 * ref);
    for (int i = 0; i < j->n_confirm; ++i)
        n += j->confirm[i].status == JOURNAL_ABORTED || (j->confirm[i].status == JOURNAL_OK && j->confirm[i].J > 3 * ref);
    return n;
}

/* The candidates of journal j's V records, in order of their first V record. */
typedef struct vgroup { uint32_t eval; int n, out; double sum, ss, mean; } vgroup;
static inline int vgroups(const journal *j, vgroup *g, int cap) {
    int n = 0;
    for (int i = 0; i < j->n_confirm; ++i) {
        const journal_confirm *v = &j->confirm[i];
        int k = 0;
        while (k < n && g[k].eval != v->eval) ++k;
        if (k == n) { assert_true(n < cap); memset(&g[n], 0, sizeof g[n]); g[n++].eval = v->eval; }
        if (v->status != JOURNAL_OK) g[k].out = 1;
        else { g[k].n++; g[k].sum += v->J; }
    }
    for (int k = 0; k < n; ++k) {
        g[k].mean = g[k].out ? INFINITY : g[k].sum / g[k].n;
        for (int i = 0; i < j->n_confirm; ++i)
            if (j->confirm[i].eval == g[k].eval && j->confirm[i].status == JOURNAL_OK)
                g[k].ss += (j->confirm[i].J - g[k].mean) * (j->confirm[i].J - g[k].mean);
    }
    return n;
}

/* The summary line a confirmed session prints, recomputed from journal j's V records: the
 * candidate of least mean, the nominal candidate (evaluation nominal_eval, 0 = the [sysid]
 * gain), the pooled sd, eta against the nominal mean, and hard_of(j, ref). Also *best_eval. */
static inline void confirmed_line(const journal *j, uint32_t nominal_eval, double ref, char *out,
                           size_t cap, uint32_t *best_eval) {
    vgroup g[16];
    int n = vgroups(j, g, 16), b = -1, dof = 0;
    double ss = 0, nominal = NAN;
    for (int k = 0; k < n; ++k) {
        if (g[k].eval == nominal_eval) nominal = g[k].mean;
        if (g[k].out) continue;
        if (b < 0 || g[k].mean < g[b].mean) b = k;
        if (g[k].n > 1) { ss += g[k].ss; dof += g[k].n - 1; }
    }
    assert_true(b >= 0);
    *best_eval = g[b].eval;
    double eta = isfinite(nominal) ? g[b].mean / nominal - 1 : (g[b].mean - ref) / ref;
    snprintf(out, cap, "best_cost=%.6g best_episodes=%d best_sd=%.6g nominal_cost=%.6g noise=%.6g "
             "eta=%.4f evaluations=%d hard=%d", g[b].mean, g[b].n,
             g[b].n > 1 ? sqrt(g[b].ss / (g[b].n - 1)) : NAN, nominal, dof ? sqrt(ss / dof) : NAN,
             eta, j->n_evals, hard_of(j, ref));
}

/* A monitor on a status URL (the daemon's status_url): on its own thread it decodes every tuner
 * status and hands it to on_status (n counts them). Static storage: the thread reads it. */
typedef struct status_monitor {
    pthread_t th;
    volatile int quit;
    link_t *lk;
    int n; /* statuses decoded */
    link_msg m;
    void (*on_status)(struct status_monitor *mo, const gtmsg_tuner_status_t *ts);
    void *user;
} status_monitor;

static inline void *status_monitor_main(void *arg) {
    status_monitor *mo = arg;
    while (!mo->quit) {
        if (link_recv(mo->lk, &mo->m, 20) != 1 || mo->m.type != FWI_MSG_TUNER_STATUS) continue;
        gtmsg_tuner_status_t ts;
        if (fwi_msg_decode(FWI_MSG_TUNER_STATUS, mo->m.payload, mo->m.len, &ts) != FWI_OK) continue;
        mo->n++;
        mo->on_status(mo, &ts);
    }
    return NULL;
}

static inline void status_monitor_start(status_monitor *mo, const char *status_url,
                                        void (*on_status)(status_monitor *, const gtmsg_tuner_status_t *),
                                        void *user) {
    memset(mo, 0, sizeof *mo);
    mo->on_status = on_status;
    mo->user = user;
    link_error le;
    char u[128];
    snprintf(u, sizeof u, "lcm://%s", status_url);
    mo->lk = link_open(u, LINK_ROLE_MONITOR, &le);
    if (!mo->lk) fail_msg("monitor link: %s", le.text);
    assert_int_equal(pthread_create(&mo->th, NULL, status_monitor_main, mo), 0);
}

static inline void status_monitor_stop(status_monitor *mo) {
    sleep_us(200000); /* the last statuses on their way */
    mo->quit = 1;
    pthread_join(mo->th, NULL);
    link_close(mo->lk);
}

#endif
