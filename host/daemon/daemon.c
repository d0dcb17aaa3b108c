#include "daemon.h"
#include "daemon_wire.h"

#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "fwi_proto.h"
#include "gaintune/gt_bo.h"
#include "gaintune/gt_kdomain.h"
#include "gaintune/gt_lqr.h"
#include "gaintune/gt_sysid.h"
#include "io/journal.h"
#include "link/link.h"
#include "io/plot.h"
#include "io/rig_log.h"
#include "tuner.h"

#define SAFE_CONFIRM_MS 1500   /* wait for the rig's SAFE after heartbeats stop */
#define NEW_SEQ_WAIT_MS 2000   /* BUSY / NO_HEARTBEAT: wait this long for IDLE, then a new seq */

enum { ST_IDLE = 0, ST_SYSID = 1, ST_DOMAIN = 2, ST_OPT = 3, ST_DONE = 4, ST_FAILED = 5 };
enum { P_GOT = 0, P_TIMEOUT, P_STOP, P_LINK };
enum { W_STATUS, W_ACK, W_REPORT, W_SAFE };

typedef struct sess {
    const config *c;
    const daemon_opts *o;
    FILE *out, *diag;
    link_t *lk;
    link_t *status_lk;         /* publishes the tuner status, or NULL */
    /* model */
    gt_sysid sid;
    gt_sysid_post post;
    rig_log_stats log_stats;
    tuner *tu;                 /* the method pipeline (host/tuner.h), shared with the studies */
    tuner_query q;             /* the pending evaluation */
    uint64_t fingerprint;
    /* session */
    journal j;
    int64_t hb_seq, next_hb_ms;
    int heartbeats_on;
    int64_t rig_last_seq;
    int rig_mode, have_status;
    int64_t cur_seq;
    int have_ack, have_report;
    gtmsg_ack_t ack;
    gtmsg_report_t report;
    long ignored_reports, ignored_acks;
    int64_t status_seq;
    int dda_events, n_rejected;
    double last_cost;
    long last_episode;         /* rig_log episode of the last transition (sysid) */
    long outside_window;       /* transitions left out by [sysid] state_window */
    int64_t done_seq;          /* the previous sequence and its answers */
    int done_have_ack, done_have_report;
    gtmsg_ack_t done_ack;
    gtmsg_report_t done_report;
    int64_t status_seq_seen;   /* last rig_status.seq, to spot two rigs with one id */
    int64_t last_regress_ms;
    int regressions;
    link_msg msg;
    daemon_wire wire;          /* signed session, report acks, rejected-input counters */
    char err[DAEMON_ERR_MAX];
} sess;

