/* The in-process rig of the daemon tests (daemon_fixture.h, daemon_excite_test.c,
 * daemon_multi_test.c): the plant of daemon_plant.h behind firmware_iface's fwi_ctrl, one thread
 * per rig, on a link URL of the test's own (LCM loopback port, pty, CAN socketpair). Its knobs
 * inject the faults the tests need — lost acks or reports, a report gate, heartbeats unheard for
 * a while, silence after new gains, a stop request after some reports or excitation ticks, failed
 * homings, device fault bits while running — and
 * it counts what it received. Included once per test executable; rigs are static storage. */
#ifndef GT_TEST_DAEMON_RIG_H
#define GT_TEST_DAEMON_RIG_H

#include <pthread.h>
#include <signal.h>

#include "daemon_plant.h"
#include "fwi_ctrl.h"
#include "gaintune/gt_rng.h"
#include "link/link.h"

#define RIG_MAX_SEQS 1024

typedef struct rig_opts {
    int32_t rig_id;                 /* default 1 */
    uint64_t heartbeat_timeout_us;  /* default 300 ms */
    double dt;                      /* the controller's tick [s]; default 0 (fwi default) */
    double noise;                   /* process noise std (0: none, a repeated K gives the same J) */
    uint64_t noise_seed;
    long run_ns, idle_ns;           /* sleep per tick while running or exciting / otherwise */
    double u_max;                   /* input range ±u_max; default 50 */
    double k_abs_max;               /* the rig's gain bound; 0: fwi default */
} rig_opts;

static inline void rig_opts_default(rig_opts *o) {
    memset(o, 0, sizeof *o);
    o->rig_id = 1;
    o->heartbeat_timeout_us = 300000;
    o->idle_ns = 200000;
    o->u_max = 50;
}

typedef struct rig {
    pthread_t th;
    volatile int quit;
    rig_opts o;
    volatile long run_ns;           /* settable while it runs */
    link_t *lk;
    fwi_ctrl ctrl;
    gt_rng rng;
    double x[NX];
    /* faults */
    volatile int drop_reports;      /* never send reports */
    volatile int drop_acks;         /* never send acks */
    volatile int stop_after_reports; /* set *stop_flag after this many reports (0 = never) */
    volatile int stop_after_ticks;  /* set *stop_flag after this many excitation ticks */
    volatile sig_atomic_t *stop_flag;
    volatile int mute_experiment;   /* ignore heartbeats during this experiment ... */
    volatile int mute_after_ticks;  /* ... once it has run this many ticks, for 500 ms */
    uint64_t mute_until_us;
    volatile int freeze_on_gains;   /* on its next new gains: silent (no receive, no step) ... */
    volatile uint64_t frozen_until_us; /* ... until then */
    volatile uint64_t freeze_us;    /* how long (0: 1.5 s) */
    volatile int fail_homings;      /* the next N homings fail (the teleport hook refuses:
                                       report HOMING_FAILED, steps 0) */
    volatile int32_t fault_status;  /* FWI_STATUS_* bits passed while running or exciting */
    int n_homing_failures;          /* homings failed by fail_homings */
    /* 0: hold this report (a test's completion order); NULL = send every report */
    int (*report_gate)(struct rig *r, const gtmsg_report_t *rep);
    void (*on_gains)(struct rig *r, const gtmsg_gains_t *g); /* every gains message, or NULL */
    /* every homing of an episode (r->ctrl.g is its request): the plant starts at x0 times the
     * factor returned (its first tick is still computed from x0; from there on the noise-free
     * cost scales by about its square, and a large factor aborts the episode on the state
     * limit), or NULL */
    double (*x0_scale)(struct rig *r);
    /* what it received and sent */
    int n_gains_msgs;               /* gains messages received (re-sends included) */
    int64_t seqs[RIG_MAX_SEQS];     /* their sequences */
    int n_excite_msgs;              /* excite_t received (re-sends included) */
    int n_reports;
    long excite_ticks;
    volatile int final_mode;
    link_msg m;                     /* receive buffer */
} rig;

static int rig_send(void *user, uint8_t type, const uint8_t *p, size_t n) {
    rig *r = user;
    if (type == FWI_MSG_REPORT) {
        r->n_reports++;
        if (r->stop_after_reports && r->n_reports == r->stop_after_reports && r->stop_flag)
            *r->stop_flag = 1;
        if (r->drop_reports) return 0;
        gtmsg_report_t rep;
        if (r->report_gate && (fwi_msg_decode(type, p, n, &rep) != FWI_OK || !r->report_gate(r, &rep)))
            return 0;
    }
    if (type == FWI_MSG_ACK && r->drop_acks) return 0;
    return link_send(r->lk, type, p, n) == GT_OK ? 0 : 1;
}

static int rig_reset(void *user, const double *x0, int n) {
    rig *r = user;
    if (r->fail_homings > 0) {
        r->fail_homings--;
        r->n_homing_failures++;
        return 1;
    }
    memcpy(r->x, x0, sizeof(double) * (size_t)n);
    if (r->x0_scale) {
        double k = r->x0_scale(r);
        for (int i = 0; i < n; ++i) r->x[i] *= k;
    }
    return 0;
}

static int rig_saw_seq(const rig *r, int64_t seq) {
    for (int i = 0; i < r->n_gains_msgs && i < RIG_MAX_SEQS; ++i)
        if (r->seqs[i] == seq) return 1;
    return 0;
}

