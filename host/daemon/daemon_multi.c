/* gaintuned with several rigs on one link ([rig] rig_ids; daemon_internal.h): every idle rig is
 * given the next evaluation (gt_tuner_ask_more: the BO fantasises the ones in flight), outcomes
 * are told and journaled in the order they arrive, a rig that stops answering is taken out (its
 * evaluation re-queued to the next idle rig) and rejoins when it is heard again. Heartbeats,
 * sequences, acks, reports and re-sends work per rig as for one rig (daemon_rig.c); resume
 * replays the journal's asks and tells in their order (daemon_replay.c's checks) and re-queues
 * every evaluation that was in flight. Reports are acknowledged per rig (heartbeat report_ack_seq);
 * signed sessions ([rig] key_file) are for one rig and refused here. */
#include <inttypes.h>
#include <math.h>
#include <string.h>

#include "daemon_internal.h"

enum { R_DOWN = 0, R_IDLE, R_ACK, R_REPORT }; /* DOWN: never heard, or taken out */

typedef struct mrig {
    uint32_t id;
    int state, out, heard, joined; /* out: taken out (no heartbeats: its watchdog goes SAFE) */
    int64_t last_heard_ms, hb_seq, rig_last_seq, status_seq, last_regress_ms;
    int regressions, mode, sends;
    int64_t seq, deadline_ms;   /* the sequence in flight and when to act on silence */
    gt_tuner_query q;           /* its evaluation */
    journal_eval e;
    int64_t done_seq;           /* its last answered sequence and that report's cost */
    double done_cost;
    int have_ack, ack_accepted; /* the ack of the sequence in flight (a different one: two rigs) */
    int64_t ack_tick;
    int64_t report_ack_seq;     /* highest report seq heard from it: the rig stops repeating it */
} mrig;

static struct {
    mrig r[GT_MAX_PENDING];
    int n;
    gt_tuner_query queue[GT_MAX_PENDING]; /* asked, to be (re-)sent to the next idle rig */
    int nq;
    int64_t next_hb_ms;
    int first_untold;           /* evaluation 1 is asked and not told: nothing else is asked */
    int stopping;               /* heartbeats off for good: every rig goes SAFE */
} M;

static int silent_ms(const sess *s) {
    int t = s->c->ack_timeout_ms * (s->c->retries + 1);
    return t > 1000 ? t : 1000;
}

/* ---- wire ------------------------------------------------------------------------------------ */

static int send_to(sess *s, int type, const void *m) {
    static uint8_t buf[FWI_PAYLOAD_MAX];
    int n = fwi_msg_encode(type, m, buf, sizeof buf);
    if (n < 0) return fail(s, "encode %s: %s", fwi_type_name(type), fwi_strerror(n));
    if (link_send(s->lk, type, buf, (size_t)n) != GT_OK) return fail(s, "%s", link_last_error(s->lk));
    return 0;
}