static int64_t now_ms(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static int fail(sess *s, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(s->err, sizeof s->err, fmt, ap);
    va_end(ap);
    return -1;
}

static int stop_requested(const sess *s) { return s->o->stop && *s->o->stop; }

static void clean_reason(char *dst, size_t cap, const char *src) {
    size_t n = 0;
    for (; *src && n + 1 < cap; ++src)
        dst[n++] = (*src == ' ' || *src == '\t' || *src == '=' || *src == '*') ? '-' : *src;
    dst[n] = 0;
    if (!n) snprintf(dst, cap, "unknown");
}

/* ---- wire ----------------------------------------------------------------------------------- */

static int send_msg(sess *s, int type, const void *m) {
    static uint8_t buf[FWI_PAYLOAD_MAX];
    int n = fwi_msg_encode(type, m, buf, sizeof buf);
    if (n < 0) return fail(s, "encode %s: %s", fwi_type_name(type), fwi_strerror(n));
    if (daemon_wire_outgoing(&s->wire, type, buf, (size_t)n, now_ms())) return 0; /* held */
    if (link_send(s->lk, type, buf, (size_t)n) != GT_OK)
        return fail(s, "%s", link_last_error(s->lk));
    return 0;
}

static int send_heartbeat(sess *s) {
    gtmsg_host_heartbeat_t hb;
    memset(&hb, 0, sizeof hb);
    hb.rig_id = (int32_t)s->c->rig_id;
    hb.seq = ++s->hb_seq;
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    hb.host_time_us = (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
    hb.report_ack_seq = s->wire.report_ack_seq;
    return send_msg(s, FWI_MSG_HOST_HEARTBEAT, &hb);
}

/* Receive until the wanted message arrives (or timeout/stop/link failure), keeping the
 * heartbeat going. Every rig_status updates what we know of the rig. */
static int pump(sess *s, int want, int timeout_ms) {
    int64_t deadline = now_ms() + timeout_ms;
    for (;;) {
        if (want != W_SAFE && stop_requested(s)) return P_STOP;
        int64_t t = now_ms();
        if (s->heartbeats_on && t >= s->next_hb_ms) {
            if (send_heartbeat(s)) return P_LINK;
            s->next_hb_ms = t + DAEMON_HEARTBEAT_MS;
        }
        if (t >= deadline) return P_TIMEOUT;
        int64_t until = deadline;
        if (s->heartbeats_on && s->next_hb_ms < until) until = s->next_hb_ms;
        int wait = (int)(until - t);
        if (wait > 50) wait = 50; /* re-check the stop flag often */
        int r = link_recv(s->lk, &s->msg, wait);
        if (r < 0) { fail(s, "%s", link_last_error(s->lk)); return P_LINK; }
        if (r == 0) continue;
        const int take =
            daemon_wire_incoming(&s->wire, s->msg.type, s->msg.payload, s->msg.len, now_ms());
        if (s->wire.heartbeat_now) { /* a signed session was just established */
            s->wire.heartbeat_now = 0;
            s->next_hb_ms = 0;
        }
        if (!take) continue; /* unsigned, forged, replayed, of another session, or the hello answer */
        int type = s->msg.type;
        if (type == FWI_MSG_RIG_STATUS) {
            gtmsg_rig_status_t st;
            if (fwi_msg_decode(type, s->msg.payload, s->msg.len, &st) != FWI_OK) continue;
            if (st.rig_id != (int32_t)s->c->rig_id) continue;
            /* Two rigs with one id on one network interleave their status counters: one rig
             * reboot goes back once, two rigs go back again and again. Never tune then. */
            if (s->have_status && st.seq < s->status_seq_seen) { /* equal = a duplicate */
                int64_t t = now_ms();
                if (t - s->last_regress_ms < 5000 && ++s->regressions >= 2) {
                    fail(s, "two rigs answer as rig %u on %s (their status counters interleave): "
                         "rig ids must be unique on a link; refusing to go on", s->c->rig_id,
                         s->c->link);
                    return P_LINK;
                }
                if (t - s->last_regress_ms >= 5000) s->regressions = 1;
                s->last_regress_ms = t;
            }
            s->status_seq_seen = st.seq;
            s->have_status = 1;
            s->rig_mode = st.mode;
            if (st.last_seq > s->rig_last_seq) s->rig_last_seq = st.last_seq;
            if (want == W_STATUS) return P_GOT;
            if (want == W_SAFE && st.mode == FWI_MODE_SAFE) return P_GOT;
        } else if (type == FWI_MSG_ACK) {
            gtmsg_ack_t a;
            if (fwi_msg_decode(type, s->msg.payload, s->msg.len, &a) != FWI_OK) continue;
            if (a.rig_id != (int32_t)s->c->rig_id) continue;
            if (a.seq > s->rig_last_seq) s->rig_last_seq = a.seq;
            if (a.seq == s->done_seq && s->done_seq && s->done_have_ack &&
                (a.tick != s->done_ack.tick || a.accepted != s->done_ack.accepted)) {
                fail(s, "two rigs answer as rig %u on %s (two different acks for gains seq %"
                     PRId64 "): rig ids must be unique on a link; refusing to go on",
                     s->c->rig_id, s->c->link, a.seq);
                return P_LINK;
            }
            if (a.seq != s->cur_seq || s->cur_seq == 0) { s->ignored_acks++; continue; }
            /* a re-sent ack is the rig's stored one (same tick); a different one is another rig */
            if (s->have_ack && (a.tick != s->ack.tick || a.accepted != s->ack.accepted)) {
                fail(s, "two rigs answer as rig %u on %s (two different acks for gains seq %"
                     PRId64 "): rig ids must be unique on a link; refusing to go on",
                     s->c->rig_id, s->c->link, a.seq);
                return P_LINK;
            }
            s->ack = a;
            s->have_ack = 1;
            if (want == W_ACK) return P_GOT;
        } else if (type == FWI_MSG_REPORT) {
            gtmsg_report_t rep;
            if (fwi_msg_decode(type, s->msg.payload, s->msg.len, &rep) != FWI_OK) continue;
            if (rep.rig_id != (int32_t)s->c->rig_id) continue;
            /* a late report of an older sequence (e.g. from before a crash) never counts */
            if (rep.seq == s->done_seq && s->done_seq && s->done_have_report &&
                (rep.tick_end != s->done_report.tick_end || rep.cost != s->done_report.cost)) {
                fail(s, "two rigs answer as rig %u on %s (two different reports for gains seq %"
                     PRId64 "): rig ids must be unique on a link; refusing to go on",
                     s->c->rig_id, s->c->link, rep.seq);
                return P_LINK;
            }
            if (rep.seq != s->cur_seq || s->cur_seq == 0) { s->ignored_reports++; continue; }
            if (s->have_report && (rep.tick_end != s->report.tick_end || rep.cost != s->report.cost)) {
                fail(s, "two rigs answer as rig %u on %s (two different reports for gains seq %"
                     PRId64 "): rig ids must be unique on a link; refusing to go on",
                     s->c->rig_id, s->c->link, rep.seq);
                return P_LINK;
            }
            if (!s->have_report) daemon_wire_report_first(&s->wire, &rep);
            s->report = rep;
            s->have_report = 1;
            if (want == W_REPORT || want == W_ACK) return P_GOT;
        }
    }
}

static int send_gains(sess *s, uint32_t eval, int64_t seq, const double *K) {
    gtmsg_gains_t g;
    memset(&g, 0, sizeof g);
    g.rig_id = (int32_t)s->c->rig_id;
    g.seq = seq;
    g.episode_id = eval;
    g.n_x = s->c->nx;
    g.n_u = s->c->nu;
    for (int i = 0; i < s->c->nu; ++i)
        for (int k = 0; k < s->c->nx; ++k) g.K[i][k] = K[i * s->c->nx + k];
    for (int k = 0; k < s->c->nx; ++k) g.x0[k] = s->c->x0[k];
    g.horizon = s->c->horizon;
    g.auth = 0;
    return send_msg(s, FWI_MSG_GAINS, &g);
}

/* ---- status and progress -------------------------------------------------------------------- */

static void publish_status(sess *s, int state) {
    if (!s->status_lk) return;
    static gtmsg_tuner_status_t ts;
    memset(&ts, 0, sizeof ts);
    ts.rig_id = (int32_t)s->c->rig_id;
    ts.seq = ++s->status_seq;
    ts.iteration = s->j.n_evals;
    ts.max_iterations = s->c->evaluations;
    ts.state = state;
    ts.last_cost = s->last_cost;
    int b = journal_best(&s->j);
    ts.best_cost = b >= 0 ? s->j.evals[b].cost : NAN;
    ts.j_nominal = isnan(s->c->lqr_cost) ? (s->j.n_evals ? s->j.evals[0].J : NAN) : s->c->lqr_cost;
    ts.eta = (b >= 0 && ts.j_nominal > 0) ? (ts.best_cost - ts.j_nominal) / ts.j_nominal : NAN;
    ts.n_x = s->c->nx;
    ts.n_u = s->c->nu;
    if (b >= 0)
        for (int i = 0; i < s->c->nu; ++i)
            for (int k = 0; k < s->c->nx; ++k) ts.best_K[i][k] = s->j.evals[b].K[i * s->c->nx + k];
    if (s->tu) {
        tuner_info ti;
        tuner_get_info(s->tu, &ti);
        ts.dim = ti.d;
        tuner_box(s->tu, ts.box_lo, ts.box_hi);
    }
    ts.dda_events = s->dda_events;
    ts.n_rejected = s->n_rejected;
    static uint8_t buf[FWI_PAYLOAD_MAX];
    int n = fwi_msg_encode(FWI_MSG_TUNER_STATUS, &ts, buf, sizeof buf);
    if (n > 0) {  /* monitoring only: a status that does not go out never stops the session */
        gt_status sent = link_send(s->status_lk, FWI_MSG_TUNER_STATUS, buf, (size_t)n);
        (void)sent;
    }
}

static double eta_ref(const sess *s) {
    if (!isnan(s->c->lqr_cost)) return s->c->lqr_cost;
    return s->j.n_evals && s->j.evals[0].status == JOURNAL_OK ? s->j.evals[0].J : NAN;
}

static void progress(sess *s, const journal_eval *e) {
    if (s->o->quiet) return;
    int b = journal_best(&s->j);
    double best = s->j.evals[b].cost, ref = eta_ref(s);
    fprintf(s->out, "eval %u/%d seq=%" PRIu32 " %s J=%.6g cost=%.6g best=%.6g eta=%+.4f "
            "p_unstable=%.3f reason=%s box_events=%d\n", e->eval, s->c->evaluations, e->seq,
            journal_status_name(e->status), e->J, e->cost, best, (best - ref) / ref,
            e->p_unstable, e->reason, s->dda_events);
    fflush(s->out);
}

/* ---- model, domain, optimiser ---------------------------------------------------------------- */

static int on_transition(void *user, long episode, const double *x, const double *u,
                         const double *xn) {
    sess *s = user;
    for (int i = 0; i < s->c->nx; ++i)
        if (fabs(x[i]) > s->c->state_window[i] || fabs(xn[i]) > s->c->state_window[i]) {
            s->outside_window++;
            return 0;
        }
    if (episode != s->last_episode && s->last_episode >= 0) gt_sysid_end_episode(&s->sid);
    s->last_episode = episode;
    return gt_sysid_add_transition(&s->sid, x, u, xn) != GT_OK;
}

static uint64_t fnv(uint64_t h, const void *p, size_t n) {
    const unsigned char *b = p;
    for (size_t i = 0; i < n; ++i) { h ^= b[i]; h *= 1099511628211ULL; }
    return h;
}

static int identify(sess *s) {
    const config *c = s->c;
    if (access(c->sysid_log, R_OK) != 0)
        return fail(s, "%s: no system-ID log (%s); record one first: `gaintune-sim --system "
                    "furuta --record %s` for the simulated rig, or `gaintune record --link URL "
                    "--out %s` while a rig runs its random-input experiment", c->sysid_log,
                    strerror(errno), c->sysid_log, c->sysid_log);
    if (gt_sysid_init(&s->sid, c->nx, c->nu, NULL) != GT_OK)
        return fail(s, "sysid init: %s", s->sid.message);
    char e[RIG_LOG_ERR_MAX];
    if (rig_log_read(c->sysid_log, (int)c->rig_id, c->nx, c->nu, on_transition, s, &s->log_stats,
                     e, sizeof e))
        return fail(s, "%s%s%s", e, s->sid.message[0] ? ": " : "", s->sid.message);
    gt_sysid_end_episode(&s->sid);
    gt_status r = gt_sysid_posterior(&s->sid, &s->post);
    if (r != GT_OK)
        return fail(s, "%s: identification failed: %s (%s)", c->sysid_log, gt_strerror(r),
                    s->post.message);
    return 0;
}

/* The config's [tuner]/[precheck] keys as host/tuner settings (the studies' pipeline). */
static void tuner_settings_of_config(const config *c, tuner_settings *ts) {
    static const tuner_method method_of[CONFIG_METHOD_COUNT] = {
        [CONFIG_METHOD_K_PCA_DDA] = TUNER_K_PCA_DDA, [CONFIG_METHOD_K_PCA] = TUNER_K_PCA,
        [CONFIG_METHOD_K_IND_DDA] = TUNER_K_INDEP_DDA, [CONFIG_METHOD_K_IND] = TUNER_K_INDEP,
        [CONFIG_METHOD_VANILLA] = TUNER_VANILLA, [CONFIG_METHOD_VD] = TUNER_VD,
        [CONFIG_METHOD_UBQ] = TUNER_UBQ, [CONFIG_METHOD_REMBO] = TUNER_REMBO,
        [CONFIG_METHOD_AB] = TUNER_AB, [CONFIG_METHOD_QR] = TUNER_QR};
    tuner_settings_default(ts);
    ts->method = method_of[c->method];
    ts->beta = c->beta;
    ts->scale = c->domain_scale_literal ? GT_KDOMAIN_SCALE_EIGENVALUE : GT_KDOMAIN_SCALE_STD;
    ts->model_samples = c->model_samples;
    if (c->gamma > 0) ts->dda_gamma = c->gamma;
    ts->vd_every = c->vd_every;
    ts->rembo_dim = c->rembo_dim;
    ts->k_abs_max = c->k_abs_max;
    ts->precheck = c->precheck ? 1 : 0;
    ts->precheck_threshold = c->precheck_threshold;
    ts->precheck_samples = c->precheck_samples;
    ts->penalty = isnan(c->penalty) ? 0 : c->penalty; /* 0 = the initial policy's cost */
    /* Every aborted episode costs the penalty: the journal keeps (J, cost), not the abort state,
     * and resume must tell the tuner exactly what the live session told it. */
    ts->abort_cost = TUNER_ABORT_PENALTY;
    ts->seed = c->seed;
}

static int setup_tuner(sess *s) {
    const config *c = s->c;
    tuner_settings ts;
    tuner_settings_of_config(c, &ts);
    gt_status st;
    char e[TUNER_MESSAGE_CAP + 64];
    s->tu = tuner_create(&ts, &s->post, c->Q, c->R, &st, e, sizeof e);
    if (!s->tu) return fail(s, "%s: method %s: %s", c->path, config_method_name(c->method), e);
    tuner_info ti;
    tuner_get_info(s->tu, &ti);
    if (ti.param_dim > JOURNAL_THETA_MAX)
        return fail(s, "method %s needs %d parameters, more than the journal holds (%d)",
                    config_method_name(c->method), ti.param_dim, JOURNAL_THETA_MAX);
    int D = c->nx * c->nu;
    double K0[GT_MAX_NX * GT_MAX_NU], A[GT_MAX_NX * GT_MAX_NX], B[GT_MAX_NX * GT_MAX_NU];
    double lo[GT_MAX_DIM], hi[GT_MAX_DIM];
    tuner_k_map(s->tu, K0);
    tuner_box(s->tu, lo, hi);
    /* The journal's fingerprint covers what the model made of the log: K_MAP, the domain boxes
     * and the initial search box, so a changed log file is refused, not mixed in. */
    uint64_t h = fnv(s->fingerprint, K0, sizeof(double) * (size_t)D);
    h = fnv(h, lo, sizeof(double) * (size_t)ti.d);
    h = fnv(h, hi, sizeof(double) * (size_t)ti.d);
    const gt_kdomain *kd = tuner_kdomain(s->tu);
    for (int k = 0; kd && k < 2; ++k) {
        const gt_kdomain_box *b = gt_kdomain_get(kd, k ? GT_KDOMAIN_INDEP : GT_KDOMAIN_PCA);
        h = fnv(h, b->center, sizeof(double) * (size_t)D);
        h = fnv(h, b->T, sizeof(double) * (size_t)(D * b->d));
        h = fnv(h, b->half, sizeof(double) * (size_t)b->d);
    }
    s->fingerprint = h;
    if (!s->o->quiet) {
        gt_sysid_map(&s->post, A, B);
        fprintf(s->out, "sysid: %ld transitions in %ld episodes from %s (%ld events, %ld skipped; "
                "%ld transitions outside the state window); MAP LQR rho=%.4f K=[",
                s->log_stats.transitions - s->outside_window, s->log_stats.episodes, c->sysid_log,
                s->log_stats.events, s->log_stats.events - s->log_stats.used, s->outside_window,
                gt_closed_loop_radius(c->nx, c->nu, A, B, K0));
        for (int i = 0; i < D; ++i)
            fprintf(s->out, "%s%.6g", i ? (i % c->nx ? ", " : "; ") : "", K0[i]);
        fprintf(s->out, "]\n");
        if (kd)
            fprintf(s->out, "domain: %s, %d search dimensions for %d gains, %d/%d model samples "
                    "accepted, log10 volume %.3f\n", tuner_method_name(ti.method), ti.d, D,
                    ti.kd_accepted, ti.kd_drawn, ti.log10_volume);
        else
            fprintf(s->out, "domain: %s box over %d parameters around the MAP LQR\n",
                    tuner_method_name(ti.method), ti.d);
    }
    return 0;
}

/* What the journal calls a verdict of the tuner (status and a blank-free reason). */
static void journal_verdict(const sess *s, const tuner_query *q, journal_eval *e) {
    switch (q->verdict) {
    case TUNER_RUN: return;
    case TUNER_REJECT_PRECHECK:
        e->status = JOURNAL_REJECTED_PRECHECK;
        snprintf(e->reason, sizeof e->reason, "predicted-unstable");
        return;
    case TUNER_REJECT_INFEASIBLE: {
        const char *r = strchr(q->reason, ':'); /* "dlqr of theta: <lqr reason>" */
        char t[48];
        clean_reason(t, sizeof t, r ? r + 2 : q->reason);
        e->status = JOURNAL_REJECTED_INVALID;
        snprintf(e->reason, sizeof e->reason, "dlqr-%s", t);
        return;
    }
    case TUNER_REJECT_INVALID: {
        int D = s->c->nx * s->c->nu, nonfinite = 0, above = 0;
        for (int i = 0; i < D; ++i) {
            nonfinite |= !isfinite(q->K[i]);
            above |= fabs(q->K[i]) > s->c->k_abs_max;
        }
        e->status = JOURNAL_REJECTED_INVALID;
        snprintf(e->reason, sizeof e->reason, "%s", !strncmp(q->reason, "z[", 2) ? "z-outside-domain"
                 : nonfinite ? "K-not-finite" : above ? "K-above-k_abs_max" : "invalid");
        return;
    }
    }
}

/* Tells the tuner a journaled outcome: the same call live and on resume, so a resumed session
 * reproduces the uninterrupted one bit for bit. Rejected verdicts ignore J and steps; a run
 * that did not complete (aborted, refused by the rig) is told as aborted: the penalty. */
static gt_status tell_journaled(sess *s, const tuner_query *q, const journal_eval *e) {
    int H = s->c->horizon;
    if (e->status == JOURNAL_OK) return tuner_tell(s->tu, q, e->J, H, H, NULL);
    return tuner_tell(s->tu, q, 0.0, 0, H, NULL);
}

/* The penalty the tuner tells for rejected/aborted evaluations now (NAN before it is known). */
static double penalty_now(const sess *s) {
    if (!isnan(s->c->penalty)) return s->c->penalty;
    tuner_info ti;
    tuner_get_info(s->tu, &ti);
    return ti.penalty;
}

static int journal_events(sess *s, int replaying, int *skip) {
    gt_bo_event ev;
    while (tuner_next_event(s->tu, &ev)) {
        s->dda_events++;
        if (replaying && *skip > 0) { --*skip; continue; }
        journal_domain d;
        memset(&d, 0, sizeof d);
        d.eval = (uint32_t)ev.iteration;
        snprintf(d.kind, sizeof d.kind, "%s", ev.kind == GT_BO_EVENT_VD ? "vd" : "dda");
        d.dim = ev.dim;
        memcpy(d.lo, ev.lo_new, sizeof(double) * (size_t)ev.dim);
        memcpy(d.hi, ev.hi_new, sizeof(double) * (size_t)ev.dim);
        char e[JOURNAL_ERR_MAX];
        if (journal_append_domain(&s->j, &d, e, sizeof e)) return fail(s, "%s", e);
    }
    return 0;
}

/* The verdict a journaled status implies (for the replay check). */
static int status_matches(tuner_verdict v, journal_status st) {
    if (v == TUNER_RUN) return st == JOURNAL_OK || st == JOURNAL_ABORTED || st == JOURNAL_REJECTED_RIG;
    if (v == TUNER_REJECT_PRECHECK) return st == JOURNAL_REJECTED_PRECHECK;
    return st == JOURNAL_REJECTED_INVALID;
}

/* Open (or resume) the journal and replay it, in order, through the fresh tuner. */
static int open_journal(sess *s) {
    journal_header h;
    memset(&h, 0, sizeof h);
    h.fingerprint = s->fingerprint;
    h.nx = s->c->nx;
    h.nu = s->c->nu;
    tuner_info ti;
    tuner_get_info(s->tu, &ti);
    h.dim = ti.d;
    snprintf(h.method, sizeof h.method, "%s", config_method_name(s->c->method));
    char e[JOURNAL_ERR_MAX];
    if (journal_open(&s->j, s->c->journal, &h, e, sizeof e)) return fail(s, "%s", e);
    if (s->j.dropped_bytes && !s->o->quiet)
        fprintf(s->diag, "journal: dropped a torn last record (%ld bytes) left by a crash\n",
                s->j.dropped_bytes);
    int journaled_events = 0, has_init = 0;
    for (int i = 0; i < s->j.n_domain; ++i) {
        if (!strcmp(s->j.domain[i].kind, "init")) has_init = 1;
        else journaled_events++;
    }
    if (!has_init) {
        journal_domain d;
        memset(&d, 0, sizeof d);
        snprintf(d.kind, sizeof d.kind, "init");
        d.dim = h.dim;
        tuner_box(s->tu, d.lo, d.hi);
        if (journal_append_domain(&s->j, &d, e, sizeof e)) return fail(s, "%s", e);
    }
    for (int i = 0; i < s->j.n_evals; ++i) {
        const journal_eval *ev = &s->j.evals[i];
        tuner_query *q = &s->q;
        gt_status r = tuner_ask(s->tu, q);
        if (r != GT_OK)
            return fail(s, "%s: replaying evaluation %u: %s (%s)", s->c->journal, ev->eval,
                        gt_strerror(r), tuner_message(s->tu));
        if (ev->dim != q->d || memcmp(ev->z, q->z, sizeof(double) * (size_t)q->d) ||
            !status_matches(q->verdict, ev->status))
            return fail(s, "%s: evaluation %u does not match what the tuner asks on replay (z or "
                        "verdict %s differs): the journal was written by another pipeline; move "
                        "it away to start afresh", s->c->journal, ev->eval,
                        tuner_verdict_name(q->verdict));
        if ((r = tell_journaled(s, q, ev)) != GT_OK)
            return fail(s, "%s: replaying evaluation %u: %s (%s)", s->c->journal, ev->eval,
                        gt_strerror(r), tuner_message(s->tu));
        if (ev->status != JOURNAL_OK) s->n_rejected++;
        if (journal_events(s, 1, &journaled_events)) return -1;
    }
    if (s->j.n_evals) {
        s->last_cost = s->j.evals[s->j.n_evals - 1].cost;
        if (!s->o->quiet)
            fprintf(s->out, "journal: resumed %s: %d evaluations replayed%s\n", s->c->journal,
                    s->j.n_evals, s->j.pending ? ", one episode in flight is re-requested with a "
                                                 "new sequence" : "");
    }
    return 0;
}

/* ---- one episode on the rig ------------------------------------------------------------------ */

enum { EP_DONE = 0, EP_REJECTED, EP_STOP, EP_FAIL, EP_CRASH };

static int crash_here(const sess *s, daemon_crash_point p, uint32_t eval) {
    return s->o->crash_point == p && (uint32_t)s->o->crash_eval == eval;
}

static int run_episode(sess *s, uint32_t eval, const double *z, const double *K,
                       journal_eval *e) {
    const config *c = s->c;
    char je[JOURNAL_ERR_MAX];
    int new_seqs = 0;
new_seq:;
    int64_t seq = (int64_t)s->j.last_seq > s->rig_last_seq ? (int64_t)s->j.last_seq : s->rig_last_seq;
    seq += 1;
    if (seq > UINT32_MAX) { fail(s, "sequence numbers exhausted"); return EP_FAIL; }
    if (journal_append_intent(&s->j, (uint32_t)seq, z, s->q.d, je, sizeof je)) {
        fail(s, "%s", je);
        return EP_FAIL;
    }
    if (crash_here(s, DAEMON_CRASH_AFTER_INTENT, eval)) return EP_CRASH;
    if (s->cur_seq) { /* remember the last answers: a different late one means two rigs */
        s->done_seq = s->cur_seq;
        s->done_have_ack = s->have_ack;
        s->done_ack = s->ack;
        s->done_have_report = s->have_report;
        s->done_report = s->report;
    }
    s->cur_seq = seq;
    s->have_ack = s->have_report = 0;
    int sends = 0;
    for (;;) { /* until acked */
        if (send_gains(s, eval, seq, K)) return EP_FAIL;
        ++sends;
        if (crash_here(s, DAEMON_CRASH_AFTER_SEND, eval)) return EP_CRASH;
        int r = pump(s, W_ACK, c->ack_timeout_ms);
        if (r == P_STOP) return EP_STOP;
        if (r == P_LINK) return EP_FAIL;
        if (r == P_GOT) break;
        if (sends > c->retries) {
            fail(s, "rig %u did not acknowledge gains seq %" PRId64 " (evaluation %u) after %d "
                 "sends %d ms apart: stopping", c->rig_id, seq, eval, sends, c->ack_timeout_ms);
            return EP_FAIL;
        }
        fprintf(s->diag, "no ack for seq %" PRId64 " within %d ms: re-sending the same sequence\n",
                seq, c->ack_timeout_ms);
    }
    if (!s->have_report && s->have_ack && !s->ack.accepted) {
        int why = s->ack.reason;
        if ((why == FWI_REASON_BUSY || why == FWI_REASON_NO_HEARTBEAT ||
             why == FWI_REASON_STALE_SEQ) && new_seqs < c->retries) {
            /* a transient refusal burns this sequence: wait for IDLE, then ask with a new one */
            ++new_seqs;
            fprintf(s->diag, "rig refused seq %" PRId64 " (%s): waiting for IDLE, then a new "
                    "sequence\n", seq, fwi_reason_str(why));
            int64_t until = now_ms() + NEW_SEQ_WAIT_MS;
            while (now_ms() < until) {
                int r = pump(s, W_STATUS, (int)(until - now_ms()));
                if (r == P_STOP) return EP_STOP;
                if (r == P_LINK) return EP_FAIL;
                if (r == P_GOT && s->rig_mode == FWI_MODE_IDLE) break;
            }
            goto new_seq;
        }
        e->seq = (uint32_t)seq;
        e->status = JOURNAL_REJECTED_RIG;
        clean_reason(e->reason, sizeof e->reason, fwi_reason_str(why));
        return EP_REJECTED;
    }
    int resends = 0;
    while (!s->have_report) {
        int r = pump(s, W_REPORT, c->report_timeout_ms);
        if (r == P_STOP) return EP_STOP;
        if (r == P_LINK) return EP_FAIL;
        if (r == P_GOT) break;
        if (resends >= c->retries) {
            fail(s, "no episode report for gains seq %" PRId64 " (evaluation %u) within %d ms "
                 "after %d re-sends: stopping", seq, eval, c->report_timeout_ms, resends);
            return EP_FAIL;
        }
        ++resends;
        fprintf(s->diag, "no report for seq %" PRId64 " within %d ms: re-sending the same "
                "sequence (the rig answers a duplicate with its stored report)\n", seq,
                c->report_timeout_ms);
        if (send_gains(s, eval, seq, K)) return EP_FAIL;
    }
    if (crash_here(s, DAEMON_CRASH_AFTER_REPORT, eval)) return EP_CRASH;
    e->seq = (uint32_t)seq;
    if (s->report.abort_reason == FWI_REASON_NONE && isfinite(s->report.cost) && s->report.cost > 0) {
        e->status = JOURNAL_OK;
        e->J = s->report.cost;
        snprintf(e->reason, sizeof e->reason, "none");
    } else {
        e->status = JOURNAL_ABORTED;
        e->J = s->report.cost;
        if (s->report.abort_reason == FWI_REASON_NONE)
            snprintf(e->reason, sizeof e->reason, "cost-not-positive-finite");
        else
            clean_reason(e->reason, sizeof e->reason, fwi_reason_str(s->report.abort_reason));
    }
    return EP_DONE;
}

/* ---- the session ----------------------------------------------------------------------------- */

static void go_safe(sess *s) {
    /* Stopping the heartbeat is what puts the rig in SAFE (its watchdog aborts any episode). */
    s->heartbeats_on = 0;
    if (!s->lk) return;
    int r = (s->have_status && s->rig_mode == FWI_MODE_SAFE) ? P_GOT : pump(s, W_SAFE, SAFE_CONFIRM_MS);
    fprintf(s->diag, "rig %u: heartbeats stopped; SAFE mode %s\n", s->c->rig_id,
            r == P_GOT ? "confirmed by its status" : "not confirmed (no status within 1.5 s)");
}

static int write_best_k(sess *s, const journal_eval *b) {
    const char *p = s->c->best_k;
    if (!p[0]) return 0;
    char tmp[CONFIG_STR_MAX + 8];
    snprintf(tmp, sizeof tmp, "%s.tmp", p);
    FILE *f = fopen(tmp, "w");
    if (!f) return fail(s, "%s: %s", tmp, strerror(errno));
    for (int i = 0; i < s->c->nu; ++i)
        for (int k = 0; k < s->c->nx; ++k)
            fprintf(f, "%.17g%s", b->K[i * s->c->nx + k], k + 1 < s->c->nx ? "," : "\n");
    if (fflush(f) || fsync(fileno(f)) || fclose(f) || rename(tmp, p))
        return fail(s, "%s: %s", p, strerror(errno));
    return 0;
}

static daemon_result finish(sess *s) {
    char e[JOURNAL_ERR_MAX];
    if (!s->j.ended && journal_append_end(&s->j, "done", e, sizeof e)) {
        fail(s, "%s", e);
        return DAEMON_FAILED;
    }
    int b = journal_best(&s->j);
    const journal_eval *be = &s->j.evals[b];
    double ref = eta_ref(s);
    publish_status(s, ST_DONE);
    if (write_best_k(s, be)) return DAEMON_FAILED;
    if (s->c->plot[0]) {
        char pe[600];
        if (plot_journal(s->c->journal, s->c->plot, "gaintuned", pe, sizeof pe))
            fprintf(s->diag, "warning: %s (the session itself is complete)\n", pe);
    }
    int rejected = 0, aborted = 0;
    for (int i = 0; i < s->j.n_evals; ++i) {
        rejected += s->j.evals[i].status == JOURNAL_REJECTED_PRECHECK;
        aborted += s->j.evals[i].status == JOURNAL_ABORTED;
    }
    fprintf(s->out, "summary: best evaluation %u (J=%.6g, status %s); %d rejected by the "
            "pre-check, %d aborted; eta relative to %s%s%s%s\n", be->eval, be->cost,
            journal_status_name(be->status), rejected, aborted,
            isnan(s->c->lqr_cost) ? "the initial (MAP LQR) policy's cost" : "[task] lqr_cost",
            s->c->best_k[0] ? "; best K in " : "", s->c->best_k,
            s->c->plot[0] ? "" : "");
    fprintf(s->out, "best_cost=%.6g eta=%.4f evaluations=%d\n", be->cost, (be->cost - ref) / ref,
            s->j.n_evals);
    fflush(s->out);
    return DAEMON_DONE;
}

static daemon_result session(sess *s) {
    const config *c = s->c;
    s->fingerprint = config_fingerprint(c, NULL, 0);
    publish_status(s, ST_SYSID);
    if (identify(s)) return DAEMON_FAILED;
    publish_status(s, ST_DOMAIN);
    if (setup_tuner(s)) return DAEMON_FAILED;
    if (open_journal(s)) return DAEMON_FAILED;
    if (s->j.n_evals >= c->evaluations) return finish(s);

    link_settings ls;
    link_settings_default(&ls);
    ls.role = LINK_ROLE_HOST;
    if (c->status_url[0]) ls.republish_url = c->status_url;  /* LCM links ignore it */
    link_error le;
    s->lk = link_open_with(c->link, &ls, &le);
    if (!s->lk) { fail(s, "%s", le.text); return DAEMON_FAILED; }
    s->heartbeats_on = 1;
    s->next_hb_ms = 0;
    /* The rig must be alive, and its last answered sequence known, before anything is sent. */
    int r = pump(s, W_STATUS, c->report_timeout_ms);
    if (r == P_STOP) { go_safe(s); return DAEMON_STOPPED; }
    if (r == P_LINK) return DAEMON_FAILED;
    if (r == P_TIMEOUT) {
        char hint[200];
        fail(s, "rig %u silent: no rig_status on %s within %d ms%s", c->rig_id, c->link,
             c->report_timeout_ms, daemon_wire_hint(&s->wire, hint, sizeof hint));
        return DAEMON_FAILED;
    }
    publish_status(s, ST_OPT);
    while (s->j.n_evals < c->evaluations) {
        if (stop_requested(s)) { go_safe(s); return DAEMON_STOPPED; }
        uint32_t eval = (uint32_t)s->j.n_evals + 1;
        tuner_query *q = &s->q;
        if (tuner_ask(s->tu, q) != GT_OK) {
            fail(s, "optimiser: %s", tuner_message(s->tu));
            go_safe(s);
            return DAEMON_FAILED;
        }
        if (s->j.pending && memcmp(s->j.pending_z, q->z, sizeof(double) * (size_t)q->d)) {
            fail(s, "%s: the episode in flight (intent seq %" PRIu32 ") is not the evaluation the "
                 "tuner asks on replay: the journal was written by another pipeline",
                 s->c->journal, s->j.pending_seq);
            go_safe(s);
            return DAEMON_FAILED;
        }
        static journal_eval e;
        memset(&e, 0, sizeof e);
        e.eval = eval;
        e.dim = q->d;
        memcpy(e.z, q->z, sizeof(double) * (size_t)q->d);
        e.ntheta = q->param_dim;
        memcpy(e.theta, q->theta, sizeof(double) * (size_t)q->param_dim);
        e.nx = c->nx;
        e.nu = c->nu;
        memcpy(e.K, q->K, sizeof(double) * (size_t)(c->nx * c->nu));
        e.J = NAN;
        e.p_unstable = q->unstable_fraction;
        journal_verdict(s, q, &e);
        if (q->verdict == TUNER_RUN) {
            int ep = run_episode(s, eval, e.z, e.K, &e);
            if (ep == EP_CRASH) return DAEMON_STOPPED;
            if (ep == EP_STOP) { go_safe(s); return DAEMON_STOPPED; }
            if (ep == EP_FAIL) { publish_status(s, ST_FAILED); go_safe(s); return DAEMON_FAILED; }
        }
        if (e.status == JOURNAL_OK) {
            e.cost = e.J;
        } else {
            double pen = eval == 1 ? s->c->penalty : penalty_now(s);
            if (isnan(pen)) {
                fail(s, "the initial policy (MAP LQR) was %s (%s), so the default penalty (its "
                     "cost) is undefined: set [tuner] penalty, or record more system-ID data",
                     journal_status_name(e.status), e.reason);
                go_safe(s);
                return DAEMON_FAILED;
            }
            e.cost = pen;
            s->n_rejected++;
        }
        char je[JOURNAL_ERR_MAX];
        if (journal_append_eval(&s->j, &e, je, sizeof je)) {
            fail(s, "%s", je);
            go_safe(s);
            return DAEMON_FAILED;
        }
        if (crash_here(s, DAEMON_CRASH_AFTER_EVAL, eval)) return DAEMON_STOPPED;
        gt_status st = tell_journaled(s, q, &e);
        if (st != GT_OK) {
            fail(s, "optimiser refused evaluation %u: %s (%s)", eval, gt_strerror(st),
                 tuner_message(s->tu));
            go_safe(s);
            return DAEMON_FAILED;
        }
        int none = 0;
        if (journal_events(s, 0, &none)) { go_safe(s); return DAEMON_FAILED; }
        s->last_cost = e.cost;
        progress(s, &e);
        publish_status(s, ST_OPT);
    }
    daemon_result res = finish(s);
    go_safe(s);
    return res;
}

daemon_result daemon_run(const daemon_opts *o, char *err, size_t errcap) {
    static sess s; /* large (journal, domain): one session per process */
    memset(&s, 0, sizeof s);
    s.c = o->cfg;
    s.o = o;
    s.out = o->out ? o->out : stdout;
    s.diag = o->diag ? o->diag : s.out;
    s.last_cost = NAN;
    s.j.fd = -1;
    s.last_episode = -1;
    if (daemon_wire_init(&s.wire, s.c, s.diag, err, errcap)) return DAEMON_FAILED;
    if (s.c->status_url[0]) {
        link_settings ss;
        link_settings_default(&ss);
        ss.role = LINK_ROLE_PUBLISH;
        ss.lcm_channel[FWI_MSG_TUNER_STATUS] = s.c->status_channel;
        link_error le;
        s.status_lk = link_open_with(s.c->status_url, &ss, &le);
        if (!s.status_lk) {
            snprintf(err, errcap, "%s: [output] status_url '%s': %s", s.c->path, s.c->status_url, le.text);
            return DAEMON_FAILED;
        }
    }
    daemon_result r = session(&s);
    if (r == DAEMON_FAILED) {
        publish_status(&s, ST_FAILED);
        snprintf(err, errcap, "%s", s.err);
    }
    if (s.lk) daemon_wire_summary(&s.wire, s.diag);
    journal_close(&s.j);
    if (s.lk) link_close(s.lk);
    tuner_destroy(s.tu);
    link_close(s.status_lk);
    return r;
}