static void rig_on_gains(rig *r, const link_msg *m) {
    gtmsg_gains_t g;
    if (fwi_msg_decode(FWI_MSG_GAINS, m->payload, m->len, &g) != FWI_OK || g.rig_id != r->o.rig_id) return;
    if (r->on_gains) r->on_gains(r, &g);
    int seen = rig_saw_seq(r, g.seq);
    if (r->n_gains_msgs < RIG_MAX_SEQS) r->seqs[r->n_gains_msgs] = g.seq;
    r->n_gains_msgs++;
    if (!seen && r->freeze_on_gains) {
        r->freeze_on_gains = 0;
        r->frozen_until_us = mono_us() + (r->freeze_us ? r->freeze_us : 1500000);
    }
}

static void rig_take_messages(rig *r) {
    while (link_recv(r->lk, &r->m, 0) == 1) {
        if (r->m.type == FWI_MSG_GAINS) rig_on_gains(r, &r->m);
        if (r->m.type == FWI_MSG_EXCITE) r->n_excite_msgs++;
        if (r->m.type == FWI_MSG_HOST_HEARTBEAT && mono_us() < r->mute_until_us) continue;
        (void)fwi_ctrl_on_message(&r->ctrl, (uint8_t)r->m.type, r->m.payload, r->m.len, mono_us());
    }
}

static void *rig_main(void *arg) {
    rig *r = arg;
    while (!r->quit) {
        if (mono_us() < r->frozen_until_us) {
            sleep_us(5000);
            continue;
        }
        rig_take_messages(r);
        double u[NU];
        const int was = fwi_ctrl_mode(&r->ctrl);
        fwi_ctrl_raw raw;
        memset(&raw, 0, sizeof raw);
        if (was == FWI_MODE_RUNNING || was == FWI_MODE_EXCITING) raw.status = r->fault_status;
        int mode = fwi_ctrl_step_raw(&r->ctrl, r->x, &raw, mono_us(), u);
        if (mode == FWI_MODE_EXCITING) {
            r->excite_ticks++;
            if (r->ctrl.g.episode_id == r->mute_experiment && r->ctrl.steps == r->mute_after_ticks)
                r->mute_until_us = mono_us() + 500000;
            if (r->stop_after_ticks && r->excite_ticks == r->stop_after_ticks && r->stop_flag)
                *r->stop_flag = 1;
        }
        const int moving = mode == FWI_MODE_RUNNING || mode == FWI_MODE_EXCITING;
        if (moving) {
            double xn[NX];
            for (int i = 0; i < NX; ++i) {
                xn[i] = r->o.noise > 0 ? r->o.noise * gt_rng_normal(&r->rng) : 0;
                for (int k = 0; k < NX; ++k) xn[i] += PA[i * NX + k] * r->x[k];
                for (int k = 0; k < NU; ++k) xn[i] += PB[i * NU + k] * u[k];
            }
            memcpy(r->x, xn, sizeof xn);
        }
        long ns = moving ? r->run_ns : r->o.idle_ns;
        if (ns > 0) {
            struct timespec ts = {ns / 1000000000L, ns % 1000000000L};
            nanosleep(&ts, NULL);
        }
        r->final_mode = mode;
    }
    return NULL;
}

/* The rigs started and not yet stopped: a test that fails between rig_start_on and rig_stop
 * leaves its rig running, and rig_stop_all (the fixtures' teardown) stops it, so that it does not
 * answer the next test's daemon. */
#define RIG_LIVE_MAX 8
static rig *rig_live[RIG_LIVE_MAX];

/* Starts rig r on url (rig role) with options o (NULL: rig_opts_default). */
static void rig_start_on(rig *r, const char *url, const rig_opts *o) {
    memset(r, 0, sizeof *r);
    if (o) r->o = *o;
    else rig_opts_default(&r->o);
    r->run_ns = r->o.run_ns;
    link_error le;
    r->lk = link_open(url, LINK_ROLE_RIG, &le);
    if (!r->lk) fail_msg("rig link %s: %s", url, le.text);
    gt_rng_seed(&r->rng, r->o.noise_seed);
    fwi_ctrl_config c;
    fwi_ctrl_config_default(&c);
    c.rig_id = r->o.rig_id;
    if (r->o.dt > 0) c.dt = r->o.dt;
    c.n_x = NX;
    c.n_u = NU;
    memcpy(c.Q, TQ, sizeof TQ);
    memcpy(c.R, TR, sizeof TR);
    c.u_min[0] = -r->o.u_max;
    c.u_max[0] = r->o.u_max;
    if (r->o.k_abs_max > 0) c.k_abs_max = r->o.k_abs_max;
    for (int i = 0; i < NX; ++i) { c.x_min[i] = -20; c.x_max[i] = 20; }
    c.heartbeat_timeout_us = r->o.heartbeat_timeout_us;
    c.state_decimation = 0;
    c.status_period_us = 20000;
    fwi_ctrl_io io = {rig_send, rig_reset, r};
    assert_int_equal(fwi_ctrl_init(&r->ctrl, &c, &io, mono_us()), FWI_OK);
    assert_int_equal(pthread_create(&r->th, NULL, rig_main, r), 0);
    for (int i = 0; i < RIG_LIVE_MAX; ++i)
        if (!rig_live[i]) { rig_live[i] = r; break; }
}

static void rig_stop(rig *r) {
    r->quit = 1;
    pthread_join(r->th, NULL);
    link_close(r->lk);
    for (int i = 0; i < RIG_LIVE_MAX; ++i)
        if (rig_live[i] == r) rig_live[i] = NULL;
}

static inline void rig_stop_all(void) {
    for (int i = 0; i < RIG_LIVE_MAX; ++i)
        if (rig_live[i]) rig_stop(rig_live[i]);
}

#endif