static int heartbeat(sess *s, mrig *r) {
    gtmsg_host_heartbeat_t hb;
    memset(&hb, 0, sizeof hb);
    hb.rig_id = (int32_t)r->id;
    hb.seq = ++r->hb_seq;
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    hb.host_time_us = (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
    hb.report_ack_seq = r->report_ack_seq;
    return send_to(s, FWI_MSG_HOST_HEARTBEAT, &hb);
}

static int send_gains_to(sess *s, mrig *r) {
    const config *c = s->c;
    gtmsg_gains_t g;
    memset(&g, 0, sizeof g);
    g.rig_id = (int32_t)r->id;
    g.seq = r->seq;
    g.episode_id = (int64_t)r->q.index + 1;
    g.n_x = c->nx;
    g.n_u = c->nu;
    for (int i = 0; i < c->nu; ++i)
        for (int k = 0; k < c->nx; ++k) g.K[i][k] = r->q.K[i * c->nx + k];
    for (int k = 0; k < c->nx; ++k) g.x0[k] = c->x0[k];
    g.horizon = c->horizon;
    r->sends++;
    return send_to(s, FWI_MSG_GAINS, &g);
}

/* ---- evaluations --------------------------------------------------------------------------- */

static void queue_front(gt_tuner_query *q) {
    memmove(&M.queue[1], &M.queue[0], sizeof M.queue[0] * (size_t)M.nq);
    M.queue[0] = *q;
    M.nq++;
}

/* The journal record of a query before its outcome (as daemon.c's eval_of_query). */
static void record_of(const sess *s, const gt_tuner_query *q, uint32_t rig, journal_eval *e) {
    memset(e, 0, sizeof *e);
    e->eval = (uint32_t)q->index + 1;
    e->rig = rig;
    e->dim = q->d;
    memcpy(e->z, q->z, sizeof(double) * (size_t)q->d);
    e->ntheta = q->param_dim;
    memcpy(e->theta, q->theta, sizeof(double) * (size_t)q->param_dim);
    e->nx = s->c->nx;
    e->nu = s->c->nu;
    memcpy(e->K, q->K, sizeof(double) * (size_t)(s->c->nx * s->c->nu));
    e->J = NAN;
    e->p_unstable = q->unstable_fraction;
    replay_journal_verdict(q, e);
}

/* Tell, journal, report: one finished evaluation (run or rejected). */
static int finish(sess *s, const gt_tuner_query *q, journal_eval *e) {
    gt_status st = replay_tell(s, q, e, &e->cost);
    if (st == GT_E_DATA && q->index == 0)
        return fail(s, "the initial policy (MAP LQR) was %s (%s), so the default penalty (its "
                    "cost) is undefined: set [tuner] penalty, or record more system-ID data",
                    journal_status_name(e->status), e->reason);
    if (st != GT_OK)
        return fail(s, "optimiser refused evaluation %d: %s (%s)", q->index + 1, gt_strerror(st),
                    gt_tuner_message(s->tu));
    if (e->status != JOURNAL_OK) s->n_rejected++;
    char je[JOURNAL_ERR_MAX];
    if (journal_append_eval(&s->j, e, je, sizeof je)) return fail(s, "%s", je);
    if (q->index == 0) M.first_untold = 0;
    int none = 0;
    if (replay_journal_events(s, 0, &none)) return -1;
    s->last_cost = e->cost;
    report_progress(s, e);
    if (!s->o->quiet && e->rig) fprintf(s->out, "  (evaluation %u ran on rig %u)\n", e->eval, e->rig);
    fflush(s->out);
    for (int i = 0; i < M.n; ++i) {
        s->status_rig = M.r[i].id;
        report_status(s, ST_OPT);
    }
    s->status_rig = 0;
    return 0;
}

/* The next query for an idle rig: a re-queued one, else a new ask. 1 = got one, 0 = none now. */
static int next_query(sess *s, gt_tuner_query *q) {
    if (M.nq) {
        *q = M.queue[0];
        memmove(&M.queue[0], &M.queue[1], sizeof M.queue[0] * (size_t)--M.nq);
        return 1;
    }
    gt_tuner_info ti;
    gt_tuner_get_info(s->tu, &ti);
    if (M.first_untold || ti.evaluations + ti.pending >= s->c->evaluations) return 0;
    gt_status st = ti.evaluations + ti.pending == 0 ? gt_tuner_ask(s->tu, q) : gt_tuner_ask_more(s->tu, q);
    if (st != GT_OK) return fail(s, "optimiser: %s", gt_tuner_message(s->tu));
    if (q->index == 0) M.first_untold = 1;
    return 1;
}

static int start(sess *s, mrig *r, const gt_tuner_query *q) {
    int64_t seq = (int64_t)s->j.last_seq;
    for (int i = 0; i < M.n; ++i)
        if (M.r[i].rig_last_seq > seq) seq = M.r[i].rig_last_seq;
    if (++seq > UINT32_MAX) return fail(s, "sequence numbers exhausted");
    char je[JOURNAL_ERR_MAX];
    if (journal_append_intent_rig(&s->j, (uint32_t)q->index + 1, r->id, (uint32_t)seq, q->z, q->d, je, sizeof je))
        return fail(s, "%s", je);
    if (crash_here(s, DAEMON_CRASH_AFTER_INTENT, (uint32_t)q->index + 1)) return 1;
    r->q = *q;
    record_of(s, q, r->id, &r->e);
    r->seq = seq;
    r->sends = 0;
    r->have_ack = 0;
    r->state = R_ACK;
    r->deadline_ms = now_ms() + s->c->ack_timeout_ms;
    return send_gains_to(s, r);
}

/* Every idle rig gets work. 0, 1 (crash point), or -1. */
static int dispatch(sess *s) {
    for (int i = 0; i < M.n; ++i) {
        mrig *r = &M.r[i];
        while (r->state == R_IDLE) {
            gt_tuner_query q;
            int got = next_query(s, &q);
            if (got <= 0) return got;
            if (q.verdict != GT_TUNER_RUN) {  /* never sent: told now */
                journal_eval e;
                record_of(s, &q, 0, &e);
                if (finish(s, &q, &e)) return -1;
                continue;
            }
            int rc = start(s, r, &q);
            if (rc) return rc;
        }
    }
    return 0;
}

/* A rig that stopped answering: its evaluation goes to the next idle rig; no more heartbeats
 * for it, so its watchdog puts it in SAFE. It rejoins when it is heard again. */
static void take_out(sess *s, mrig *r, const char *why) {
    fprintf(s->diag, "rig %u: %s: taken out%s\n", r->id, why,
            r->state >= R_ACK ? "; its evaluation is re-queued" : "");
    if (r->state >= R_ACK) {
        fprintf(s->out, "rig %u out: evaluation %d re-queued (%s)\n", r->id, r->q.index + 1, why);
        fflush(s->out);
        queue_front(&r->q);
    }
    r->state = R_DOWN;
    r->out = 1;
}

/* ---- receiving ----------------------------------------------------------------------------- */

static mrig *rig_of(int32_t id) {
    for (int i = 0; i < M.n; ++i)
        if ((int32_t)M.r[i].id == id) return &M.r[i];
    return NULL;
}

static int two_rigs(sess *s, const mrig *r, const char *what) {
    return fail(s, "two rigs answer as rig %u on %s (%s): rig ids must be unique on a link; "
                "refusing to go on", r->id, s->c->link, what);
}

static int on_status(sess *s) {
    gtmsg_rig_status_t st;
    if (fwi_msg_decode(FWI_MSG_RIG_STATUS, s->msg.payload, s->msg.len, &st) != FWI_OK) return 0;
    mrig *r = rig_of(st.rig_id);
    if (!r) return 0;
    int64_t t = now_ms();
    if (r->heard && st.seq < r->status_seq && !M.stopping) { /* one reboot goes back once; two rigs again and again */
        if (t - r->last_regress_ms < 5000 && ++r->regressions >= 2)
            return two_rigs(s, r, "their status counters interleave");
        if (t - r->last_regress_ms >= 5000) r->regressions = 1;
        r->last_regress_ms = t;
    }
    r->status_seq = st.seq;
    r->mode = st.mode;
    if (st.last_seq > r->rig_last_seq) r->rig_last_seq = st.last_seq;
    if (r->out && !M.stopping) { /* heard again after it was taken out: heartbeats resume */
        fprintf(s->out, "rig %u answers again: heartbeats resume, it rejoins when IDLE\n", r->id);
        fflush(s->out);
        r->out = 0;
    }
    if (r->state == R_DOWN && st.mode == FWI_MODE_IDLE) {
        if (!r->joined && !s->o->quiet) fprintf(s->out, "rig %u is up\n", r->id);
        r->joined = 1;
        r->state = R_IDLE;
    }
    r->heard = 1;
    r->last_heard_ms = t;
    return 0;
}

static int on_ack(sess *s) {
    gtmsg_ack_t a;
    if (fwi_msg_decode(FWI_MSG_ACK, s->msg.payload, s->msg.len, &a) != FWI_OK) return 0;
    mrig *r = rig_of(a.rig_id);
    if (!r) return 0;
    r->last_heard_ms = now_ms();
    if (a.seq > r->rig_last_seq) r->rig_last_seq = a.seq;
    if (r->state < R_ACK || a.seq != r->seq) return 0;
    if (r->have_ack && (a.tick != r->ack_tick || a.accepted != r->ack_accepted))
        return two_rigs(s, r, "two different acks for one sequence");
    r->have_ack = 1;
    r->ack_tick = a.tick;
    r->ack_accepted = a.accepted;
    if (r->state != R_ACK) return 0; /* a re-sent ack of an episode already running */
    if (a.accepted) {
        r->state = R_REPORT;
        r->sends = 0;
        r->deadline_ms = now_ms() + s->c->report_timeout_ms;
        return 0;
    }
    int why = a.reason;
    if (why == FWI_REASON_BUSY || why == FWI_REASON_NO_HEARTBEAT || why == FWI_REASON_STALE_SEQ) {
        /* transient: the evaluation waits for the next idle rig, with a new sequence */
        fprintf(s->diag, "rig %u refused seq %" PRId64 " (%s): evaluation %d re-queued\n", r->id,
                r->seq, fwi_reason_str(why), r->q.index + 1);
        queue_front(&r->q);
        r->state = R_DOWN; /* back when its status says IDLE */
        return 0;
    }
    r->e.seq = (uint32_t)r->seq;
    r->e.status = JOURNAL_REJECTED_RIG;
    clean_reason(r->e.reason, sizeof r->e.reason, fwi_reason_str(why));
    r->state = R_IDLE;
    return finish(s, &r->q, &r->e);
}

static int on_report(sess *s) {
    gtmsg_report_t rep;
    if (fwi_msg_decode(FWI_MSG_REPORT, s->msg.payload, s->msg.len, &rep) != FWI_OK) return 0;
    mrig *r = rig_of(rep.rig_id);
    if (!r) return 0;
    r->last_heard_ms = now_ms();
    if (rep.seq > r->report_ack_seq) r->report_ack_seq = rep.seq;
    if (rep.seq == r->done_seq && r->done_seq && rep.cost != r->done_cost)
        return two_rigs(s, r, "two different reports for one sequence");
    if (r->state < R_ACK || rep.seq != r->seq) return 0;
    if (crash_here(s, DAEMON_CRASH_AFTER_REPORT, (uint32_t)r->q.index + 1)) return 1;
    r->e.seq = (uint32_t)r->seq;
    r->e.J = rep.cost;
    if (rep.abort_reason == FWI_REASON_NONE && isfinite(rep.cost) && rep.cost > 0) {
        r->e.status = JOURNAL_OK;
        snprintf(r->e.reason, sizeof r->e.reason, "none");
    } else {
        r->e.status = JOURNAL_ABORTED;
        clean_reason(r->e.reason, sizeof r->e.reason, rep.abort_reason == FWI_REASON_NONE
                     ? "cost-not-positive-finite" : fwi_reason_str(rep.abort_reason));
    }
    r->done_seq = r->seq;
    r->done_cost = rep.cost;
    r->state = R_IDLE;
    return finish(s, &r->q, &r->e);
}

/* Re-sends on silence, take-outs. 0 or -1. */
static int timers(sess *s) {
    int64_t t = now_ms();
    for (int i = 0; i < M.n; ++i) {
        mrig *r = &M.r[i];
        if (r->state != R_DOWN && r->heard && t - r->last_heard_ms > silent_ms(s)) {
            take_out(s, r, "silent (no message within the silence limit)");
            continue;
        }
        if (r->state < R_ACK || t < r->deadline_ms) continue;
        /* ACK: sends counts the first send too; REPORT: only the re-sends (reset on the ack) */
        if (r->sends > s->c->retries - (r->state == R_REPORT)) {
            take_out(s, r, r->state == R_ACK ? "no ack after every re-send" : "no report after every re-send");
            continue;
        }
        fprintf(s->diag, "rig %u: no %s for seq %" PRId64 ": re-sending the same sequence\n", r->id,
                r->state == R_ACK ? "ack" : "report", r->seq);
        if (send_gains_to(s, r)) return -1;
        r->deadline_ms = t + (r->state == R_ACK ? s->c->ack_timeout_ms : s->c->report_timeout_ms);
    }
    return 0;
}

/* Heartbeats for every rig not taken out, then one receive. 0, 1 (crash point) or -1. */
static int pump(sess *s, int wait_ms) {
    int64_t t = now_ms();
    if (t >= M.next_hb_ms) {
        for (int i = 0; i < M.n; ++i)
            if (!M.r[i].out && heartbeat(s, &M.r[i])) return -1;
        M.next_hb_ms = t + DAEMON_HEARTBEAT_MS;
    }
    int r = link_recv(s->lk, &s->msg, wait_ms);
    if (r < 0) return fail(s, "%s", link_last_error(s->lk));
    if (r == 0) return 0;
    switch (s->msg.type) {
    case FWI_MSG_RIG_STATUS: return on_status(s);
    case FWI_MSG_ACK: return M.stopping ? 0 : on_ack(s);     /* stopping: nothing is told any more, */
    case FWI_MSG_REPORT: return M.stopping ? 0 : on_report(s); /* what is in flight is re-run on resume */
    default: return 0;
    }
}

/* Heartbeats off; waits (up to 1.5 s) for every heard rig to report SAFE. */
static void all_safe(sess *s) {
    M.stopping = 1;
    for (int i = 0; i < M.n; ++i) M.r[i].out = 1;
    int64_t until = now_ms() + 1500;
    for (;;) {
        int left = 0;
        for (int i = 0; i < M.n; ++i) left += M.r[i].heard && M.r[i].mode != FWI_MODE_SAFE;
        if (!left || now_ms() >= until || !s->lk) break;
        if (pump(s, 50) < 0) break;
    }
    for (int i = 0; i < M.n; ++i)
        fprintf(s->diag, "rig %u: heartbeats stopped; SAFE mode %s\n", M.r[i].id,
                M.r[i].mode == FWI_MODE_SAFE ? "confirmed by its status" : "not confirmed");
}

/* ---- the session ----------------------------------------------------------------------------- */

daemon_result multi_session(sess *s) {
    const config *c = s->c;
    if (c->key_len > 0) {
        fail(s, "%s: [rig] key_file with several rig_ids: signed sessions run with one rig per "
             "session only (the key and its session nonce are per rig); drop key_file or use one "
             "rig_id", c->path);
        return DAEMON_FAILED;
    }
    memset(&M, 0, sizeof M);
    M.n = c->n_rigs;
    for (int i = 0; i < M.n; ++i) M.r[i].id = c->rig_ids[i];
    if (replay_open_journal(s) || excite_journal(s)) return DAEMON_FAILED;
    /* every evaluation in flight when the journal stopped is run again, in ask order */
    static gt_tuner_query pend[GT_MAX_PENDING];
    int np = gt_tuner_pending(s->tu, pend, GT_MAX_PENDING);
    for (int i = 0; i < np; ++i) M.queue[M.nq++] = pend[i];
    M.first_untold = np > 0 && pend[0].index == 0;
    if (np && !s->o->quiet) fprintf(s->out, "journal: %d evaluations in flight are re-queued\n", np);
    fflush(s->out);
    if (s->j.n_evals >= c->evaluations) return report_finish(s);
    link_settings ls;
    link_settings_default(&ls);
    ls.role = LINK_ROLE_HOST;
    link_error le;
    s->lk = link_open_with(c->link, &ls, &le);
    if (!s->lk) { fail(s, "%s", le.text); return DAEMON_FAILED; }
    int64_t t0 = now_ms();
    for (int i = 0; i < M.n; ++i) { s->status_rig = M.r[i].id; report_status(s, ST_OPT); }
    s->status_rig = 0;
    while (s->j.n_evals < c->evaluations) {
        if (stop_requested(s)) { all_safe(s); return DAEMON_STOPPED; }
        int rc = dispatch(s);
        if (rc == 0) rc = pump(s, 20);
        if (rc == 0) rc = timers(s);
        if (rc > 0) return DAEMON_STOPPED; /* a test crash point: no cleanup */
        if (rc < 0) { all_safe(s); return DAEMON_FAILED; }
        int up = 0;
        for (int i = 0; i < M.n; ++i) up += M.r[i].state != R_DOWN;
        if (!up && now_ms() - t0 > c->report_timeout_ms) {
            int64_t last = 0;
            for (int i = 0; i < M.n; ++i) if (M.r[i].last_heard_ms > last) last = M.r[i].last_heard_ms;
            if (now_ms() - (last ? last : t0) > c->report_timeout_ms) {
                fail(s, "no rig of %d answers on %s (none heard within %d ms)", M.n, c->link, c->report_timeout_ms);
                all_safe(s);
                return DAEMON_FAILED;
            }
        }
    }
    daemon_result res = report_finish(s);
    all_safe(s);
    return res;
}
